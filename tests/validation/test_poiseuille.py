"""Poiseuille flow against the exact transient solution (Morris et al. 1997), paper set-up.

Error: max over particle layers of |layer-mean u - exact| / v0 (profiles.nc ``max_error``). The
targets of the paper's set-up, the coarse one and the convergence are the case's declared checks
(``VALIDATION`` in solver/cases/poiseuille.py, what `wcsph validate` judges).
"""
import numpy as np
import pytest

from solver.validation.runner import judge_runs

pytestmark = pytest.mark.slow


def error_at(profiles, t):
    i = int(np.argmin(np.abs(profiles.time.values - t)))
    assert abs(profiles.time.values[i] - t) < 1e-9
    return float(profiles.max_error.values[i])


def test_paper_set_up_meets_the_papers_accuracy(run):
    r = run("poiseuille")
    assert r.result.state == "succeeded"
    # <= 1 % at t = 0.05, 0.1, 0.5 s; <= 0.5 % at t = 1 s; density within 0.995-1.005 rho0
    for name in ("paper_40_early", "paper_40", "paper_40_density"):
        verdict = judge_runs("poiseuille", name, r.out)
        assert verdict.passed, (name, verdict)


def test_coarse_resolution_within_its_declared_target(run):
    """20 across: within 0.6 % of v0 at t = 1 s (measured 0.587 %; the quick set's guard; this test
    asserted 1.5 % before the target was declared)."""
    r = run("poiseuille", resolution=20, periodic_particles=10)
    verdict = judge_runs("poiseuille", "coarse_20", r.out)
    assert verdict.passed, verdict


@pytest.mark.parametrize("variant", [{"kernel": "wendland_c2", "h_over_dx": 1.414},
                                     {"density": "summation"}, {"variable_h": True}],
                         ids=["wendland", "summation", "variable_h"])
def test_variants_within_one_percent(run, variant):
    r = run("poiseuille", **variant)
    assert r.result.state == "succeeded"
    errors = r.profiles().max_error.values[1:]
    print(f"{variant}: max error {errors.max():.4%}, at t = 1 s {errors[-1]:.4%}")
    assert errors.max() <= 0.01


@pytest.mark.parametrize("variant", [{"boundary": "repulsive"}, {"wall_velocity": "prescribed"}],
                         ids=["repulsive", "prescribed"])
def test_other_walls_keep_the_fluid_inside(run, variant):
    """Every fluid particle stays inside (the run's state check would fail it); errors reported."""
    r = run("poiseuille", **variant)
    assert r.result.state == "succeeded", r.result.message
    print(f"{variant}: error at t = 1 s {error_at(r.profiles(), 1.0):.3%} of v0")


def test_error_falls_with_resolution(run):
    runs = [run("poiseuille", resolution=n, periodic_particles=8, output_interval=0.5) for n in (20, 40, 80)]
    errors = [error_at(r.profiles(), 1.0) for r in runs]
    order = np.log(errors[0] / errors[2]) / np.log(4.0)
    print(f"errors at t = 1 s: {[f'{e:.4%}' for e in errors]}, observed order {order:.2f}")
    verdict = judge_runs("poiseuille", "convergence", *(r.out for r in runs))  # falls strictly
    assert verdict.passed, verdict

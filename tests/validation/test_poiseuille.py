"""Poiseuille flow against the exact transient solution (Morris et al. 1997), paper set-up.

Error: max over particle layers of |layer-mean u - exact| / v0 (profiles.nc ``max_error``).
"""
import numpy as np
import pytest

pytestmark = pytest.mark.slow


def error_at(profiles, t):
    i = int(np.argmin(np.abs(profiles.time.values - t)))
    assert abs(profiles.time.values[i] - t) < 1e-9
    return float(profiles.max_error.values[i])


def test_paper_set_up_meets_the_papers_accuracy(run):
    r = run("poiseuille")
    assert r.result.state == "succeeded"
    prof = r.profiles()
    for t in (0.05, 0.1, 0.5):
        assert error_at(prof, t) <= 0.01, t
    assert error_at(prof, 1.0) <= 0.005
    low, high = r.summary["density_range"]
    assert 0.995 <= low and high <= 1.005


def test_coarse_resolution_within_one_and_a_half_percent(run):
    r = run("poiseuille", resolution=20, periodic_particles=10)
    assert error_at(r.profiles(), 1.0) <= 0.015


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
    errors = []
    for n in (20, 40, 80):
        r = run("poiseuille", resolution=n, periodic_particles=8, output_interval=0.5)
        errors.append(error_at(r.profiles(), 1.0))
    order = np.log(errors[0] / errors[2]) / np.log(4.0)
    print(f"errors at t = 1 s: {[f'{e:.4%}' for e in errors]}, observed order {order:.2f}")
    assert errors[0] > errors[1] > errors[2]

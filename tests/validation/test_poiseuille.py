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


LAPLACIAN_BIAS = (
    "known accuracy gap: on a lattice the Morris Laplacian is off by a resolution-independent "
    "factor (cubic h=1.3dx: +1.05 %, Wendland h=1.414dx: -0.78 %, h=1.3dx: -2.6 %) and the "
    "extrapolated walls add about -1.3 % at 40 across; they cancel for the cubic spline at 40 only")


@pytest.mark.parametrize("variant", [pytest.param({"kernel": "wendland_c2", "h_over_dx": 1.414},
                                                  marks=pytest.mark.xfail(strict=True,
                                                                          reason=LAPLACIAN_BIAS)),
                                     {"density": "summation"}, {"variable_h": True}],
                         ids=["wendland", "summation", "variable_h"])
def test_variants_within_one_percent(run, variant):
    r = run("poiseuille", **variant)
    assert r.result.state == "succeeded"
    errors = r.profiles().max_error.values[1:]
    print(f"{variant}: max error {errors.max():.4%}, at t = 1 s {errors[-1]:.4%}")
    assert errors.max() <= 0.01


REPULSIVE_BROKEN = pytest.mark.xfail(strict=True, reason=(
    "known bug: with boundary=repulsive a near-wall particle is pulled to the wall row and its "
    "density leaves the 0.8-1.2 band at step ~49; open on the solver issue"))


@pytest.mark.parametrize("variant", [pytest.param({"boundary": "repulsive"}, marks=REPULSIVE_BROKEN),
                                     {"wall_velocity": "prescribed"}],
                         ids=["repulsive", "prescribed"])
def test_other_walls_keep_the_fluid_inside(run, variant):
    """Every fluid particle stays inside (the run's state check would fail it); errors reported."""
    r = run("poiseuille", **variant)
    assert r.result.state == "succeeded", r.result.message
    print(f"{variant}: error at t = 1 s {error_at(r.profiles(), 1.0):.3%} of v0")


@pytest.mark.xfail(strict=True, reason="measured 0.58 %, 0.20 %, 1.24 % at 20, 40, 80: " + LAPLACIAN_BIAS)
def test_error_falls_with_resolution(run):
    errors = []
    for n in (20, 40, 80):
        r = run("poiseuille", resolution=n, periodic_particles=8, output_interval=0.5)
        errors.append(error_at(r.profiles(), 1.0))
    order = np.log(errors[0] / errors[2]) / np.log(4.0)
    print(f"errors at t = 1 s: {[f'{e:.4%}' for e in errors]}, observed order {order:.2f}")
    assert errors[0] > errors[1] > errors[2]

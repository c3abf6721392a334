"""First-order-consistent (moving-least-squares, linear basis) interpolation
(solver/numerics/interpolation_linear.py): f(r) = c_0 of the kernel-weighted least-squares fit
c_0 + c . (r' - r) to the particles in reach. Exact for linear fields on any particle arrangement,
next to the edge of the cloud included, where a Shepard sum is biased by grad f times the offset
of its kernel-weighted centroid."""
import numpy as np
import pytest

from solver.numerics.interpolation import interpolate
from solver.numerics.interpolation_linear import interpolate_linear
from solver.numerics.kernels import CUBIC_SPLINE, WENDLAND_C2
from solver.contract.particles import grid_points

KERNELS = {"cubic_spline": (CUBIC_SPLINE, 1.3), "wendland_c2": (WENDLAND_C2, 1.414)}
DX = 0.05


def linear(p):
    return 0.3 + 1.7 * p[:, 0] - 0.9 * p[:, 1]


def disordered_square(seed=0, n=20):
    """A lattice in [0, 1]^2 with every particle moved by up to 0.3 dx, volumes varied by 20 %."""
    rng = np.random.RandomState(seed)
    x = grid_points(n, n, 1.0 / n, 0.0, 0.0) + rng.uniform(-0.3, 0.3, (n * n, 2)) / n
    return x, rng.uniform(0.8, 1.2, n * n) / n ** 2


@pytest.mark.parametrize("name", KERNELS)
def test_linear_field_exact_on_a_disordered_cloud_up_to_its_edge(name):
    """Points all over the cloud, the outermost half-spacing included (one-sided supports): the fit
    reproduces a linear field to round-off. Tolerance: |f| <= 3, M is solved in units of h with
    condition numbers up to ~1e3 at the edge, so errors of ~1e-13; 1e-11 leaves a margin of 100."""
    kernel, hdx = KERNELS[name]
    x, vol = disordered_square()
    rng = np.random.RandomState(1)
    pts = rng.uniform(0.0, 1.0, (400, 2))
    out = interpolate_linear(pts, x, vol, linear(x), hdx * DX, kernel)[:, 0]
    np.testing.assert_allclose(out, linear(pts), rtol=0, atol=1e-11)


@pytest.mark.parametrize("name", KERNELS)
def test_removes_the_shepard_bias_next_to_an_edge(name):
    """Half a spacing inside the cloud's top edge (as Ghia's y = 0.9766 l lies below the lid) the
    Shepard sum of f = y reads the kernel-weighted centroid's height, several percent of dx off;
    the linear fit is exact. This is the cavity's diagnostic bias (du/dy times the offset)."""
    kernel, hdx = KERNELS[name]
    n = 20
    x = grid_points(n, n, 1.0 / n, 0.0, 0.0)
    vol = np.full(len(x), 1.0 / n ** 2)
    pts = np.column_stack([np.linspace(0.3, 0.7, 9), np.full(9, 1.0 - 0.5 / n)])
    shepard = interpolate(pts, x, vol, x[:, 1], hdx * DX, kernel)[:, 0]
    fit = interpolate_linear(pts, x, vol, x[:, 1], hdx * DX, kernel)[:, 0]
    assert np.all(pts[:, 1] - shepard > 0.05 / n)  # the centroid lies inside, below the point
    np.testing.assert_allclose(fit, pts[:, 1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", KERNELS)
def test_falls_back_to_shepard_or_nan(name):
    """Two particles only (collinear: M singular): the Shepard value; none in reach: NaN."""
    kernel, hdx = KERNELS[name]
    h = 0.125
    x = np.array([[0.375, 0.0], [0.625, 0.0]])
    vol = np.array([1.0, 3.0])
    f = np.array([2.0, 10.0])
    pts = np.array([[0.5, 0.05], [0.03, 0.17]])
    out = interpolate_linear(pts, x, vol, f, h, kernel)[:, 0]
    ref = interpolate(pts, x, vol, f, h, kernel)[:, 0]
    assert out[0] == pytest.approx(ref[0], rel=1e-14)
    assert np.isnan(out[1])

"""Shepard-normalised SPH interpolation onto points (solver/numerics/interpolation.py):

    f(r) = sum_b V_b f_b W(r - r_b, h) / sum_b V_b W(r - r_b, h),   V_b = m_b/rho_b,

and NaN where no particle lies within the support 2h.
"""
import numpy as np
import pytest

from solver.numerics.interpolation import ShepardSums, interpolate
from solver.numerics.kernels import CUBIC_SPLINE, SUPPORT, WENDLAND_C2
from solver.contract.particles import grid_points

KERNELS = {"cubic_spline": (CUBIC_SPLINE, 1.3), "wendland_c2": (WENDLAND_C2, 1.414)}  # id, h/dx
DX = 0.1


def lattice(nx=20, ny=18):
    x = grid_points(nx, ny, DX, 0.0, 0.0)
    return x, np.full(len(x), DX * DX)


def linear(p):
    return 0.3 + 1.7 * p[:, 0] - 0.9 * p[:, 1]


def random_cloud(seed, n, points, margin):
    """n particles at random in the unit square, volumes of about 1/n, and ``points`` random points
    in the square widened by ``margin`` on each side."""
    rng = np.random.RandomState(seed)
    x = rng.uniform(0.0, 1.0, (n, 2))
    vol = rng.uniform(0.5, 1.5, n) * 1e-2 / (n // 100)
    return x, vol, rng.uniform(-margin, 1.0 + margin, (points, 2))


def interior(points, x, h):
    """Points at least a full support 2h inside the lattice's outer rows."""
    lo = x.min(axis=0) + SUPPORT * h
    hi = x.max(axis=0) - SUPPORT * h
    return points[np.all((points >= lo) & (points <= hi), axis=1)]


@pytest.mark.parametrize("name", KERNELS)
def test_constant_is_reproduced(name):
    """Shepard normalisation reproduces a constant on any particle set (random positions and
    volumes, points near the edge of the cloud included): f = 1 exactly, since the numerator is
    then the very same floating-point sum as the denominator; other constants to round-off."""
    kernel, hdx = KERNELS[name]
    x, vol, pts = random_cloud(0, 300, 200, 0.05)
    h = hdx * 0.06
    values = np.column_stack([np.ones(300), np.full(300, -3.7), np.full(300, 1e5)])
    out = interpolate(pts, x, vol, values, h, kernel)
    ok = np.isfinite(out[:, 0])
    assert ok.sum() > 190  # almost every point has a particle within 2h
    assert np.all(out[ok, 0] == 1.0)
    # ratio of two sums of ~20 positive terms: a few eps relative; 1e-13 leaves a margin of ~100
    np.testing.assert_allclose(out[ok, 1], -3.7, rtol=1e-13)
    np.testing.assert_allclose(out[ok, 2], 1e5, rtol=1e-13)


@pytest.mark.parametrize("name", KERNELS)
def test_linear_field_exact_at_symmetric_points_of_a_lattice(name):
    """In the interior of a regular lattice, at lattice nodes, cell centres and edge midpoints, the
    particles around the point are symmetric under reflection through it, so the kernel's first
    moment sum_b V W (r_b - r) vanishes and a linear field is reproduced up to round-off.
    Tolerance: |f| <= 3 here and each point sums ~30 terms, so the rounding is a few ulps of 3
    (~1e-15); 1e-13 absolute leaves a margin of ~100 and is still 1e10 times smaller than the
    O(1e-3) error at generic points (next test), so it tests the symmetry, not luck."""
    kernel, hdx = KERNELS[name]
    h = hdx * DX
    x, vol = lattice()
    nodes = interior(x, x, h)
    pts = np.concatenate([nodes, nodes + [0.5 * DX, 0.5 * DX], nodes + [0.5 * DX, 0.0],
                          nodes + [0.0, 0.5 * DX]])
    assert len(nodes) > 50
    out = interpolate(pts, x, vol, linear(x), h, kernel)[:, 0]
    np.testing.assert_allclose(out, linear(pts), rtol=0, atol=1e-13)


@pytest.mark.parametrize("name", KERNELS)
def test_linear_field_at_generic_interior_points(name):
    """At arbitrary interior points the first moment of the lattice sum does not vanish, so a
    linear field is not reproduced exactly: the error is bounded by a small fraction of |grad f| dx.
    Measured: 4.5e-3 |grad f| dx (cubic spline, h = 1.3 dx) and 2.8e-3 (Wendland C2, h = 1.414 dx)
    over 500 random points; the bound 1e-2 |grad f| dx is twice the larger. (Without the Shepard
    denominator the error would be set by the lattice-sum deficiency, ~1e-3 |f|.)"""
    kernel, hdx = KERNELS[name]
    h = hdx * DX
    x, vol = lattice()
    rng = np.random.RandomState(1)
    lo = x.min(axis=0) + SUPPORT * h
    hi = x.max(axis=0) - SUPPORT * h
    pts = rng.uniform(lo, hi, (500, 2))
    out = interpolate(pts, x, vol, linear(x), h, kernel)[:, 0]
    grad = np.hypot(1.7, 0.9)
    assert np.abs(out - linear(pts)).max() < 1e-2 * grad * DX


@pytest.mark.parametrize("name", KERNELS)
def test_weights_are_volume_times_kernel(name):
    """Two particles of volumes V1, V2 at the same distance from a point: the value there is the
    volume-weighted mean (V1 f1 + V2 f2)/(V1 + V2); a single particle within the support gives its
    own value wherever the point lies inside the support."""
    kernel, _ = KERNELS[name]
    h = 0.125  # 2h = 0.25; every coordinate below is exact in binary
    x = np.array([[0.375, 0.0], [0.625, 0.0]])
    vol = np.array([1.0, 3.0])
    f = np.array([2.0, 10.0])
    pts = np.array([[0.5, 0.0], [0.5, 0.15], [0.03, 0.17]])
    out = interpolate(pts, x, vol, f, h, kernel)[:, 0]
    # both particles are 0.125 (resp. 0.195) from the first two points: weights 1 : 3, so 8; the
    # ratio of two 2-term sums is within a few ulps
    assert out[0] == pytest.approx((1.0 * 2.0 + 3.0 * 10.0) / 4.0, rel=1e-14)
    assert out[1] == pytest.approx(8.0, rel=1e-14)
    assert np.isnan(out[2])  # 0.385 from the nearest particle, beyond 2h
    one = interpolate(np.array([[0.1, 0.05], [0.25, 0.0]]), np.array([[0.0, 0.0]]), np.array([0.3]),
                      np.array([4.25]), h, kernel)[:, 0]
    assert one[0] == 4.25  # a single weight cancels exactly
    assert np.isnan(one[1])  # r = 2h exactly: the support is open, no particle counts


@pytest.mark.parametrize("name", KERNELS)
def test_nan_where_no_particle_within_support(name):
    """Points farther than 2h from every particle get NaN in every column; points inside get
    finite values."""
    kernel, hdx = KERNELS[name]
    h = hdx * DX
    x, vol = lattice(6, 6)  # particles in [0.05, 0.55]^2
    top = x[np.argmax(x[:, 1] + 1e-3 * x[:, 0])]  # a particle of the top row, the others below it
    far = np.array([top + [0.0, 1.01 * SUPPORT * h], [-0.5, 0.3], [2.0, 2.0]])
    near = np.array([top + [0.0, 0.99 * SUPPORT * h], [0.05, 0.05]])
    out = interpolate(np.concatenate([far, near]), x, vol, np.column_stack([x[:, 0], x[:, 1]]), h,
                      kernel)
    assert out.shape == (5, 2)
    assert np.all(np.isnan(out[:3]))
    assert np.all(np.isfinite(out[3:]))


@pytest.mark.parametrize("name", KERNELS)
def test_independent_of_particle_storage_order(name):
    """Permuting the particles (with their volumes and values) changes nothing but the order of
    the sums: results agree to round-off (the module promises no bitwise equality; it orders cells
    by row index). 1e-14 relative: ~30 terms of one sign, values of one sign."""
    kernel, hdx = KERNELS[name]
    h = hdx * DX
    rng = np.random.RandomState(2)
    x, vol = lattice(12, 12)
    x = x + rng.uniform(-0.2, 0.2, x.shape) * DX
    vol = vol * rng.uniform(0.9, 1.1, vol.shape)
    values = np.column_stack([2.0 + np.sin(5 * x[:, 0]), 1.0 + x[:, 1] ** 2])
    pts = rng.uniform(0.0, 1.2, (200, 2))
    perm = rng.permutation(len(x))
    a = interpolate(pts, x, vol, values, h, kernel)
    b = interpolate(pts, x[perm], vol[perm], values[perm], h, kernel)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(a)
    assert ok.sum() > 100
    np.testing.assert_allclose(b[ok], a[ok], rtol=1e-14)


def test_one_dimensional_values_give_one_column():
    """Values of shape (N,) are one field: the result has shape (M, 1)."""
    x, vol = lattice(5, 5)
    out = interpolate(np.array([[0.25, 0.25]]), x, vol, np.ones(len(x)), 0.13, CUBIC_SPLINE)
    assert out.shape == (1, 1) and out[0, 0] == 1.0


@pytest.mark.parametrize("name", KERNELS)
def test_sums_particle_by_particle_match_the_cell_order_sums_and_do_not_depend_on_the_batches(name):
    """ShepardSums (the outputs' form: particles added in id order, a piece at a time) gives the
    interpolation of ``interpolate`` to round-off, NaN at the same points, and bitwise the same
    values whatever batches the particles come in."""
    kernel, hdx = KERNELS[name]
    x, vol, pts = random_cloud(3, 500, 300, 0.1)
    h = hdx * 0.05
    values = np.column_stack([linear(x), np.sin(3 * x[:, 0])])
    whole = ShepardSums(pts, 2, h, kernel)
    whole.add(x, vol, values)
    pieces = ShepardSums(pts, 2, h, kernel)
    for a, b in ((0, 7), (7, 200), (200, 201), (201, 500)):
        pieces.add(x[a:b], vol[a:b], values[a:b])
    assert np.array_equal(whole.values(), pieces.values(), equal_nan=True)
    reference = interpolate(pts, x, vol, values, h, kernel)
    assert np.array_equal(np.isnan(reference), np.isnan(whole.values()))
    ok = np.isfinite(reference)
    assert ok[:, 0].sum() > 250
    np.testing.assert_allclose(whole.values()[ok], reference[ok], rtol=1e-13, atol=1e-15)

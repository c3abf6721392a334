"""Particle shifting (physics/shifting.py): the Skillen and delta+ forms' sums through the force
pass (rates.forces via test_physics_terms.State), their displacements, caps and exclusions, and the
density after a shift (the gradient correction and density_passes.shift_density_change)."""
import numpy as np
import pytest

from solver.numerics.density_passes import DensityConstants, DensityOptions, shift_density_change
from solver.numerics.kernels import SUPPORT, norm, w_q
from solver.numerics.pair_loop import HalfLists, Rows
from solver.contract.particles import grid_points
from solver.numerics.physics import shifting
from tests.solver.numerics.test_density_diffusion import lattice_moment
from tests.solver.numerics.test_physics_terms import (FLUID, KERNELS, WALL, State, displaced_lattice,
                                             grad_ref, interior_rows, w_ref)


# --- particle shifting -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
def test_no_shift_on_a_perfect_lattice(name):
    """On a regular lattice moving uniformly, grad C = 0 by symmetry for every particle with a
    full kernel support, so the shift is zero up to round-off: |grad C| ~ eps/dx, |dr| ~
    A h |v| dt eps/dx; measured 1e-15 dx, bounded by 1e-13 dx (the one-particle perturbation of
    the next test shifts by 5e-4 to 2.5e-3 dx). Particles whose support is truncated
    (C < FULL_SUPPORT, the outer ring) are not shifted at all: exactly 0."""
    kernel, hdx = KERNELS[name]
    dx = 0.1
    x = grid_points(14, 14, dx, 0.0, 0.0)
    s = State(x, h=hdx * dx, dx=dx)
    s.v[:] = [0.6, -0.8]
    _, _, grad = s.forces(kernel, with_shift=True)
    n = len(x)
    dr = np.empty((n, 2))
    dv = np.empty((n, 2))
    shifting.displacements(grad, s.v, s.h, s.kind, n, 2.0, 0.05, 0.1 * dx, dr, dv)
    inner = interior_rows(x, SUPPORT * s.h[0])
    assert len(inner) >= 36
    assert np.all(grad[inner, 2] > shifting.FULL_SUPPORT)
    assert np.abs(dr[inner]).max() < 1e-13 * dx
    assert np.abs(dv[inner]).max() < 1e-13  # uniform velocity: grad v = 0
    truncated = grad[:n, 2] < shifting.FULL_SUPPORT
    assert truncated.sum() >= 4 * 13  # the outer ring at least
    assert np.all(dr[truncated] == 0.0) and np.all(dv[truncated] == 0.0)


@pytest.mark.parametrize("name", KERNELS)
def test_shift_moves_particles_away_from_a_cluster(name):
    """Move one lattice particle 0.2 dx towards its right-hand neighbour: that neighbour sees more
    particles on its left (grad C points left), so it is shifted right, away, along the x axis
    (by symmetry dr_y = 0 up to round-off), and the shifting sums match sum_b V0 grad_a W_ab and
    sum_b V0 W_ab (self included) computed directly (rtol 1e-12, ~30-term sums)."""
    kernel, (s, x, mid, dx) = KERNELS[name][0], displaced_lattice(name)
    s.v[:] = [1.0, 0.0]
    _, _, grad = s.forces(kernel, with_shift=True)
    h = s.h[0]
    for a in (mid, mid + 1, mid - 13):
        r = np.hypot(*(x[a] - x).T)
        near = (r > 0) & (r < SUPPORT * h)
        g = dx * dx * np.array([grad_ref(kernel, x[a], x[b], h) for b in np.flatnonzero(near)]).sum(axis=0)
        c = dx * dx * w_ref(kernel, r, h).sum()
        np.testing.assert_allclose(grad[a, :2], g, rtol=1e-12, atol=1e-12 * np.abs(g).max())
        assert grad[a, 2] == pytest.approx(c, rel=1e-12)
    n = len(x)
    dr = np.empty((n, 2))
    dv = np.empty((n, 2))
    shifting.displacements(grad, s.v, s.h, s.kind, n, 1.0, 0.01, 0.1 * dx, dr, dv)
    right = mid + 1
    assert grad[right, 0] < 0.0
    assert dr[right, 0] > 1e-5 * dx and abs(dr[right, 1]) < 1e-12 * dx
    assert dr[right, 0] == pytest.approx(-1.0 * h * 1.0 * 0.01 * grad[right, 0], rel=1e-14)


def test_shift_formula_cap_and_exclusions():
    """displacements on hand-made sums (columns: grad C (2), C, grad u (2), grad v (2), truncated):
    dr = -A h |v| dt grad C; a shift longer than max_shift is scaled to max_shift along the same
    direction; dv = (dr . grad) v; walls, truncated-kernel rows (flag set or C < FULL_SUPPORT),
    particles at rest and rows beyond n_own get nothing."""
    g = np.zeros((7, shifting.COLUMNS))
    g[:, 2] = 1.0
    g[:, 3:7] = [0.5, -1.0, 2.0, 0.25]
    g[0, :2] = [3.0, 4.0]  # |dr| = 0.1 * 1 * 2 * 0.5 * 5 = 0.5 > max_shift: capped
    g[1, :2] = [0.03, -0.04]  # |dr| = 0.005: kept
    g[2, :2] = [3.0, 4.0]
    g[3, :2] = [3.0, 4.0]
    g[3, 7] = 1.0  # sees a repulsive wall row
    g[4, :2] = [3.0, 4.0]
    g[4, 2] = 0.9 * shifting.FULL_SUPPORT
    g[5, :2] = [3.0, 4.0]
    g[6, :2] = [3.0, 4.0]
    kind = np.array([FLUID, FLUID, WALL, FLUID, FLUID, FLUID, FLUID], np.int8)
    v = np.tile([1.2, -1.6], (7, 1))  # |v| = 2
    v[5] = 0.0
    h = np.full(7, 0.1)
    dr = np.full((7, 2), np.nan)
    dv = np.full((7, 2), np.nan)
    max_shift = 0.05
    shifting.displacements(g, v, h, kind, 6, 0.5, 1.0, max_shift, dr, dv)
    np.testing.assert_allclose(dr[0], -max_shift * np.array([0.6, 0.8]), rtol=1e-15)
    np.testing.assert_allclose(dr[1], -0.5 * 0.1 * 2.0 * 1.0 * np.array([0.03, -0.04]), rtol=1e-15)
    for i in (0, 1):
        np.testing.assert_allclose(dv[i], [dr[i] @ [0.5, -1.0], dr[i] @ [2.0, 0.25]], rtol=1e-15)
    assert np.all(dr[2:6] == 0.0) and np.all(dv[2:6] == 0.0)
    assert np.all(np.isnan(dr[6])) and np.all(np.isnan(dv[6]))  # row 6 is not owned: untouched


# --- the delta+ shift ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
def test_delta_plus_shift_is_zero_on_a_perfect_lattice(name):
    """On a regular lattice, the weighted sum sum_b [1 + R (W_ab/W(dx))^n] V0 grad_a W_ab is 0 by
    symmetry at every particle with a full support (round-off: |dr| < 1e-13 dx, measured 1e-16),
    whatever the speed; truncated-support rows are not shifted at all."""
    kernel, hdx = KERNELS[name]
    dx = 0.1
    x = grid_points(14, 14, dx, 0.0, 0.0)
    s = State(x, h=hdx * dx, dx=dx)
    _, _, grad = s.forces(kernel, with_shift=True, shift_form=1)
    n = len(x)
    dr, dv, drho = np.empty((n, 2)), np.empty((n, 2)), np.empty(n)
    shifting.displacements_delta_plus(grad, s.h, s.kind, n, 1.0, 1.0, 0.05, 0.1 * dx, True,
                                      dr, dv, drho)
    inner = interior_rows(x, SUPPORT * s.h[0])
    assert len(inner) >= 36
    assert np.abs(dr[inner]).max() < 1e-13 * dx
    truncated = grad[:n, 2] < shifting.FULL_SUPPORT
    assert truncated.sum() >= 4 * 13
    assert np.all(dr[truncated] == 0.0) and np.all(dv[truncated] == 0.0)


@pytest.mark.parametrize("name", KERNELS)
def test_delta_plus_sums_and_direction(name):
    """Move one lattice particle 0.2 dx towards its right-hand neighbour: the neighbour is pushed
    right, away, by -C 4 U h dt sum_b [1 + 0.2 (W_ab/W(dx))^4] V0 grad_a W_ab (the sum checked
    against the reference kernel, rtol 1e-12), independently of the particles' own speed (they are
    at rest here), with dr_y = 0 by symmetry."""
    kernel, (s, x, mid, dx) = KERNELS[name][0], displaced_lattice(name)
    _, _, grad = s.forces(kernel, with_shift=True, shift_form=1)
    h = s.h[0]
    wdx = w_ref(kernel, dx, h)
    right = mid + 1
    r = np.hypot(*(x[right] - x).T)
    near = np.flatnonzero((r > 0) & (r < SUPPORT * h))
    g = sum(dx * dx * (1 + 0.2 * (w_ref(kernel, r[b], h) / wdx) ** 4)
            * grad_ref(kernel, x[right], x[b], h) for b in near)
    np.testing.assert_allclose(grad[right, :2], g, rtol=1e-12, atol=1e-12 * np.abs(g).max())
    n = len(x)
    dr, dv, drho = np.empty((n, 2)), np.empty((n, 2)), np.empty(n)
    coeff, speed, dt = 0.7, 2.0, 1e-3
    shifting.displacements_delta_plus(grad, s.h, s.kind, n, coeff, speed, dt, 0.1 * dx, False,
                                      dr, dv, drho)
    assert dr[right, 0] == pytest.approx(-coeff * 4 * speed * h * dt * grad[right, 0], rel=1e-14)
    assert dr[right, 0] > 0.0 and abs(dr[right, 1]) < 1e-12 * dx
    assert np.all(drho == 0.0)
    assert shifting.TENSILE_R == 0.2 and shifting.TENSILE_N == 4
    assert w_q(kernel, dx / h) * norm(kernel, 2) / h**2 == pytest.approx(wdx, rel=1e-14)


def test_delta_plus_formula_cap_and_exclusions():
    """displacements_delta_plus on hand-made sums: dr = -4 C U dt h grad; capped at max_shift
    along the same direction; dv = (dr . grad) v and drho = dr . grad rho; walls, truncated rows
    and rows with a repulsive-wall neighbour get nothing; rows beyond n_own are left alone."""
    g = np.zeros((6, shifting.COLUMNS))
    g[:, 2] = 1.0
    g[:, 3:7] = [0.5, -1.0, 2.0, 0.25]
    g[:, 8:10] = [30.0, -40.0]
    g[:, :2] = [3.0, 4.0]
    g[1, :2] = [0.03, -0.04]
    g[2, 7] = 1.0
    g[3, 2] = 0.5 * shifting.FULL_SUPPORT
    kind = np.array([FLUID, FLUID, FLUID, FLUID, WALL, FLUID], np.int8)
    h = np.full(6, 0.1)
    dr, dv, drho = np.full((6, 2), np.nan), np.full((6, 2), np.nan), np.full(6, np.nan)
    c, u, dt, cap = 0.5, 2.0, 1.0, 0.05
    shifting.displacements_delta_plus(g, h, kind, 5, c, u, dt, cap, True, dr, dv, drho)
    np.testing.assert_allclose(dr[0], -cap * np.array([0.6, 0.8]), rtol=1e-15)
    np.testing.assert_allclose(dr[1], -4 * c * u * dt * 0.1 * np.array([0.03, -0.04]), rtol=1e-15)
    for i in (0, 1):
        np.testing.assert_allclose(dv[i], [dr[i] @ [0.5, -1.0], dr[i] @ [2.0, 0.25]], rtol=1e-15)
        assert drho[i] == pytest.approx(dr[i] @ [30.0, -40.0], rel=1e-15)
    assert np.all(dr[2:5] == 0.0) and np.all(dv[2:5] == 0.0) and np.all(drho[2:5] == 0.0)
    assert np.all(np.isnan(dr[5])) and np.isnan(drho[5])


@pytest.mark.parametrize("with_density", [False, True])
def test_the_fused_delta_plus_shift_moves_rows_as_the_array_form(with_density):
    """shift_delta_plus (computed and applied in one pass) leaves x, v and rho bitwise as
    displacements_delta_plus followed by x += dr, v += dv (and rho += drho) did, on hand-made sums
    with a capped row, a wall, a truncated row and a row by a repulsive wall."""
    rng = np.random.default_rng(7)
    n = 40
    g = rng.normal(size=(n, shifting.COLUMNS))
    g[:, 2] = shifting.FULL_SUPPORT + 1.0
    g[:, 7] = 0.0
    g[0, :2] = [300.0, 400.0]  # capped
    g[2, 7] = 1.0
    g[3, 2] = 0.5 * shifting.FULL_SUPPORT
    kind = np.full(n, FLUID, np.int8)
    kind[4] = WALL
    h = np.full(n, 0.1)
    x, v, rho = rng.normal(size=(n, 2)), rng.normal(size=(n, 2)), 1000.0 + rng.normal(size=n)
    x[5] = [-0.0, 0.0]  # a signed zero stays what the array form made of it
    dr, dv, drho = np.empty((n, 2)), np.empty((n, 2)), np.empty(n)
    args = (g, h, kind, n - 1, 0.5, 2.0, 1e-3, 0.05, with_density)
    shifting.displacements_delta_plus(*args, dr, dv, drho)
    expected = x[:n - 1] + dr[:n - 1], v[:n - 1] + dv[:n - 1], rho[:n - 1] + drho[:n - 1]
    last = x[-1].copy(), v[-1].copy(), rho[-1]
    shifting.shift_delta_plus(*args, x, v, rho)
    assert np.array_equal(x[:-1], expected[0]) and np.array_equal(v[:-1], expected[1])
    assert np.array_equal(np.signbit(x[:-1]), np.signbit(expected[0]))
    if with_density:
        assert np.array_equal(rho[:-1], expected[2])
    assert (x[-1] == last[0]).all() and (v[-1] == last[1]).all() and rho[-1] == last[2]


# --- density after a shift ----------------------------------------------------------------------------
def test_shift_density_gradient_sums():
    """With shift_density = gradient the pair loop also sums grad rho_a = sum_b V_b (rho_b - rho_a)
    grad_a W_ab over fluid neighbours: m0 grad rho for a linear density at interior particles of a
    regular lattice (``lattice_moment``; rtol 1e-9: the density differences lose ~5 digits)."""
    kernel, hdx = KERNELS["cubic_spline"]
    dx = 0.1
    x = grid_points(13, 13, dx, 0.0, 0.0)
    s = State(x, h=hdx * dx, dx=dx)
    s.rho[:] = 1000.0 + 3.0 * x[:, 0] - 2.0 * x[:, 1]
    s.m[:] = s.rho * dx * dx
    _, _, grad = s.forces(kernel, with_shift=True, shift_form=1, shift_density=True)
    inner = interior_rows(x, SUPPORT * s.h[0])
    m0 = lattice_moment(kernel, s.h[0], dx)
    assert abs(m0 - 1.0) < 0.02
    np.testing.assert_allclose(grad[inner, 8], 3.0 * m0, rtol=1e-9)
    np.testing.assert_allclose(grad[inner, 9], -2.0 * m0, rtol=1e-9)
    _, _, plain = s.forces(kernel, with_shift=True, shift_form=1)
    assert np.all(plain[:, 8:] == 0.0)


def _half_lists(s):
    _, (order, hstart, hnbr) = s.lists(SUPPORT * s.h.max())
    return order, hstart, hnbr


@pytest.mark.parametrize("name", KERNELS)
def test_ale_density_change_of_a_shift(name):
    """density_passes.shift_density_change (Sun et al. 2019's ALE continuity over the shift):
    - uniform density, any displacement field on a regular lattice: the Lagrangian part (the change
      of sum_b m_b W_ab) and the divergence of rho dr cancel at interior particles, exactly for a
      translation and for a dilation dr = e (x - x0) (round-off: 1e-12 of rho e);
    - a translation dr of a linear density: d rho = m0 dr . grad rho (rtol 1e-9; m0 = 1 to the
      lattice's first-moment error, ``lattice_moment``), the field sampled at the new position;
    - the Lagrangian part alone is the first-order change of the summation density: checked
      against sum_b m_b W_ab at the shifted positions minus before (rtol 1e-3 for e = 1e-5)."""
    kernel, hdx = KERNELS[name]
    dx = 0.1
    x = grid_points(15, 15, dx, 0.0, 0.0)
    s = State(x, h=hdx * dx, dx=dx)
    n = len(x)
    order, hstart, hnbr = _half_lists(s)
    inner = interior_rows(x, SUPPORT * s.h[0])
    assert len(inner) >= 36
    out = np.empty(n)

    def change(rho, dr):
        rows = Rows(s.x, s.v, s.v, rho, rho, s.m, s.h, s.kind)
        shift_density_change(rows, HalfLists(order, hstart, hnbr, n), dr,
                             DensityConstants(norm(kernel, 2), SUPPORT),
                             DensityOptions(kernel, 2, False), out)
        return out.copy()

    rho = np.full(n, 1000.0)
    e = 1e-3
    for dr in (np.tile([3e-3, -1e-3], (n, 1)), e * (x - [0.7, 0.7])):
        np.testing.assert_allclose(change(rho, dr)[inner], 0.0, atol=1e-12 * 1e3 * e)
    lin = 1000.0 + 3.0 * x[:, 0] - 2.0 * x[:, 1]
    t = np.tile([2e-3, 1e-3], (n, 1))
    s.m[:] = lin * dx * dx
    m0 = lattice_moment(kernel, s.h[0], dx)
    np.testing.assert_allclose(change(lin, t)[inner], m0 * t[inner] @ [3.0, -2.0], rtol=1e-9)
    # the Lagrangian part: compare with the summation density's change (uniform density)
    s.m[:] = 1000.0 * dx * dx
    dr = 1e-5 * (x - [0.7, 0.7]) + 1e-6 * np.sin(7 * x)
    lag = change(rho, dr) - change(rho, np.zeros_like(dr))  # the second is 0: only checks shapes

    def summation(pos):
        d = pos[:, None, :] - pos[None, :, :]
        return (w_ref(kernel, np.hypot(d[..., 0], d[..., 1]), s.h[0]) * s.m[None, :]).sum(axis=1)

    vol = s.m / rho
    div = np.array([sum(vol[b] * (rho[a] * dr[a] + rho[b] * dr[b]) @ grad_ref(kernel, x[a], x[b],
                                                                                s.h[0])
                        for b in range(n) if 0 < np.hypot(*(x[a] - x[b])) < SUPPORT * s.h[0])
                    for a in inner])
    np.testing.assert_allclose(lag[inner] - div, (summation(x + dr) - summation(x))[inner],
                               rtol=1e-3, atol=1e-6 * np.abs(div).max())

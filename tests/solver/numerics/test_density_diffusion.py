"""The numerics of the shared defaults (chosen on the Taylor-Green target), each on configurations that can be
checked by hand or against a property that must hold exactly:

- density diffusion (physics/density_diffusion.py; Molteni & Colagrossi 2009, Antuono et al. 2010),
- the renormalisation matrix and the renormalised continuity equation (physics/renormalisation.py,
  physics/continuity.py).
The shifting tests are test_shifting.py.

rates.forces is called through the State helper of test_physics_terms.py (the records of
Scheme.bind); reference values use the kernel formulas written out there.
"""
import numpy as np
import pytest

from solver.numerics.kernels import SUPPORT
from solver.contract.particles import grid_points
from solver.numerics.physics import density_diffusion, renormalisation
from tests.solver.numerics.test_physics_terms import (FLUID, KERNELS, WALL, State, dwdr_ref, grad_ref,
                                             interior_rows, perturbed_lattice)

MOLTENI, ANTUONO = density_diffusion.MOLTENI, density_diffusion.ANTUONO
DELTA = 0.1


def lattice_moment(kernel, h, dx):
    """m0 = sum_b dx^2 (x_b - x_a)_x dW_ab/dx_a over a regular lattice: the moment matrix there is
    m0 I, so the plain difference gradient sum_b V (phi_b - phi_a) grad_a W_ab of a linear field
    is m0 grad phi (m0 - 1 is the lattice's first-moment error, below 2 % here)."""
    k = int(np.ceil(SUPPORT * h / dx)) + 1
    off = np.arange(-k, k + 1) * dx
    gx, gy = np.meshgrid(off, off)
    b = np.column_stack([gx.ravel(), gy.ravel()])
    b = b[(np.hypot(*b.T) > 0) & (np.hypot(*b.T) < SUPPORT * h)]
    return sum(dx * dx * xb[0] * grad_ref(kernel, [0.0, 0.0], xb, h)[0] for xb in b)


def diffusion_only(s, kernel, form, delta=DELTA, wall_diffusion=False):
    """The density-diffusion part of d rho/dt (the state at rest: continuity adds exactly 0)."""
    assert not s.v.any()
    _, drho, _ = s.forces(kernel, diffusion=form, delta=delta, wall_diffusion=wall_diffusion)
    return drho


# --- density diffusion ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("form", [MOLTENI, ANTUONO])
def test_diffusion_vanishes_for_a_uniform_density(name, form):
    """rho_a = rho_b for every pair: psi_ab = 0 (and the renormalised gradients are exactly 0),
    so d rho/dt is exactly 0 on a perturbed lattice, edges included."""
    kernel, hdx = KERNELS[name]
    x, _ = perturbed_lattice(11)
    s = State(x, h=hdx * 0.1)
    s.rho[:] = 1003.0
    assert np.all(diffusion_only(s, kernel, form) == 0.0)


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("form", [MOLTENI, ANTUONO])
def test_diffusion_conserves_mass_and_damps_a_spike(name, form):
    """The pair flux is antisymmetric (a gets X V_b, b gets -X V_a), so sum_a V_a d rho_a/dt = 0 to
    round-off (random densities, masses and positions); and it is a diffusion: a single particle
    denser than its neighbours loses density; with Molteni's (second-order) form every neighbour
    gains, with Antuono's (a fourth-order operator) the nearest ones gain and the farther ones
    lose a little. Measured |sum V D| <= 4e-17 of sum |V D|; bound 1e-13."""
    kernel, hdx = KERNELS[name]
    x, rng = perturbed_lattice(12)
    s = State(x, h=hdx * 0.1)
    s.rho[:] = rng.uniform(990.0, 1010.0, len(x))
    s.m[:] *= rng.uniform(0.9, 1.1, len(x))
    d = diffusion_only(s, kernel, form)
    vd = s.m / s.rho * d
    assert np.abs(vd).sum() > 0.0
    assert abs(vd.sum()) < 1e-13 * np.abs(vd).sum()
    t = State(grid_points(11, 11, 0.1, 0.0, 0.0), h=hdx * 0.1)
    mid = 5 * 11 + 5
    t.rho[mid] = 1010.0
    d = diffusion_only(t, kernel, form)
    r = np.hypot(*(t.x - t.x[mid]).T)
    near = (r > 0) & (r < SUPPORT * t.h[0])
    assert d[mid] < 0.0 and d[near].max() > 0.0
    if form == MOLTENI:
        assert np.all(d[near] >= 0.0)
    else:
        nearest = (r > 0) & (r < 1.01 * 0.1)
        assert np.all(d[nearest] > 0.0) and d[near].min() < 0.0
    assert abs((t.m / t.rho * d).sum()) < 1e-13 * np.abs(t.m / t.rho * d).sum()


@pytest.mark.parametrize("name", KERNELS)
def test_molteni_is_delta_h_c0_times_a_laplacian(name):
    """On a regular lattice with rho = rho0 + e |x - x0|^2, Molteni's term at an interior particle
    is delta h c0 sum_b 2 (rho_a - rho_b) F_ab V_b (computed here from the reference kernel, to
    rtol 1e-12), and that is delta h c0 lap rho = 4 e delta h c0 within the lattice's second-order
    error (measured +0.9 to +1.0 % for the cubic spline at 1.3 dx, -0.8 to -0.9 % for Wendland C2
    at 1.414 dx; bound 3 %). (F_ab = (1/r) dW/dr: no eta^2 in the term.)"""
    kernel, hdx = KERNELS[name]
    dx = 0.1
    x = grid_points(13, 13, dx, 0.0, 0.0)
    s = State(x, h=hdx * dx, dx=dx)
    x0 = np.array([0.61, 0.57])
    e = 2.0
    s.rho[:] = 1000.0 + e * np.sum((x - x0) ** 2, axis=1)
    d = diffusion_only(s, kernel, MOLTENI)
    h, c0 = s.h[0], s.c0
    inner = interior_rows(x, SUPPORT * h)
    assert len(inner) >= 25
    for a in inner:
        r = np.hypot(*(x[a] - x).T)
        near = (r > 0) & (r < SUPPORT * h)
        f = dwdr_ref(kernel, r[near], h) / r[near]
        ref = DELTA * h * c0 * np.sum(2 * (s.rho[a] - s.rho[near]) * f * s.m[near] / s.rho[near])
        assert d[a] == pytest.approx(ref, rel=1e-12)
    np.testing.assert_allclose(d[inner], 4 * e * DELTA * h * c0, rtol=0.03)


@pytest.mark.parametrize("name", KERNELS)
def test_antuono_vanishes_for_linear_and_quadratic_fields(name):
    """Antuono's renormalised gradient is exact for a linear field on any arrangement, and then
    psi_ab . grad_a W_ab = 0 pair by pair: for a linear density the term is 0 (to round-off) at
    every particle of a perturbed lattice, edges included, where Molteni's is not. On a regular
    lattice it also vanishes at interior particles for a quadratic density (the trapezoidal
    identity; a fourth-order operator; with uniform volumes V_b), where Molteni's gives
    delta h c0 lap rho. Round-off: the
    density differences (~1e-1 of rho ~ 1e3) lose ~4 digits, so the bound is relative to Molteni's
    term, 1e-9 (measured 7e-13 linear, 3e-12 quadratic)."""
    kernel, hdx = KERNELS[name]
    x, _ = perturbed_lattice(13)
    s = State(x, h=hdx * 0.1)
    s.rho[:] = 1000.0 + 3.0 * x[:, 0] - 2.0 * x[:, 1]
    ant = diffusion_only(s, kernel, ANTUONO)
    mol = diffusion_only(s, kernel, MOLTENI)
    scale = np.abs(mol).max()
    assert scale > 0.0
    assert np.abs(ant).max() < 1e-9 * scale
    np.testing.assert_allclose(s.renorm[:, 3], 3.0, rtol=1e-9)  # the renormalised gradient
    np.testing.assert_allclose(s.renorm[:, 4], -2.0, rtol=1e-9)
    dx = 0.1
    q = State(grid_points(21, 21, dx, 0.0, 0.0), h=hdx * dx, dx=dx)
    q.rho[:] = 1000.0 + 2.0 * np.sum((q.x - [1.01, 0.97]) ** 2, axis=1)
    q.m[:] = q.rho * dx * dx  # uniform volumes: the lattice's symmetry cancels the second moments
    inner = interior_rows(q.x, 2 * SUPPORT * q.h[0])  # b's gradient needs b's full support too
    assert len(inner) >= 25
    ant = diffusion_only(q, kernel, ANTUONO)
    mol = diffusion_only(q, kernel, MOLTENI)
    assert np.abs(ant[inner]).max() < 1e-9 * np.abs(mol[inner]).max()


def test_diffusion_skips_fluid_wall_pairs():
    """Fourtakas et al. (2019)'s fluid-fluid-only treatment (``wall_diffusion`` off): a wall
    particle denser than the fluid next to it exchanges no density with it by diffusion (both
    rates exactly 0), while the same pair of fluid particles does."""
    kernel, hdx = KERNELS["wendland_c2"]
    for form in (MOLTENI, ANTUONO):
        s = State(np.array([[0.0, 0.1], [0.0, 0.0]]), kind=[FLUID, WALL], h=hdx * 0.1)
        s.rho[:] = [1000.0, 1010.0]
        assert np.all(diffusion_only(s, kernel, form) == 0.0)
        s = State(np.array([[0.0, 0.1], [0.0, 0.0]]), h=hdx * 0.1)
        s.rho[:] = [1000.0, 1010.0]
        d = diffusion_only(s, kernel, MOLTENI)
        assert d[0] > 0.0 > d[1]


@pytest.mark.parametrize("form", [MOLTENI, ANTUONO])
def test_wall_diffusion_exchanges_density_with_the_wall_by_moltenis_flux(form):
    """With ``wall_diffusion`` a fluid-wall pair exchanges density as a pair of fluid particles
    does under Molteni's flux (the wall has no renormalised gradient, so Antuono's correction is
    left out for it), on both rows, and sum_a V_a D_a over fluid and wall rows stays 0: the
    wall particle denser than the fluid loses what the fluid gains, volume for volume."""
    kernel, hdx = KERNELS["wendland_c2"]
    x = np.array([[0.0, 0.1], [0.0, 0.0]])
    s = State(x, kind=[FLUID, WALL], h=hdx * 0.1)
    s.rho[:] = [1000.0, 1010.0]
    d = diffusion_only(s, kernel, form, wall_diffusion=True)
    assert d[0] > 0.0 > d[1]
    fluid_pair = State(x, h=hdx * 0.1)
    fluid_pair.rho[:] = [1000.0, 1010.0]
    np.testing.assert_array_equal(d, diffusion_only(fluid_pair, kernel, MOLTENI))
    vd = s.m / s.rho * d
    assert abs(vd.sum()) < 1e-13 * np.abs(vd).sum()


def test_wall_diffusion_leaves_fluid_pairs_and_wall_pairs_as_they_were():
    """On a perturbed lattice with a wall row along its bottom: with ``wall_diffusion`` the rows
    with no fluid-wall pair get exactly the rates they get without it (wall-wall pairs still add
    nothing), and the conservation holds over fluid and wall rows together."""
    kernel, hdx = KERNELS["cubic_spline"]
    x, rng = perturbed_lattice(13)
    kind = np.where(x[:, 1] < 0.15, WALL, FLUID)
    s = State(x, kind=kind, h=hdx * 0.1)
    s.rho[:] = rng.uniform(990.0, 1010.0, len(x))
    off = diffusion_only(s, kernel, ANTUONO)
    on = diffusion_only(s, kernel, ANTUONO, wall_diffusion=True)
    r = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
    near_wall = ((r < SUPPORT * s.h[0]) & (kind[None, :] == WALL)).any(axis=1)
    near_fluid = ((r < SUPPORT * s.h[0]) & (kind[None, :] == FLUID)).any(axis=1)
    far = (kind == FLUID) & ~near_wall
    np.testing.assert_array_equal(on[far], off[far])
    assert np.all(off[kind == WALL] == 0.0) and np.all(on[(kind == WALL) & near_fluid] != 0.0)
    vd = s.m / s.rho * on
    assert abs(vd.sum()) < 1e-13 * np.abs(vd).sum()


# --- renormalisation and the renormalised continuity ----------------------------------------------
def test_renormalisation_matrix_inverts_the_moment_matrix():
    """invert gives M^-1 of the symmetric 2 x 2 matrix M (hand values) and the identity for a
    singular M; on a perturbed lattice L (prepass.renormalisation) times the moment matrix
    sum_b (x_b - x_a) (x) grad_a W_ab V_b computed directly is the identity (rtol 1e-12)."""
    lxx, lxy, lyy = renormalisation.invert(2.0, 1.0, 3.0)
    np.testing.assert_allclose(np.array([[lxx, lxy], [lxy, lyy]]) @ [[2.0, 1.0], [1.0, 3.0]],
                               np.eye(2), atol=1e-15)
    assert renormalisation.invert(1.0, 1.0, 1.0) == (1.0, 0.0, 1.0)
    kernel, hdx = KERNELS["cubic_spline"]
    x, rng = perturbed_lattice(14)
    s = State(x, h=hdx * 0.1)
    s.rho[:] = rng.uniform(995.0, 1005.0, len(x))
    s.forces(kernel, renormalised=True)
    h = s.h[0]
    for a in (0, 17, 44):
        r = np.hypot(*(x[a] - x).T)
        near = np.flatnonzero((r > 0) & (r < SUPPORT * h))
        m = sum(np.outer(x[b] - x[a], grad_ref(kernel, x[a], x[b], h)) * s.m[b] / s.rho[b]
                for b in near)
        lmat = np.array([[s.renorm[a, 0], s.renorm[a, 1]], [s.renorm[a, 1], s.renorm[a, 2]]])
        np.testing.assert_allclose(lmat @ m, np.eye(2), atol=1e-12)


@pytest.mark.parametrize("name", KERNELS)
def test_renormalised_continuity_is_exact_for_linear_flows(name):
    """For v = A x on a perturbed lattice, the renormalised continuity gives d rho_a/dt =
    -rho_a tr(A) at every particle, edges included (to round-off: measured 2e-15 of |A| rho, bound
    1.3e-12); for a divergence-free strain that is 0, where the plain form (the time derivative of
    sum_b m_b W_ab) counts the deformation of the arrangement as compression (measured 0.35 |A| rho
    at the edges and 0.1 inside)."""
    kernel, hdx = KERNELS[name]
    x, rng = perturbed_lattice(15)
    s = State(x, h=hdx * 0.1)
    s.rho[:] = rng.uniform(995.0, 1005.0, len(x))
    for a_mat in (np.array([[1.0, 0.3], [-0.7, -1.0]]), np.array([[0.4, 0.2], [0.5, 0.9]])):
        s.v[:] = x @ a_mat.T
        _, drho, _ = s.forces(kernel, renormalised=True)
        np.testing.assert_allclose(drho, -s.rho * np.trace(a_mat), rtol=0, atol=1e-12 * 1e3 * 1.3)
    s.v[:] = x @ np.array([[1.0, 0.3], [-0.7, -1.0]]).T
    _, plain, _ = s.forces(kernel)
    inner = interior_rows(x, SUPPORT * s.h[0])
    assert np.abs(plain[inner]).max() > 1e-2 * 1e3


def test_renormalised_continuity_keeps_walls_plain():
    """A wall particle has L = identity: its rate is rho_w sum_f V_f v_wf . grad_w W_wf over fluid
    neighbours (hand value for one pair), and wall-wall pairs add nothing."""
    kernel, hdx = KERNELS["cubic_spline"]
    h = hdx * 0.1
    s = State(np.array([[0.0, 0.08], [0.0, 0.0], [0.1, 0.0]]), kind=[FLUID, WALL, WALL], h=h)
    s.v[0] = [0.1, -0.3]
    s.rho[:] = [1001.0, 1004.0, 1002.0]
    s.forces(kernel, renormalised=True)
    _, drho, _ = s.forces(kernel, renormalised=True)
    assert np.array_equal(s.renorm[1:, :3], [[1.0, 0.0, 1.0]] * 2)
    for w in (1, 2):
        g = grad_ref(kernel, s.x[w], s.x[0], h)
        expect = s.rho[w] * s.m[0] / s.rho[0] * ((s.v[w] - s.v[0]) @ g)
        assert drho[w] == pytest.approx(expect, rel=1e-12)

"""The physics terms (solver/numerics/physics/*.py) on tiny configurations that can be checked by hand, and
through the fused pair loop (rates.forces) on small lattices.

Reference values use the kernel formulas written out again here (from the docstring of
solver/numerics/kernels.py), not the solver's kernel functions, so that a wrong kernel cannot hide a wrong
term. rates.forces is called with the records that solver/numerics/scheme.py (Scheme.bind) builds.
"""
import math
from typing import NamedTuple

import numpy as np
import pytest

from solver.numerics import prepass, rates
from solver.numerics.density_passes import DensityConstants
from solver.numerics.kernels import CUBIC_SPLINE, SUPPORT, WENDLAND_C2, norm
from solver.numerics.neighbours import Grid
from solver.numerics.pair_loop import HalfLists, Rows
from solver.contract.particles import grid_points
from solver.numerics.physics import continuity, eos, momentum, shifting, viscosity
from solver.numerics.setup import laplacian_norm

EPS = np.finfo(float).eps
FLUID, WALL = 0, 1
KERNELS = {"cubic_spline": (CUBIC_SPLINE, 1.3), "wendland_c2": (WENDLAND_C2, 1.414)}  # id, h/dx


# --- reference kernel (2D) -------------------------------------------------------------------------
def w_ref(kernel, r, h):
    q = np.asarray(r, dtype=float) / h
    if kernel == CUBIC_SPLINE:
        f = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
        return 10.0 / (7.0 * math.pi) / h**2 * f
    return 7.0 / (4.0 * math.pi) / h**2 * np.where(q < 2, (1 - 0.5 * q) ** 4 * (2 * q + 1), 0.0)


def dwdr_ref(kernel, r, h):
    q = np.asarray(r, dtype=float) / h
    if kernel == CUBIC_SPLINE:
        f = np.where(q < 1, -3 * q + 2.25 * q**2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
        return 10.0 / (7.0 * math.pi) / h**3 * f
    return 7.0 / (4.0 * math.pi) / h**3 * np.where(q < 2, -5 * q * (1 - 0.5 * q) ** 3, 0.0)


def grad_ref(kernel, xa, xb, h):
    """grad_a W_ab = (r_ab / r) dW/dr."""
    d = np.asarray(xa, float) - np.asarray(xb, float)
    r = np.hypot(*d)
    return d / r * dwdr_ref(kernel, r, h)


# --- a state for rates.forces ------------------------------------------------------------------------
class Terms(NamedTuple):
    """The terms (and their coefficients) of a ``State.forces`` call."""
    nu: float = 0.0
    alpha: float = 0.0
    laminar: bool = False
    artificial: bool = False
    repulsive: bool = False
    rep_d: float = 0.0
    rep_r0: float = 1.0
    body: tuple = (0.0, 0.0)
    diffusion: int = 0
    delta: float = 0.0
    shift_form: int = 0
    shift_density: bool = False
    wall_diffusion: bool = False


class State:
    """Particle arrays and lists as the model holds them (all rows owned, no halo)."""

    def __init__(self, x, kind=None, rho0=1000.0, dx=0.1, h=0.13):
        n = len(x)
        self.x = np.ascontiguousarray(x, dtype=np.float64)
        self.kind = np.zeros(n, np.int8) if kind is None else np.asarray(kind, np.int8)
        self.v = np.zeros((n, 2))
        self.v_visc = None  # defaults to v
        self.rho = np.full(n, rho0)
        self.m = np.full(n, rho0 * dx * dx)
        self.h = np.full(n, h)
        self.rho0, self.dx = rho0, dx
        self.c0 = 10.0
        self.ids = np.arange(n, dtype=np.int64)

    def lists(self, radius):
        g = Grid(self.x.min(axis=0) - radius, self.x.max(axis=0) + radius, radius)
        return g.lists(self.x, self.ids, self.kind, len(self.x), radius, True)

    def forces(self, kernel, with_shift=False, p=None, renormalised=False, **terms):
        """rates.forces on this state, with the terms ``terms`` (``Terms``' fields) on; with
        Antuono's diffusion or the renormalised continuity (``diffusion`` = 2, ``renormalised``)
        the pre-pass prepass.renormalisation runs first (its output is kept in ``self.renorm``)."""
        o = Terms(**terms)
        n = len(self.x)
        radius = SUPPORT * self.h.max()
        _, (order, hstart, hnbr) = self.lists(radius)
        if p is None:
            p = eos.pressure_of(self.rho, self.rho0, self.c0)
        acc = np.zeros((n, 2))
        drho = np.zeros(n)
        grad = np.zeros((n if with_shift else 0, shifting.COLUMNS))
        v_visc = self.v if self.v_visc is None else self.v_visc
        rows = Rows(self.x, self.v, v_visc, self.rho, p, self.m, self.h, self.kind)
        lists = HalfLists(order, hstart, hnbr, n)
        n_renorm = n if (renormalised or o.diffusion == 2) else 0
        self.renorm = np.zeros((n_renorm, prepass.RENORM))
        consts = DensityConstants(norm(kernel, 2), SUPPORT)
        if n_renorm:
            arrays = prepass.PrepassArrays(np.zeros((n, prepass.RENORM)), self.renorm, np.empty(0))
            prepass.renormalisation(rows, lists, arrays, consts, prepass.options_for(
                kernel, o.repulsive, o.diffusion == 2, self.h, False))
        constants = rates.ForceConstants(
            norm(kernel, 2), SUPPORT, o.nu, self.rho0, self.c0, o.alpha, o.rep_d, o.rep_r0,
            o.body[0], o.body[1], self.dx ** 2, o.delta * self.c0, self.dx)
        options = rates.ForceOptions(
            kernel, o.laminar, o.artificial, o.repulsive, o.diffusion, renormalised,
            o.wall_diffusion, o.shift_form, o.shift_density, with_shift)
        rates.forces(rows, lists, rates.force_arrays(acc, drho, grad, self.renorm), constants,
                     options)
        return acc, drho, grad


def displaced_lattice(name, dx=0.1):
    """A 13 x 13 lattice whose middle particle moved 0.2 dx towards its right-hand neighbour:
    (State, positions, the middle row, dx)."""
    x = grid_points(13, 13, dx, 0.0, 0.0)
    mid = 13 * 6 + 6
    x[mid, 0] += 0.2 * dx
    return State(x, h=KERNELS[name][1] * dx, dx=dx), x, mid, dx


def perturbed_lattice(seed, nx=10, ny=9, dx=0.1, amp=0.15):
    rng = np.random.RandomState(seed)
    x = grid_points(nx, ny, dx, 0.0, 0.0) + rng.uniform(-amp, amp, (nx * ny, 2)) * dx
    return x, rng


def interior_rows(x, margin):
    lo = x.min(axis=0) + margin
    hi = x.max(axis=0) - margin
    return np.flatnonzero(np.all((x >= lo - 1e-12) & (x <= hi + 1e-12), axis=1))


# --- equation of state ---------------------------------------------------------------------------------
def test_tait_pressure_hand_values():
    """P = B((rho/rho0)^7 - 1), B = c0^2 rho0/7: zero at rho0, B at rho = 2^(1/7) rho0, -B/2 at
    rho = 2^(-1/7) rho0 (rho0 = 1000, c0 = 10: B = 1e5/7). The 7th power of a rounded 2^(1/7)
    carries ~7 ulps, hence rtol 1e-14."""
    b = 1e5 / 7.0
    rho = 1000.0 * np.array([1.0, 2.0 ** (1 / 7), 2.0 ** (-1 / 7)])
    p = eos.pressure_of(rho, 1000.0, 10.0)
    assert p[0] == 0.0
    np.testing.assert_allclose(p[1:], [b, -0.5 * b], rtol=1e-14)
    assert eos.sound_speed(1000.0 * 1.1, 1000.0, 10.0) == pytest.approx(10.0 * 1.1**3, rel=1e-15)


def test_tait_inverse_round_trips():
    """density(pressure(rho)) = rho and pressure(density(P)) = P over the range a run may reach
    (0.8 - 1.2 rho0), to round-off: the 7th power and 7th root amplify relative rounding by at most
    7, so rho to 1e-14; P = B(r^7 - 1) loses digits near P = 0, so P to 1e-14 of B."""
    rho0, c0 = 1000.0, 25.0
    b = c0 * c0 * rho0 / 7.0
    rho = np.linspace(800.0, 1200.0, 97)
    np.testing.assert_allclose(eos.density_of(eos.pressure_of(rho, rho0, c0), rho0, c0), rho, rtol=1e-14)
    p = np.linspace(-0.7 * b, 3.0 * b, 97)
    np.testing.assert_allclose(eos.pressure_of(eos.density_of(p, rho0, c0), rho0, c0), p, rtol=0,
                               atol=1e-14 * b)


# --- continuity, momentum, viscosity: the pair functions -------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
def test_continuity_pair_rate_sign_and_antisymmetry(name):
    """m_b v_ab . grad_a W_ab: positive for an approaching pair (density rises), negative for a
    receding one, zero for tangential motion; linear in v_ab, so it flips with the relative
    velocity, and b's rate (v_ba = -v_ab, grad_b W_ba = -grad_a W_ab) has the same sign as a's."""
    kernel, _ = KERNELS[name]
    h = 0.1
    xa, xb = np.array([0.1, 0.0]), np.array([0.0, 0.0])
    gx, gy = grad_ref(kernel, xa, xb, h)
    assert gx < 0.0 and gy == 0.0  # W decreases with distance
    approach = continuity.pair_rate(2.0, -1.0, 0.0, gx, gy)  # a moves towards b
    assert approach == pytest.approx(2.0 * -1.0 * gx, rel=1e-15) and approach > 0.0
    assert continuity.pair_rate(2.0, 1.0, 0.0, gx, gy) == -approach
    assert continuity.pair_rate(2.0, 0.0, 3.0, gx, gy) == 0.0
    assert continuity.pair_rate(2.0, 1.0, 0.0, -gx, -gy) == approach  # b's view, m_a = m_b
    assert continuity.pair_rate(2.0, 0.3, -0.4, 3.0, 4.0) == pytest.approx(2.0 * (0.9 - 1.6), rel=1e-15)


def test_p_over_rho2():
    assert momentum.p_over_rho2(2000.0, 1000.0) == 2e-3
    assert momentum.p_over_rho2(-50.0, 500.0) == -2e-4


def test_monaghan_viscosity_vanishes_for_receding_pairs():
    """Pi_ab = 0 when v_ab . r_ab >= 0 (receding or tangential), whatever mu_ab; for an approaching
    pair Pi_ab = -alpha cbar mu / rhobar > 0 (mu < 0), with mu = h v.r/(r^2 + eta^2)."""
    assert viscosity.monaghan_pi(0.1, 10.0, 20.0, 1000.0, 1002.0, 0.5, 0.3) == 0.0
    assert viscosity.monaghan_pi(0.1, 10.0, 20.0, 1000.0, 1002.0, 0.0, 0.0) == 0.0
    mu = viscosity.mu_ab(0.1, -0.02, 1.0 / (0.01 + 0.0001))
    assert mu == pytest.approx(0.1 * -0.02 / 0.0101, rel=1e-15)
    pi = viscosity.monaghan_pi(0.1, 10.0, 20.0, 1000.0, 1002.0, mu, -0.02)
    assert pi == pytest.approx(-0.1 * 15.0 * mu / 1001.0, rel=1e-15) and pi > 0.0


def test_morris_factor_hand_value():
    """m_b 4 nu (r_ab . grad_a W_ab) / ((rho_a + rho_b)(r^2 + eta^2)): negative (r . grad W < 0),
    so a_a = factor (v_a - v_b) pulls v_a towards v_b."""
    f = viscosity.morris_factor(0.01, 1e-3, 1000.0, 1010.0, -25.0, 1.0 / 0.0102)
    assert f == pytest.approx(0.01 * 4e-3 * -25.0 / (2010.0 * 0.0102), rel=1e-15)
    assert f < 0.0


@pytest.mark.parametrize("name", KERNELS)
def test_pair_through_forces_matches_hand_formulas(name):
    """One fluid pair through rates.forces: pressure, Morris viscosity and continuity as the paper's
    equations give them with the reference kernel (m, rho, P differ between the two particles).
    rtol 1e-12: a handful of operations each way, fused multiply-adds in the solver."""
    kernel, _ = KERNELS[name]
    h, nu = 0.1, 1e-3
    s = State(np.array([[0.0, 0.0], [0.09, 0.05]]), h=h)
    s.v[:] = [[0.2, -0.1], [-0.3, 0.4]]
    s.rho[:] = [1001.0, 998.0]
    s.m[:] = [10.0, 12.0]
    p = eos.pressure_of(s.rho, s.rho0, s.c0)
    acc, drho, _ = s.forces(kernel, nu=nu, laminar=True)
    g = grad_ref(kernel, s.x[0], s.x[1], h)
    rab = s.x[0] - s.x[1]
    vab = s.v[0] - s.v[1]
    pres = -s.m[1] * (p[0] / s.rho[0] ** 2 + p[1] / s.rho[1] ** 2) * g
    visc = s.m[1] * 4 * nu * (rab @ g) / ((s.rho[0] + s.rho[1]) * (rab @ rab + 0.01 * h * h)) * vab
    np.testing.assert_allclose(acc[0], pres + visc, rtol=1e-12)
    np.testing.assert_allclose(s.m[0] * acc[0], -s.m[1] * acc[1], rtol=1e-12)
    np.testing.assert_allclose(drho, [s.m[1] * vab @ g, s.m[0] * vab @ g], rtol=1e-12)
    assert vab @ rab < 0 and drho.min() > 0  # they approach: both densities rise


# --- rates.forces on a lattice: conservation ---------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("laminar,artificial", [(True, True), (False, True), (True, False)])
def test_pair_forces_conserve_linear_momentum(name, laminar, artificial):
    """Without walls and body force, sum_a m_a a_a = 0: each pair adds equal and opposite forces
    (random positions, velocities, densities and masses). Round-off: each pair force is computed
    once and added to both sides with the masses swapped, m_a (m_b e) vs m_b (m_a e), which differ
    by ~1 ulp of the pair force. Measured: |sum m a| <= 3e-17 sum |m a|; the bound 1e-14 allows pair
    forces ~100 times the net ones (a lattice near equilibrium) and fails for any pair term that is
    not antisymmetric (a 1e-14 relative asymmetry already shows)."""
    kernel, hdx = KERNELS[name]
    x, rng = perturbed_lattice(3)
    s = State(x, h=hdx * 0.1)
    s.v[:] = rng.normal(scale=0.05, size=s.v.shape)
    s.rho[:] = rng.uniform(990.0, 1010.0, len(x))
    s.m[:] *= rng.uniform(0.9, 1.1, len(x))
    acc, _, _ = s.forces(kernel, nu=1e-2, alpha=0.1, laminar=laminar, artificial=artificial)
    f = s.m[:, None] * acc
    scale = np.abs(f).sum()
    assert scale > 0.0
    assert np.abs(f.sum(axis=0)).max() < 1e-14 * scale


@pytest.mark.parametrize("name", KERNELS)
def test_pressure_and_artificial_viscosity_conserve_angular_momentum(name):
    """The pressure and Monaghan terms act along r_ab (central pair forces), so the total torque
    sum_a x_a x m_a a_a vanishes (positions ~1 from the origin, so lever arms are O(1)). Measured
    <= 4e-17 of sum |x x m a|; tolerance 1e-14 as for linear momentum. (Morris' term acts along
    v_ab, not r_ab, and does not conserve angular momentum: with it on, the same configuration gives
    7e-5, which is why it is off here.)"""
    kernel, hdx = KERNELS[name]
    x, rng = perturbed_lattice(4)
    x += [0.3, 0.7]
    s = State(x, h=hdx * 0.1)
    s.v[:] = rng.normal(scale=0.05, size=s.v.shape)
    s.rho[:] = rng.uniform(990.0, 1010.0, len(x))
    s.m[:] *= rng.uniform(0.9, 1.1, len(x))
    acc, _, _ = s.forces(kernel, alpha=0.5, artificial=True)
    f = s.m[:, None] * acc
    torque = s.x[:, 0] * f[:, 1] - s.x[:, 1] * f[:, 0]
    assert np.abs(torque).sum() > 0.0
    assert abs(torque.sum()) < 1e-14 * np.abs(torque).sum()


@pytest.mark.parametrize("name", KERNELS)
def test_forces_do_not_depend_on_storage_order(name):
    """The pair sums run in the global order of the lists (cell, id), so permuting the rows (ids
    travelling with them) gives bitwise the same accelerations and density rates per id."""
    kernel, hdx = KERNELS[name]
    x, rng = perturbed_lattice(5)
    s = State(x, h=hdx * 0.1)
    s.v[:] = rng.normal(scale=0.05, size=s.v.shape)
    s.rho[:] = rng.uniform(990.0, 1010.0, len(x))
    acc, drho, _ = s.forces(kernel, nu=1e-2, alpha=0.1, laminar=True, artificial=True)
    perm = rng.permutation(len(x))
    t = State(x[perm], h=hdx * 0.1)
    t.ids, t.v, t.rho = s.ids[perm], s.v[perm], s.rho[perm]
    acc_t, drho_t, _ = t.forces(kernel, nu=1e-2, alpha=0.1, laminar=True, artificial=True)
    np.testing.assert_array_equal(acc_t, acc[perm])
    np.testing.assert_array_equal(drho_t, drho[perm])


# --- Morris' Laplacian on a lattice -----------------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("y0", [0.0, 3.0])
def test_morris_laplacian_of_a_quadratic_on_the_lattice(name, y0):
    """With nu scaled by setup.laplacian_norm (as Scheme.evaluate does), Morris' term gives
    a = nu lap v exactly, up to round-off, for a quadratic velocity on every particle whose kernel
    support lies inside a regular lattice: v = (y^2 + x y + x, x^2 - 3 y^2 + 2 y) has lap v = (2, -4).
    The linear parts cancel by the lattice's symmetry and the norm is computed for this very sum.
    Tolerance: v_a - v_b, with |v| ~ (r_a/dx)^2 dx^2, carries rounding ~eps (r_a/dx)^2 dx^2 while
    the Laplacian sum is ~(v_a - v_b)/dx^2, so the relative error grows as eps (r_a/dx)^2 (r_a: the
    largest coordinate). Measured: at most 1.8 eps (1 + (r_a/dx)^2) (5e-13 at y0 = 3); the bound
    20 eps (1 + (r_a/dx)^2) leaves a margin of ~10. Without the norm the result is off by
    1/kappa - 1 (2e-2 for Wendland C2 at 1.414 dx, 1.6e-4 for the cubic spline at 1.3 dx), which
    this bound resolves."""
    kernel, hdx = KERNELS[name]
    dx, nu = 0.1, 1e-2
    h = hdx * dx
    x = grid_points(13, 13, dx, 0.0, y0)
    s = State(x, h=h, dx=dx)
    s.v[:, 0] = x[:, 1] ** 2 + x[:, 0] * x[:, 1] + x[:, 0]
    s.v[:, 1] = x[:, 0] ** 2 - 3 * x[:, 1] ** 2 + 2 * x[:, 1]
    kappa = laplacian_norm(kernel, h, dx)
    acc, _, _ = s.forces(kernel, nu=nu * kappa, laminar=True)
    inner = interior_rows(x, SUPPORT * h)
    assert len(inner) >= 25
    lap = acc[inner] / nu
    tol = 20 * EPS * (1 + (np.abs(x[inner]).max() / dx) ** 2)
    np.testing.assert_allclose(lap[:, 0], 2.0, rtol=tol)
    np.testing.assert_allclose(lap[:, 1], -4.0, rtol=tol)
    # the uncorrected sum is off by 1/kappa: the norm is what makes it exact
    plain, _, _ = s.forces(kernel, nu=nu, laminar=True)
    np.testing.assert_allclose(plain[inner] / nu, lap / kappa, rtol=tol)
    assert abs(1 / kappa - 1) > 10 * tol


def test_laplacian_norm_documented_values():
    """setup.laplacian_norm's docstring: kappa = 1.020 (Wendland C2, h = 1.414 dx) and 1.0002 (cubic
    spline, h = 1.3 dx), independent of the resolution."""

    for dx in (0.1, 0.0125):
        assert laplacian_norm(WENDLAND_C2, 1.414 * dx, dx) == pytest.approx(1.020, abs=5e-4)
        assert laplacian_norm(CUBIC_SPLINE, 1.3 * dx, dx) == pytest.approx(1.0002, abs=5e-5)
    assert laplacian_norm(WENDLAND_C2, 0.1414, 0.1) == pytest.approx(
        laplacian_norm(WENDLAND_C2, 0.01414, 0.01), rel=1e-12)

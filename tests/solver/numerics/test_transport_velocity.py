"""The transport-velocity formulation (solver/numerics/physics/transport_velocity.py, solver/numerics/transport_pass.py;
Adami, Hu & Adams 2013): the background-pressure push a^b = -(p_b/m_a) sum_b (V_a^2 + V_b^2)
grad_a W_ab, the extra stress (1/m_a) sum_b (V_a^2 + V_b^2) (A_a + A_b)/2 . grad_a W_ab with
A = rho v dv^T, and the continuity rate sum_b m_b (dv_a - dv_b) . grad_a W_ab, checked against
what they approximate on a lattice (0, div A / rho, -rho div dv) and against momentum conservation."""
import numpy as np
import pytest

from solver.numerics.kernels import CUBIC_SPLINE, SUPPORT, norm
from solver.numerics.neighbours import Grid
from solver.contract.particles import grid_points
from solver.numerics.pair_loop import HalfLists, Rows
from solver.numerics.transport_pass import (TransportArrays, TransportConstants, TransportOptions,
                                   accelerations)

DX = 0.01
H = 1.3 * DX
RHO = 1000.0
P_B = 1e4


def passes(x, v, dv, kind=None, rho=None):
    n = len(x)
    kind = np.zeros(n, dtype=np.int8) if kind is None else kind
    rho = np.full(n, RHO) if rho is None else rho
    m = rho * DX * DX
    h = np.full(n, H)
    radius = SUPPORT * H
    grid = Grid(x.min(axis=0) - radius, x.max(axis=0) + radius, radius)
    _, (order, hstart, hnbr) = grid.lists(x, np.arange(n, dtype=np.int64), kind, n, radius)
    push, acc, drho = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n)
    accelerations(Rows(x, v, v, rho, rho, m, h, kind), HalfLists(order, hstart, hnbr, n),
                  TransportArrays(dv, push, acc, drho),
                  TransportConstants(norm(CUBIC_SPLINE, 2), SUPPORT, P_B),
                  TransportOptions(CUBIC_SPLINE, False))
    return push, acc, drho, m


def interior(x, margin=3 * H):
    lo, hi = x.min(axis=0) + margin, x.max(axis=0) - margin
    return np.all((x > lo) & (x < hi), axis=1)


def test_no_push_on_a_lattice_and_a_restoring_push_off_it():
    """On a regular lattice the sum of V^2 grad W cancels by symmetry: a^b = 0 to round-off
    (|p_b grad W V / rho| ~ 1e3 here, so 1e-9 is round-off). A particle moved by 0.1 dx towards
    +x is pushed back towards -x."""
    x = grid_points(20, 20, DX, 0.0, 0.0)
    zero = np.zeros_like(x)
    push, _, _, _ = passes(x, zero, zero)
    assert np.abs(push[interior(x)]).max() < 1e-9
    k = 210  # an interior particle
    assert interior(x)[k]
    x[k, 0] += 0.1 * DX
    push, _, _, _ = passes(x, zero, zero)
    assert push[k, 0] < 0.0 and abs(push[k, 1]) < 1e-3 * abs(push[k, 0])


def test_push_and_extra_stress_conserve_momentum():
    """Each pair adds equal and opposite forces: sum_a m_a a_a = 0 to round-off on a disordered
    cloud with random v and dv (relative to sum_a m_a |a_a|: 1e-12)."""
    rng = np.random.RandomState(0)
    x = grid_points(16, 16, DX, 0.0, 0.0) + rng.uniform(-0.2, 0.2, (256, 2)) * DX
    v = rng.normal(size=(256, 2))
    dv = 0.01 * rng.normal(size=(256, 2))
    push, acc, drho, m = passes(x, v, dv, rho=RHO * rng.uniform(0.99, 1.01, 256))
    for field in (push, acc):
        total = (m[:, None] * field).sum(axis=0)
        assert np.abs(total).max() < 1e-12 * (m[:, None] * np.abs(field)).sum()


@pytest.mark.parametrize("component", [0, 1])
def test_extra_stress_is_the_divergence_of_rho_v_dv_over_rho(component):
    """v = (0.3, -0.2) uniform, dv linear: dv_x = 0.02 x (component 0) or dv_y = 0.05 y, so
    A = rho v dv^T and div A / rho = v (d dv_x/dx) = 0.02 v, resp. v (d dv_y/dy) = 0.05 v. At interior
    lattice particles the pair sum gives it times the lattice normalisation g (gradient_norm)
    (1 in the continuum, 1.0105 for the cubic spline at 1.3 dx, computed here independently):
    exact then to round-off (1e-9 relative)."""
    x = grid_points(24, 24, DX, 0.0, 0.0)
    v = np.tile([0.3, -0.2], (len(x), 1))
    dv = np.zeros_like(x)
    slope = 0.02 if component == 0 else 0.05
    dv[:, component] = slope * x[:, component]
    _, acc, drho, _ = passes(x, v, dv)
    inside = interior(x)
    g = gradient_norm()
    np.testing.assert_allclose(acc[inside], np.tile(g * slope * v[0], (inside.sum(), 1)), rtol=1e-9)
    # and the continuity rate is -rho div dv
    np.testing.assert_allclose(drho[inside], -RHO * g * slope, rtol=1e-9)


def gradient_norm():
    """sum_b V (x_b - x_a) d W_ab/d x_a over a lattice (<grad f> = sum_b V (f_b - f_a) grad_a W_ab
    = g grad f for linear f), the cubic spline in numpy."""
    k = np.arange(-3, 4) * DX
    bx, by = np.meshgrid(k, k)
    r = np.hypot(bx, by).ravel()
    q = r / H
    dwdq = np.where(q < 1, -3 * q + 2.25 * q ** 2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
    dwdx = norm(CUBIC_SPLINE, 2) / H ** 3 * dwdq * np.divide(-bx.ravel(), r, where=r > 0,
                                                             out=np.zeros_like(r))
    return float(np.sum(DX * DX * bx.ravel() * dwdx))


def test_walls_are_not_pushed_but_push_the_fluid():
    """A wall row (kind 1) next to a fluid row: the wall's push and extra-stress acceleration are 0;
    the fluid next to the wall, on the same lattice, feels no push (the wall completes its support)."""
    x = grid_points(20, 20, DX, 0.0, 0.0)
    kind = np.where(x[:, 1] < 4 * DX, 1, 0).astype(np.int8)
    v = np.zeros_like(x)
    dv = np.zeros_like(x)
    push, acc, _, _ = passes(x, v, dv, kind=kind)
    assert np.all(push[kind == 1] == 0.0) and np.all(acc[kind == 1] == 0.0)
    near = (kind == 0) & (x[:, 1] < 6 * DX) & (x[:, 0] > 4 * DX) & (x[:, 0] < 15 * DX)
    assert np.abs(push[near]).max() < 1e-9

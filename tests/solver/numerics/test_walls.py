"""The wall terms: the wall extrapolation pass (solver/numerics/wall_pass.py, physics/walls.py) and the
repulsive force, alone and through the force pass (rates.forces via test_physics_terms.State)."""
import numpy as np
import pytest

from solver.numerics.density_passes import DensityConstants
from solver.numerics.kernels import SUPPORT, norm
from solver.numerics.neighbours import Grid
from solver.numerics.pair_loop import FullLists, Rows
from solver.contract.particles import grid_points
from solver.numerics.physics import walls
from solver.numerics.wall_pass import WallOptions, extrapolate
from tests.solver.numerics.test_physics_terms import FLUID, KERNELS, WALL, State, w_ref


# --- walls ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", KERNELS)
def test_wall_velocity_is_extrapolated_from_the_fluid(name):
    """wall_pass.extrapolate: an owned wall particle gets v_w = 2 v_wall - sum_f v_f W_wf / sum_f W_wf
    over its fluid neighbours f (wall neighbours excluded, W at h_wf = (h_w + h_f)/2) and, with
    pressure, P_w = sum_f P_f W_wf / sum_f W_wf; fluid rows get v_visc = v; a wall particle with no
    fluid within reach keeps its prescribed velocity and gets P = 0.
    rtol 1e-13: ratios of ~15-term sums of one sign; the velocities have mixed signs, so the sums
    are compared against the sums of |terms|."""
    kernel, hdx = KERNELS[name]
    dx = 0.1
    rng = np.random.RandomState(6)
    fluid = grid_points(8, 4, dx, 0.0, 0.0) + rng.uniform(-0.1, 0.1, (32, 2)) * dx
    wall = grid_points(8, 3, dx, 0.0, -3 * dx)
    lone = np.array([[5.0, -5.0]])
    x = np.concatenate([fluid, wall, lone])
    kind = np.array([FLUID] * 32 + [WALL] * 25, dtype=np.int8)
    n = len(x)
    h = hdx * dx * rng.uniform(0.95, 1.05, n)
    v = np.zeros((n, 2))
    v[:32] = rng.normal(size=(32, 2))
    v[32:] = 7.0  # wall particles' own v must not enter
    wall_v = np.zeros((n, 2))
    wall_v[32:] = [0.25, -0.5]
    p = rng.uniform(-10.0, 100.0, n)
    radius = SUPPORT * h.max() * 1.1  # a list with a skin: pairs beyond 2 h_ab must be dropped
    g = Grid(x[:56].min(axis=0) - radius, x[:56].max(axis=0) + radius, radius)
    (nbr_start, nbr), _ = g.lists(x, np.arange(n), kind, n, radius)
    v_visc = np.full((n, 2), np.nan)
    p_out = p.copy()
    consts = DensityConstants(norm(kernel, 2), SUPPORT)
    lists = FullLists(nbr_start, nbr, n)
    extrapolate(Rows(x, v, v_visc, np.ones(n), p_out, np.ones(n), h, kind), lists, wall_v, consts,
                WallOptions(kernel, 2, True))
    np.testing.assert_array_equal(v_visc[:32], v[:32])
    np.testing.assert_array_equal(p_out[:32], p[:32])
    seen = 0
    alone = [56]
    for i in range(32, 56):
        r = np.hypot(*(x[i] - x[:32]).T)
        wt = w_ref(kernel, r, 0.5 * (h[i] + h[:32]))
        if wt.sum() == 0.0:  # the deepest wall layer can be out of every fluid particle's reach
            alone.append(i)
            continue
        seen += 1
        mean_v = (wt[:, None] * v[:32]).sum(axis=0) / wt.sum()
        mean_abs = (wt[:, None] * np.abs(v[:32])).sum(axis=0) / wt.sum()
        np.testing.assert_allclose(v_visc[i], 2 * wall_v[i] - mean_v, rtol=0, atol=1e-13 * mean_abs.max())
        assert p_out[i] == pytest.approx((wt * p[:32]).sum() / wt.sum(), rel=1e-13)
    assert seen >= 16  # two wall layers at least see fluid
    np.testing.assert_array_equal(v_visc[alone], wall_v[alone])
    assert np.all(p_out[alone] == 0.0)
    # without pressure extrapolation, p_out is left alone
    p_keep = p.copy()
    extrapolate(Rows(x, v, v_visc, np.ones(n), p_keep, np.ones(n), h, kind), lists, wall_v, consts,
                WallOptions(kernel, 2, False))
    np.testing.assert_array_equal(p_keep, p)


def test_repulsive_factor_zero_beyond_r0():
    """D((r0/r)^12 - (r0/r)^4)/r^2 for r < r0 (positive: it pushes the fluid away along r_ab) and
    exactly 0 at and beyond r0; hand value at r = r0/2: D (2^12 - 2^4) / (r0/2)^2."""
    d, r0 = 100.0, 0.1
    for r in (r0, 1.0000001 * r0, 1.5 * r0, 30 * r0):
        assert walls.repulsive_factor(d, r0, r * r) == 0.0
    assert walls.repulsive_factor(d, r0, 0.25 * r0 * r0) == pytest.approx(d * (4096 - 16) / (0.25 * r0 * r0),
                                                                          rel=1e-14)
    assert walls.repulsive_factor(d, r0, (0.999 * r0) ** 2) > 0.0


@pytest.mark.parametrize("name", KERNELS)
def test_repulsive_wall_acts_only_within_r0(name):
    """Through rates.forces with repulsive walls (viscosity off): a fluid particle 1.5 r0 from a
    wall particle, well within the kernel support, feels nothing from it (no pressure force from
    repulsive walls) and its density does not change; at r0/2 it is pushed straight away by
    D((r0/r)^12 - (r0/r)^4) r_ab / r^2; the wall particle's rates are zero."""
    kernel, _ = KERNELS[name]
    h, r0, d = 0.1, 0.05, 4.0
    for dist, expect in ((1.5 * r0, 0.0), (0.5 * r0, d * (2.0**12 - 2.0**4) / (0.5 * r0))):
        s = State(np.array([[0.0, dist], [0.0, 0.0]]), kind=[FLUID, WALL], h=h)
        s.rho[:] = [1003.0, 1010.0]  # nonzero pressures, which must not act
        s.v[0] = [0.0, -0.3]
        acc, drho, _ = s.forces(kernel, repulsive=True, rep_d=d, rep_r0=r0)
        np.testing.assert_allclose(acc[0], [0.0, expect], rtol=1e-13, atol=0)
        assert np.all(acc[1] == 0.0) and np.all(drho == 0.0)

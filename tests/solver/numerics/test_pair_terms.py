"""The scalar pair terms and the pair preamble (solver/numerics/pair_loop.py, solver/numerics/physics/) against exact
values: each takes one pair's numbers and returns its contributions, writing no array."""
import math

import numpy as np
import pytest

from solver.numerics.kernels import CUBIC_SPLINE, WENDLAND_C2, gradient_factor, norm
from solver.numerics.pair_loop import pair_factor, pair_geometry
from solver.numerics.physics import eos, renormalisation, shifting, walls
from solver.numerics.physics.gradients import difference_gradient


def test_difference_gradient_is_v_b_d_grad_w():
    assert difference_gradient(0.5, 4.0, 2.0, -1.0) == (4.0, -2.0)
    assert difference_gradient(0.5, 0.0, 2.0, -1.0) == (0.0, -0.0)


def test_moment_pair_is_the_outer_product_of_x_b_minus_x_a_and_the_gradient():
    # (dx, dy) = x_a - x_b = (1, 2), grad W = (3, 5): (x_b - x_a) (x) grad W = -[[3, 5], [6, 10]]
    assert renormalisation.moment_pair(1.0, 2.0, 3.0, 5.0) == (-3.0, -5.0, -10.0)


def test_the_shifting_weights_of_both_forms():
    assert shifting.skillen_weights(0.01, 0.5, 4.0) == (0.01, 0.01 * 4.0 * 0.5)
    f, c = shifting.delta_plus_weights(0.01, 0.5, 0.25, 4.0)
    assert f == 0.01 * (1.0 + shifting.TENSILE_R * 2.0 ** shifting.TENSILE_N)
    assert c == 0.01 * 4.0 * 0.5
    assert shifting.delta_plus_weights(0.01, 0.0, 0.25, 4.0) == (0.01, 0.0)  # W = 0: V0 alone


def test_the_extrapolated_wall_state_and_a_wall_without_fluid():
    vx, vy, p = walls.extrapolated(2.0, 1.0, -3.0, 50.0, 0.25, 0.0)
    assert (vx, vy, p) == (2 * 0.25 - 0.5, 1.5, 25.0)
    assert walls.extrapolated(0.0, 0.0, 0.0, 0.0, 0.25, -1.0) == (0.25, -1.0, 0.0)


def test_the_scalar_tait_inverse_is_the_array_form():
    p = np.array([-2000.0, 0.0, 35.0, 1e5, -1e12])
    expected = eos.density_of(p, 1000.0, 10.0)
    assert [eos.density_at(pi, 1000.0, 10.0) for pi in p] == list(expected)
    assert eos.density_at(0.0, 1000.0, 10.0) == 1000.0


@pytest.mark.parametrize("const_h", [False, True])
def test_the_pair_preamble(const_h):
    """r_ab = x_a - x_b, h_ab = (h_a + h_b)/2 (the given constant h when ``const_h``), inside the
    support 2 h_ab; F_ab = kernels.gradient_factor and grad W = F_ab r_ab, zero outside and for
    the particle itself."""
    dx, dy, r2, hij, inside = pair_geometry(1.0, 2.0, 0.1, 0.9, 2.05, 0.12, 2.0, const_h, 0.11)
    assert (dx, dy) == (1.0 - 0.9, 2.0 - 2.05) and r2 == dx * dx + dy * dy
    assert hij == (0.11 if const_h else 0.5 * (0.1 + 0.12)) and inside
    assert not pair_geometry(0.0, 0.0, 0.1, 0.3, 0.0, 0.1, 2.0, const_h, 0.1)[4]
    x = np.array([[1.0, 2.0], [0.9, 2.05], [1.0, 2.0], [5.0, 5.0]])
    h = np.array([0.1, 0.12, 0.1, 0.1])
    for kernel in (CUBIC_SPLINE, WENDLAND_C2):
        s = norm(kernel, 2)
        inside, fx, fy, f, gx, gy = pair_factor(x, h, 0, 1, kernel, s, 2.0, const_h, 0.11)
        h_ab = 0.11 if const_h else 0.5 * (0.1 + 0.12)
        assert inside and f == gradient_factor(kernel, s, 1.0 / h_ab, r2)
        assert (gx, gy) == (f * fx, f * fy) and f < 0.0
        assert pair_factor(x, h, 0, 2, kernel, s, 2.0, const_h, 0.11)[0] is False  # itself
        assert pair_factor(x, h, 0, 3, kernel, s, 2.0, const_h, 0.11)[3:] == (0.0, 0.0, 0.0)


def test_the_preamble_sees_a_nan_position():
    """A NaN position counts as inside the support, so that its NaN reaches the state check."""
    assert pair_geometry(math.nan, 0.0, 0.1, 0.0, 0.0, 0.1, 2.0, False, 0.0)[4]

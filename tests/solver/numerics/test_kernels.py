"""Kernels: normalised, compactly supported, with a consistent and antisymmetric gradient."""
import numpy as np
import pytest

from solver.numerics.kernels import CUBIC_SPLINE, WENDLAND_C2, dwdr, dwdr_over_r, norm, w, w_q
from solver.numerics.pair_loop import HalfLists, Rows
from solver.numerics.rates import ForceConstants, ForceOptions, force_arrays, forces

KERNELS = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2}


def radial_integral(kernel, h, n=200001):
    """int_0^2h W(r) 2 pi r dr by Simpson's rule (2D)."""
    r = np.linspace(0.0, 2.0 * h, n)
    s = norm(kernel, 2)
    f = np.array([w(kernel, ri, h, s, 2) for ri in r]) * 2.0 * np.pi * r
    dr = r[1] - r[0]
    return dr / 3.0 * (f[0] + f[-1] + 4.0 * f[1:-1:2].sum() + 2.0 * f[2:-1:2].sum())


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("h", [1e-5, 1.0])
def test_kernel_integrates_to_one(name, h):
    assert abs(radial_integral(KERNELS[name], h) - 1.0) < 1e-6


@pytest.mark.parametrize("name", KERNELS)
def test_kernel_vanishes_beyond_support(name):
    k = KERNELS[name]
    s = norm(k, 2)
    assert w(k, 2.0, 1.0, s, 2) == 0.0 and dwdr(k, 2.0, 1.0, s, 2) == 0.0
    assert w(k, 3.0, 1.0, s, 2) == 0.0


@pytest.mark.parametrize("name", KERNELS)
def test_derivative_matches_finite_difference(name):
    k = KERNELS[name]
    s = norm(k, 2)
    for r in np.linspace(0.05, 1.95, 39):
        e = 1e-6
        fd = (w(k, r + e, 1.0, s, 2) - w(k, r - e, 1.0, s, 2)) / (2 * e)
        assert dwdr(k, r, 1.0, s, 2) == pytest.approx(fd, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", KERNELS)
def test_pair_forces_are_equal_and_opposite(name):
    """grad_a W_ab = -grad_b W_ba as the force pass computes it: m_a a_a = -m_b a_b for a lone pair."""
    k = KERNELS[name]
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform(0, 1.5, (2, 2))
        v = rng.normal(size=(2, 2))
        rho = rng.uniform(990, 1010, 2)
        p = rng.uniform(-5, 5, 2)
        m = rng.uniform(0.5, 2.0, 2)
        h = np.ones(2)
        acc = np.zeros((2, 2))
        drho = np.zeros(2)
        order = np.array([0, 1])
        hstart = np.array([0, 1, 1])
        hnbr = np.array([1], dtype=np.int32)
        rows = Rows(x, v, v, rho, p, m, h, np.zeros(2, np.int8))
        consts = ForceConstants(norm(k, 2), 2.0, 1e-3, 1000.0, 10.0, 0.5, 0.0, 1.0, 0.0, 0.0, 1.0,
                                0.0, 1.0)
        forces(rows, HalfLists(order, hstart, hnbr, 2),
               force_arrays(acc, drho, np.zeros((0, 8)), np.zeros((0, 5))), consts,
               ForceOptions(k, True, True, False, 0, False, False, 0))
        np.testing.assert_allclose(m[0] * acc[0], -m[1] * acc[1], rtol=1e-13, atol=1e-300)


def test_the_cubic_splines_pieces_are_the_papers_to_the_bit():
    """The branch-free cubic spline (both pieces computed, one selected) gives each piece's own
    expression bitwise, on both sides of q = 1 and at it: W(q) = 1 - 3/2 q^2 + 3/4 q^3 or
    1/4 (2 - q)^3, and (1/r) dW/dr = -3 + 9/4 q or -3/4 (2 - q)^2 / q (units of s/h^d, s/h^(d+2))."""
    q = np.concatenate([np.linspace(0.0, 1.999, 4001), [np.nextafter(1.0, 0.0), 1.0,
                                                        np.nextafter(1.0, 2.0)]])
    s, h = norm(CUBIC_SPLINE, 2), 0.7
    for qi in q:
        t = 2.0 - qi
        inner = qi < 1.0
        assert w_q(CUBIC_SPLINE, qi) == (1.0 - 1.5 * qi * qi + 0.75 * qi * qi * qi if inner
                                         else 0.25 * t * t * t)
        assert dwdr_over_r(CUBIC_SPLINE, qi) == (-3.0 + 2.25 * qi if inner else -0.75 * t * t / qi)
        r = qi * h
        qr = r / h
        tr = 2.0 - qr
        assert w(CUBIC_SPLINE, r, h, s, 2) == (s / (h * h) * (1.0 - 1.5 * qr * qr + 0.75 * qr * qr * qr)
                                               if qr < 1.0 else s / (h * h) * 0.25 * tr * tr * tr)

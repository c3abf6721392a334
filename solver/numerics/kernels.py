"""Smoothing kernels W(r, h) and dW/dr, both with support 2h.

Cubic B-spline (M4), paper eq. (5), Monaghan (1992):
    W(q) = s/h^d { 1 - 3/2 q^2 + 3/4 q^3  (0 <= q < 1);  1/4 (2 - q)^3  (1 <= q < 2);  0 (q >= 2) }
    s = 10/(7 pi) in 2D, 1/pi in 3D.
Wendland C2 (Wendland 1995; Dehnen & Aly 2012), written with support 2h:
    2D: W(q) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1),   3D: W(q) = 21/(16 pi h^3) (1 - q/2)^4 (2q + 1).

grad_a W_ab = (r_ab / r) dW/dr.  Kernels are chosen by an integer id (CUBIC_SPLINE, WENDLAND_C2) so
the fused pair loops stay plain, cacheable numba functions.
"""
import math

from numba import njit

from solver.contract.kernel_ids import CUBIC_SPLINE, KERNEL_IDS, SUPPORT, WENDLAND_C2  # noqa: F401


@njit(cache=True)
def norm(kernel, dim):
    """Normalisation s such that W = s / h^d f(q) integrates to 1."""
    if kernel == CUBIC_SPLINE:
        return 10.0 / (7.0 * math.pi) if dim == 2 else 1.0 / math.pi
    return 7.0 / (4.0 * math.pi) if dim == 2 else 21.0 / (16.0 * math.pi)


@njit(cache=True, inline="always")
def w(kernel, r, h, s, dim):
    """W(r, h) with precomputed normalisation s (see ``norm``)."""
    q = r / h
    hd = h * h if dim == 2 else h * h * h
    if q >= 2.0:
        return 0.0
    if kernel == CUBIC_SPLINE:  # both pieces, then a select (see dwdr_over_r)
        t = 2.0 - q
        inner = s / hd * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        outer = s / hd * 0.25 * t * t * t
        return inner if q < 1.0 else outer
    t = 1.0 - 0.5 * q
    t2 = t * t
    return s / hd * t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def dwdr(kernel, r, h, s, dim):
    """dW/dr (r, h); zero at and beyond r = 2h."""
    q = r / h
    hd1 = h * h * h if dim == 2 else h * h * h * h
    if q >= 2.0:
        return 0.0
    if kernel == CUBIC_SPLINE:
        if q < 1.0:
            return s / hd1 * (-3.0 * q + 2.25 * q * q)
        t = 2.0 - q
        return s / hd1 * (-0.75 * t * t)
    t = 1.0 - 0.5 * q
    return s / hd1 * (-5.0 * q) * t * t * t


@njit(cache=True, inline="always")
def dwdr_over_r(kernel, q):
    """(1/r) dW/dr in units of s/h^(d+2), as a function of q = r/h < 2.

    Multiplying by s/h^(d+2) gives (1/r) dW/dr, so grad_a W_ab = r_ab * that.
    """
    if kernel == CUBIC_SPLINE:
        # Branch-free: in a pair loop q < 1 is a coin toss, and a mispredicted branch cost more
        # than the division. Dividing the inner piece by 1.0 leaves its bits as they were.
        inner = q < 1.0
        t = 2.0 - q
        num = -3.0 + 2.25 * q if inner else -0.75 * t * t
        return num / (1.0 if inner else q)
    t = 1.0 - 0.5 * q
    return -5.0 * t * t * t


@njit(cache=True, inline="always")
def gradient_factor(kernel, s, inv_h, r2):
    """F_ab = (1/r) dW/dr at r^2 = ``r2`` with h = 1/``inv_h``, so that grad_a W_ab = F_ab r_ab:
    s/h^(d+2) times ``dwdr_over_r``. Every pair pass takes it from here, so the force pass can use
    the factor that the pre-pass kept for the same pair (prepass.py) and get the same bits."""
    return s * inv_h * inv_h * inv_h * inv_h * dwdr_over_r(kernel, r2 ** 0.5 * inv_h)


@njit(cache=True, inline="always")
def w_q(kernel, q):
    """W in units of s/h^d as a function of q = r/h (no division), zero for q >= 2."""
    if q >= 2.0:
        return 0.0
    if kernel == CUBIC_SPLINE:  # both pieces, then a select (see dwdr_over_r)
        t = 2.0 - q
        inner = 1.0 - 1.5 * q * q + 0.75 * q * q * q
        outer = 0.25 * t * t * t
        return inner if q < 1.0 else outer
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * (2.0 * q + 1.0)

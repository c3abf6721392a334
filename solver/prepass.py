"""The renormalisation pre-pass: the matrix L of the renormalised continuity equation and
Antuono et al.'s renormalised density gradient, each pair of the half lists once, before the force
pass of the same evaluation (solver/rates.py), which reads them and the kernel factor of each pair
kept here. The terms are in solver/physics/renormalisation.py and density_diffusion.py.
"""
from functools import lru_cache

import numpy as np
from numba import njit

from solver.kernels import gradient_factor
from solver.physics import density_diffusion
from solver.physics import renormalisation as renormalisation_terms
from solver.rates import PAIR_MATH, constant


RENORM = 5  # per row: L_xx, L_xy, L_yy (renormalisation.py), <grad rho>^L (2, density_diffusion.py)


def renormalisation(x, rho, m, h, kind, order, hstart, hnbr, n_own, kernel, s, support,
                    repulsive, with_gradient, sums, out, pair_f=None):
    """The renormalisation matrix L of every owned fluid row and (``with_gradient``) Antuono et
    al.'s renormalised density gradient <grad rho>^L = L sum_b (rho_b - rho_a) grad_a W_ab V_b,
    over the pairs of a fluid row with fluid and dynamic-wall rows, visiting each pair once in the
    global order of the half lists (so it is bitwise the same on any number of ranks). Wall rows
    get L = identity and a zero gradient. ``out``: RENORM columns per row; ``sums``: as many.
    ``pair_f`` (one per half-list pair, or None): where to keep each pair's kernel factor
    F_ab = (1/r) dW/dr, 0 for a pair beyond the support, for the force pass of the same
    evaluation (``forces``' ``pair_f``), which then need not compute it again.
    Compiled once per (kernel, repulsive, with_gradient, constant h, keeping F)
    (``renormalisation_pass``)."""
    bind_renormalisation(x, rho, m, h, kind, order, hstart, hnbr, n_own, kernel, s, support,
                         repulsive, with_gradient, sums, out, pair_f)()


def bind_renormalisation(x, rho, m, h, kind, order, hstart, hnbr, n_own, kernel, s, support,
                         repulsive, with_gradient, sums, out, pair_f=None):
    """``renormalisation`` bound to its rows and options: returns ``call()`` (as ``bind_forces``)."""
    keep_f = pair_f is not None
    fn = renormalisation_pass(kernel, bool(repulsive), bool(with_gradient), bool(constant(h)), keep_f)
    args = (x, rho, m, h, kind, order, hstart, hnbr, n_own, s, support, sums, out,
            pair_f if keep_f else np.empty(0))
    return lambda: fn(*args)


@lru_cache(maxsize=None)
def renormalisation_pass(kernel, repulsive, with_gradient, const_h, keep_f=False):
    """``renormalisation`` for one combination of options (closure constants, as ``pair_pass``).
    With a constant h, h_ab = (h_a + h_b)/2 = h exactly, so its fixed factors are the same numbers."""

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(x, rho, m, h, kind, order, hstart, hnbr, n_own, s, support, sums, out, pair_f):
        n_all = x.shape[0]
        for j in range(n_all):
            for c in range(RENORM):
                sums[j, c] = 0.0
        h_const = h[0] if n_all else 1.0
        rs_const = support * h_const
        inv_h_const = 1.0 / h_const
        for a in range(n_all):
            i = np.uint32(order[a])
            fluid_i = kind[i] == 0
            vol_i = m[i] / rho[i]
            for k in range(hstart[a], hstart[a + 1]):
                j = np.uint32(hnbr[k])
                fluid_j = kind[j] == 0
                if repulsive and not (fluid_i and fluid_j):
                    if keep_f:
                        pair_f[k] = 0.0
                    continue
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                r2 = dx * dx + dy * dy
                if const_h:
                    rs = rs_const
                    inv_h = inv_h_const
                else:
                    hij = 0.5 * (h[i] + h[j])
                    rs = support * hij
                    inv_h = 1.0 / hij
                if r2 >= rs * rs or r2 == 0.0:
                    if keep_f:
                        pair_f[k] = 0.0
                    continue
                f = gradient_factor(kernel, s, inv_h, r2)
                if keep_f:
                    pair_f[k] = f
                gx = f * dx
                gy = f * dy
                vol_j = m[j] / rho[j]
                renormalisation_terms.accumulate(sums, i, j, dx, dy, gx, gy, vol_i, vol_j)
                if with_gradient:
                    density_diffusion.accumulate_gradient(sums, 3, i, j, gx, gy, vol_i, vol_j,
                                                          rho[i], rho[j])
        for i in range(n_own):
            if kind[i] != 0:
                out[i, 0] = 1.0
                out[i, 1] = 0.0
                out[i, 2] = 1.0
                out[i, 3] = 0.0
                out[i, 4] = 0.0
                continue
            lxx, lxy, lyy = renormalisation_terms.invert(sums[i, 0], sums[i, 1], sums[i, 2])
            out[i, 0] = lxx
            out[i, 1] = lxy
            out[i, 2] = lyy
            out[i, 3], out[i, 4] = renormalisation_terms.apply(lxx, lxy, lyy, sums[i, 3],
                                                               sums[i, 4])

    return pass_

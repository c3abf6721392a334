"""The renormalisation pre-pass: the matrix L of the renormalised continuity equation and
Antuono et al.'s renormalised density gradient, each pair of the half lists once, before the force
pass of the same evaluation (solver/numerics/rates.py), which reads them and the kernel factor of each pair
kept here. The terms are in solver/numerics/physics/renormalisation.py and gradients.py; the records in
solver/numerics/pair_loop.py.
"""
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.numerics.pair_loop import PAIR_MATH, add_to_both, bound_call, constant, pair_factor, row
from solver.numerics.physics import renormalisation as renormalisation_terms
from solver.numerics.physics.gradients import difference_gradient

RENORM = 5  # per row: L_xx, L_xy, L_yy (renormalisation.py), <grad rho>^L (2, density_diffusion.py)


class PrepassOptions(NamedTuple):
    kernel: int           # kernels.CUBIC_SPLINE | WENDLAND_C2
    repulsive: bool       # repulsive walls: their pairs are left out
    with_gradient: bool   # also Antuono's renormalised density gradient
    const_h: bool         # every row has the same h (pair_loop.constant)
    keep_f: bool = False  # keep each pair's kernel factor for the force pass


class PrepassArrays(NamedTuple):
    sums: np.ndarray    # (rows, RENORM) work: the moment matrix M and the plain density gradient
    out: np.ndarray     # (rows, RENORM) L and <grad rho>^L of every row
    pair_f: np.ndarray  # one kernel factor per half-list pair (empty unless keep_f)


def renormalisation(rows, lists, arrays, consts, options):
    """The renormalisation matrix L of every owned fluid row and (``with_gradient``) Antuono et
    al.'s renormalised density gradient <grad rho>^L = L sum_b (rho_b - rho_a) grad_a W_ab V_b,
    over the pairs of a fluid row with fluid and dynamic-wall rows, visiting each pair once in the
    global order of the half lists (so it is bitwise the same on any number of ranks). Wall rows
    get L = identity and a zero gradient. With ``keep_f``, ``arrays.pair_f`` keeps each pair's
    kernel factor F_ab = (1/r) dW/dr, 0 for a pair beyond the support, for the force pass of the
    same evaluation (rates.ForceArrays.pair_f), which then need not compute it again.
    ``consts``: density_passes.DensityConstants (s, support)."""
    renormalisation_pass(options)(rows, lists, arrays, consts)


def bind_renormalisation(rows, lists, arrays, consts, options):
    """``renormalisation`` bound to its records: returns ``call()`` (as rates.bind_forces)."""
    return bound_call(renormalisation_pass(options), rows, lists, arrays, consts)


def options_for(kernel, repulsive, with_gradient, h, keep_f):
    """The PrepassOptions of rows with smoothing lengths ``h`` (the constant-h test made here)."""
    return PrepassOptions(int(kernel), bool(repulsive), bool(with_gradient), bool(constant(h)),
                          bool(keep_f))


@lru_cache(maxsize=None)
def renormalisation_pass(options):
    """``renormalisation`` for one combination of options (closure constants, as rates.pair_pass).
    With a constant h, h_ab = (h_a + h_b)/2 = h exactly, so its fixed factors are the same numbers."""
    kernel, repulsive, with_gradient, const_h, keep_f = options

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(rows, lists, arrays, consts):
        x, rho, m, h, kind = rows.x, rows.rho, rows.m, rows.h, rows.kind
        order, hstart, hnbr = lists.order, lists.start, lists.nbr
        sums, out, pair_f = arrays.sums, arrays.out, arrays.pair_f
        n_all = x.shape[0]
        for j in range(n_all):
            for c in range(RENORM):
                sums[j, c] = 0.0
        h_const = h[0] if n_all else 1.0
        for a in range(n_all):
            i, fluid_i = row(order, kind, a)
            vol_i = m[i] / rho[i]
            for k in range(hstart[a], hstart[a + 1]):
                j, fluid_j = row(hnbr, kind, k)
                if repulsive and not (fluid_i and fluid_j):
                    if keep_f:
                        pair_f[k] = 0.0
                    continue
                inside, dx, dy, f, gx, gy = pair_factor(x, h, i, j, kernel, consts.s,
                                                        consts.support, const_h, h_const)
                if keep_f:
                    pair_f[k] = f  # 0 beyond the support
                if not inside:
                    continue
                vol_j = m[j] / rho[j]
                mxx, mxy, myy = renormalisation_terms.moment_pair(dx, dy, gx, gy)
                add_to_both(sums, i, j, 0, vol_j * mxx, vol_i * mxx)
                add_to_both(sums, i, j, 1, vol_j * mxy, vol_i * mxy)
                add_to_both(sums, i, j, 2, vol_j * myy, vol_i * myy)
                if with_gradient:
                    d = rho[j] - rho[i]
                    gix, giy = difference_gradient(vol_j, d, gx, gy)
                    gjx, gjy = difference_gradient(vol_i, d, gx, gy)
                    add_to_both(sums, i, j, 3, gix, gjx)
                    add_to_both(sums, i, j, 4, giy, gjy)
        for i in range(lists.n_own):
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

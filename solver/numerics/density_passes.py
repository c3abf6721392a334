"""The two pair loops that set a density rather than a rate: the summation density (before the force
pass, ``density = summation``) and the density change of a shift (``shift_density = ale``, after the
step). Options, constants and rows are records (solver/numerics/pair_loop.py).
"""
from functools import lru_cache
from typing import NamedTuple

from numba import njit

from solver.numerics.kernels import w
from solver.numerics.pair_loop import PAIR_MATH, pair_factor, pair_geometry, row
from solver.numerics.physics import shifting


class DensityOptions(NamedTuple):
    """Compile-time options of both loops."""
    kernel: int      # kernels.CUBIC_SPLINE | WENDLAND_C2
    dim: int         # 2
    repulsive: bool  # repulsive walls: their rows add nothing to the fluid's summation density


class DensityConstants(NamedTuple):
    s: float        # the kernel's normalisation (kernels.norm)
    support: float  # the support radius in units of h


def summation_density(rows, lists, consts, options):
    """rho_a = sum_b m_b W_ab over all neighbours, self included (paper eq. 7), written into
    ``rows.rho`` of the owned fluid rows (``lists``: pair_loop.FullLists)."""
    summation_pass(options)(rows, lists, consts)


def shift_density_change(rows, lists, dr, consts, options, out):
    """Density change ``out`` of every row due to the displacements ``dr`` of a shift, Sun et al.
    (2019)'s ALE continuity with the shifting velocity integrated over the shift (physics/shifting.py):
        d rho_a = sum_b m_b (dr_a - dr_b) . grad_a W_ab + sum_b V_b (rho_a dr_a + rho_b dr_b) . grad_a W_ab
    over pairs with a fluid particle, each pair once in the global order of the half lists."""
    shift_pass(options)(rows, lists, dr, consts, out)


@lru_cache(maxsize=None)
def summation_pass(options):
    """``summation_density`` compiled for ``options`` (closure constants, as rates.pair_pass)."""
    kernel, dim, repulsive = options

    @njit(cache=True)
    def pass_(rows, lists, consts):
        x, m, h, kind, out_rho = rows.x, rows.m, rows.h, rows.kind, rows.rho
        nbr_start, nbr = lists.start, lists.nbr
        for i in range(lists.n_own):
            if kind[i] != 0:
                continue
            acc = 0.0
            for k in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr[k]
                if repulsive and kind[j] != 0:
                    continue
                _, _, r2, hij, inside = pair_geometry(x[i, 0], x[i, 1], h[i], x[j, 0], x[j, 1],
                                                      h[j], consts.support, False, 0.0)
                if inside:
                    acc += m[j] * w(kernel, r2 ** 0.5, hij, consts.s, dim)
            out_rho[i] = acc

    return pass_


@lru_cache(maxsize=None)
def shift_pass(options):
    """``shift_density_change`` compiled for ``options``."""
    kernel = options.kernel

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(rows, lists, dr, consts, out):
        x, rho, m, h, kind = rows.x, rows.rho, rows.m, rows.h, rows.kind
        order, hstart, hnbr = lists.order, lists.start, lists.nbr
        n_all = x.shape[0]
        for j in range(n_all):
            out[j] = 0.0
        for a in range(n_all):
            i, fluid_i = row(order, kind, a)
            vol_i = m[i] / rho[i]
            for k in range(hstart[a], hstart[a + 1]):
                j, fluid_j = row(hnbr, kind, k)
                if not (fluid_i or fluid_j):
                    continue
                inside, _, _, _, gx, gy = pair_factor(x, h, i, j, kernel, consts.s, consts.support,
                                                      False, 0.0)
                if not inside:
                    continue
                lag, div = shifting.ale_pair(dr[i, 0], dr[i, 1], dr[j, 0], dr[j, 1], rho[i],
                                             rho[j], gx, gy)
                out[i] += m[j] * lag + (m[j] / rho[j]) * div
                out[j] += m[i] * lag - vol_i * div

    return pass_

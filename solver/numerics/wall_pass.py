"""The wall state's pair loop: each owned wall particle's viscous-term velocity (and, with the
extrapolated wall pressure, its pressure) from its fluid neighbours' Shepard sums
(physics/walls.py ``extrapolated``). Records as in solver/numerics/pair_loop.py.
"""
from functools import lru_cache
from typing import NamedTuple

from numba import njit

from solver.numerics.kernels import w
from solver.numerics.pair_loop import pair_geometry
from solver.numerics.physics import walls


class WallOptions(NamedTuple):
    kernel: int          # kernels.CUBIC_SPLINE | WENDLAND_C2
    dim: int             # 2
    with_pressure: bool  # also the Shepard pressure of the walls (wall_pressure = extrapolated)


def extrapolate(rows, lists, wall_v, consts, options):
    """Viscous-term velocity ``rows.v_visc`` (and with ``options.with_pressure`` the pressure
    ``rows.p``) of every owned wall particle; fluid rows get v_visc = v. A wall particle without
    fluid neighbours keeps its prescribed velocity ``wall_v``. A wall row's full list holds its
    fluid neighbours only (neighbours.build_lists); the kind test keeps any list right.
    ``consts``: density_passes.DensityConstants (s, support)."""
    extrapolation_pass(options)(rows, lists, wall_v, consts)


@lru_cache(maxsize=None)
def extrapolation_pass(options):
    """``extrapolate`` compiled for ``options`` (closure constants, as rates.pair_pass)."""
    kernel, dim, with_pressure = options

    @njit(cache=True, error_model="numpy")
    def pass_(rows, lists, wall_v, consts):
        x, v, p, kind, h, v_visc = rows.x, rows.v, rows.p, rows.kind, rows.h, rows.v_visc
        nbr_start, nbr = lists.start, lists.nbr
        for i in range(lists.n_own):
            if kind[i] == 0:
                v_visc[i, 0] = v[i, 0]
                v_visc[i, 1] = v[i, 1]
                continue
            sw = 0.0
            su = 0.0
            sv = 0.0
            sp = 0.0
            for k in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr[k]
                if kind[j] != 0:
                    continue
                _, _, r2, hij, inside = pair_geometry(x[i, 0], x[i, 1], h[i], x[j, 0], x[j, 1],
                                                      h[j], consts.support, False, 0.0)
                if not inside:
                    continue
                wij = w(kernel, r2 ** 0.5, hij, consts.s, dim)
                sw += wij
                su += v[j, 0] * wij
                sv += v[j, 1] * wij
                sp += p[j] * wij
            vx, vy, pw = walls.extrapolated(sw, su, sv, sp, wall_v[i, 0], wall_v[i, 1])
            v_visc[i, 0] = vx
            v_visc[i, 1] = vy
            if with_pressure:
                p[i] = pw

    return pass_

"""The pair pass of the transport-velocity formulation (physics/transport_velocity.py; Adami, Hu &
Adams 2013), run after the force pass (rates.py) when ``transport_velocity`` is on, and its state in
the model.

``accelerations`` visits each pair once in the global order of the half lists (bitwise the same on
any number of ranks) and, for pairs with a fluid particle (fluid-fluid and fluid-dynamic wall):
    ``out_push``  a^b = -(p_b/m_a) sum_b (V_a^2 + V_b^2) grad_a W_ab (fluid rows; walls get 0),
    ``acc``       += (1/m_a) sum_b (V_a^2 + V_b^2) (A_a + A_b)/2 . grad_a W_ab, A = rho v dv^T,
    ``drho``      += sum_b m_b (dv_a - dv_b) . grad_a W_ab,
with ``dv`` = v~ - v of every row (halo rows refreshed) from the step before. The integrator moves
the fluid rows with v + dv, dv = KICK dt a^b (``Transport.advect``).
"""
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.numerics.pair_loop import PAIR_MATH, half_lists, pair_factor, row, rows_of
from solver.numerics.physics import transport_velocity as tv

# v~ - v = KICK dt a^b: Adami et al.'s kick-drift-kick step, v~(t + dt/2) = v(t + dt/2) + dt/2 a^b(t)
# (their sec. 2.4; PySPH's TransportVelocityStep: uhat = u + dt/2 auhat). A full dt pushed a
# particle through the cavity's lid at Re = 100, 50 x 50, t = 0.49 l/U.
KICK = 0.5


class TransportOptions(NamedTuple):
    kernel: int      # kernels.CUBIC_SPLINE | WENDLAND_C2
    repulsive: bool  # repulsive walls: their pairs are left out


class TransportArrays(NamedTuple):
    dv: np.ndarray    # (rows, 2) v~ - v of every row, from the step before (halo rows refreshed)
    push: np.ndarray  # (rows, 2) out: the background-pressure push a^b
    acc: np.ndarray   # (rows, 2) the force pass's accelerations, to which the extra stress is added
    drho: np.ndarray  # (rows,) the force pass's density rates, to which the transport term is added


class TransportConstants(NamedTuple):
    s: float        # the kernel's normalisation (kernels.norm)
    support: float  # the support radius in units of h
    p_b: float      # the background pressure


def accelerations(rows, lists, arrays, consts, options):
    """Add the extra stress to ``arrays.acc`` and the transport continuity to ``arrays.drho``,
    write the background-pressure push to ``arrays.push``; returns max |acc| over owned fluid rows
    after."""
    return transport_pass(options)(rows, lists, arrays, consts)


@lru_cache(maxsize=None)
def transport_pass(options):
    """``accelerations`` compiled for ``options`` (closure constants, as rates.pair_pass)."""
    kernel, repulsive = options

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(rows, lists, arrays, consts):
        x, v, rho, m, h, kind = rows.x, rows.v, rows.rho, rows.m, rows.h, rows.kind
        order, hstart, hnbr = lists.order, lists.start, lists.nbr
        dv, out_push, acc, drho = arrays.dv, arrays.push, arrays.acc, arrays.drho
        p_b = consts.p_b
        n_all = x.shape[0]
        for j in range(n_all):
            out_push[j, 0] = 0.0
            out_push[j, 1] = 0.0
        for a in range(n_all):
            i, fluid_i = row(order, kind, a)
            vol_i = m[i] / rho[i]
            for k in range(hstart[a], hstart[a + 1]):
                j, fluid_j = row(hnbr, kind, k)
                if not (fluid_i or fluid_j) or (repulsive and not (fluid_i and fluid_j)):
                    continue
                inside, _, _, _, gx, gy = pair_factor(x, h, i, j, kernel, consts.s, consts.support,
                                                      False, 0.0)
                if not inside:
                    continue
                vol_j = m[j] / rho[j]
                vv = tv.background_factor(vol_i, vol_j)
                sx, sy = tv.extra_stress_pair(rho[i], rho[j], v[i, 0], v[i, 1], v[j, 0], v[j, 1],
                                              dv[i, 0], dv[i, 1], dv[j, 0], dv[j, 1], gx, gy)
                c = tv.continuity_pair(dv[i, 0], dv[i, 1], dv[j, 0], dv[j, 1], gx, gy)
                drho[i] += m[j] * c
                drho[j] += m[i] * c
                if fluid_i:
                    out_push[i, 0] -= p_b * vv * gx / m[i]
                    out_push[i, 1] -= p_b * vv * gy / m[i]
                    acc[i, 0] += vv * sx / m[i]
                    acc[i, 1] += vv * sy / m[i]
                if fluid_j:
                    out_push[j, 0] += p_b * vv * gx / m[j]
                    out_push[j, 1] += p_b * vv * gy / m[j]
                    acc[j, 0] -= vv * sx / m[j]
                    acc[j, 1] -= vv * sy / m[j]
        max_acc2 = 0.0
        for i in range(lists.n_own):
            if kind[i] != 0:
                acc[i, 0] = 0.0
                acc[i, 1] = 0.0
                continue
            a2 = acc[i, 0] * acc[i, 0] + acc[i, 1] * acc[i, 1]
            if a2 > max_acc2:
                max_acc2 = a2
        return max_acc2 ** 0.5

    return pass_


class Transport:
    """The model's transport-velocity state: the push a^b of the last evaluation and dv = v~ - v
    (dt a^b of the last step) of every row."""

    def __init__(self, p_b):
        self.p_b = p_b
        self.push = self.dv = self.rows = None

    def evaluate(self, scheme, model, rates_out):
        """After rates.forces: add the pass's terms; returns (max |mu|, max |a|) for the limits.
        After a rebuild (rows reordered and migrated) dv restarts from 0: that costs the extra
        stress of one predictor evaluation and is the same on any number of ranks (a rebuild is
        a global decision); the corrector's evaluation always has the step's own dv."""
        p, n = model.p, model.n_own
        if self.rows is not p:
            self.rows = p
            self.dv = np.zeros((len(p), p.dim))
            self.push = np.zeros((len(p), p.dim))
        model.halo.refresh({"tv_dv": self.dv}, n, ("tv_dv",))
        max_acc = accelerations(
            rows_of(p, model.v_visc), half_lists(model),
            TransportArrays(self.dv, self.push, model.acc, model.drho),
            TransportConstants(scheme.norm, scheme.support, self.p_b),
            TransportOptions(scheme.kernel, scheme.walls.repulsive))
        return rates_out[0], max(rates_out[1], max_acc)

    def advect(self, x, fluid, n, dt_move, dt):
        """x += dt_move dv on fluid rows, dv = KICK dt a^b, kept for the next pass."""
        if self.push is None:
            return
        dv = KICK * dt * self.push[:n]
        dv[~fluid] = 0.0
        self.dv[:n] = dv
        x[:n] += dt_move * dv

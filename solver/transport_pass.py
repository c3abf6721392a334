"""The pair pass of the transport-velocity formulation (physics/transport_velocity.py; Adami, Hu &
Adams 2013), run after rates.forces when ``transport_velocity`` is on, and its state in the model.

``accelerations`` visits each pair once in the global order of the half lists (bitwise the same on
any number of ranks) and, for pairs with a fluid particle (fluid-fluid and fluid-dynamic wall):
    ``out_push``  a^b = -(p_b/m_a) sum_b (V_a^2 + V_b^2) grad_a W_ab (fluid rows; walls get 0),
    ``acc``       += (1/m_a) sum_b (V_a^2 + V_b^2) (A_a + A_b)/2 . grad_a W_ab, A = rho v dv^T,
    ``drho``      += sum_b m_b (dv_a - dv_b) . grad_a W_ab,
with ``dv`` = v~ - v of every row (halo rows refreshed) from the step before. The integrator moves
the fluid rows with v + dv, dv = KICK dt a^b (``Transport.advect``).
"""
import numpy as np
from numba import njit

from solver.kernels import gradient_factor
from solver.physics import transport_velocity as tv
from solver.rates import PAIR_MATH

# v~ - v = KICK dt a^b: Adami et al.'s kick-drift-kick step, v~(t + dt/2) = v(t + dt/2) + dt/2 a^b(t)
# (their sec. 2.4; PySPH's TransportVelocityStep: uhat = u + dt/2 auhat). A full dt pushed a
# particle through the cavity's lid at Re = 100, 50 x 50, t = 0.49 l/U.
KICK = 0.5


@njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
def accelerations(x, v, rho, m, h, kind, order, hstart, hnbr, n_own, kernel, s, support, p_b,
                  dv, repulsive, out_push, acc, drho):
    """Add the extra stress to ``acc`` and the transport continuity to ``drho``, write the
    background-pressure push to ``out_push``; returns max |acc| over owned fluid rows after."""
    n_all = x.shape[0]
    for j in range(n_all):
        out_push[j, 0] = 0.0
        out_push[j, 1] = 0.0
    for a in range(n_all):
        i = np.uint32(order[a])
        fluid_i = kind[i] == 0
        vol_i = m[i] / rho[i]
        for k in range(hstart[a], hstart[a + 1]):
            j = np.uint32(hnbr[k])
            fluid_j = kind[j] == 0
            if not (fluid_i or fluid_j) or (repulsive and not (fluid_i and fluid_j)):
                continue
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r2 = dx * dx + dy * dy
            hij = 0.5 * (h[i] + h[j])
            rs = support * hij
            if r2 >= rs * rs or r2 == 0.0:
                continue
            inv_h = 1.0 / hij
            f = gradient_factor(kernel, s, inv_h, r2)
            gx = f * dx
            gy = f * dy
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
    for i in range(n_own):
        if kind[i] != 0:
            acc[i, 0] = 0.0
            acc[i, 1] = 0.0
            continue
        a2 = acc[i, 0] * acc[i, 0] + acc[i, 1] * acc[i, 1]
        if a2 > max_acc2:
            max_acc2 = a2
    return max_acc2 ** 0.5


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
        max_acc = accelerations(p.x, p.v, p.rho, p.m, p.h, p.kind, model.order, model.hstart,
                                model.hnbr, n, scheme.kernel, scheme.norm, scheme.support, self.p_b,
                                self.dv, scheme.repulsive, self.push, model.acc, model.drho)
        return rates_out[0], max(rates_out[1], max_acc)

    def advect(self, x, fluid, n, dt_move, dt):
        """x += dt_move dv on fluid rows, dv = KICK dt a^b, kept for the next pass."""
        if self.push is None:
            return
        dv = KICK * dt * self.push[:n]
        dv[~fluid] = 0.0
        self.dv[:n] = dv
        x[:n] += dt_move * dv

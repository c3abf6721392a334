"""The pair loops that evaluate the right-hand sides, fusing the physics terms of solver/physics/.

One pass over each owned particle's neighbour list computes, for a fluid particle a,
    d rho_a/dt   continuity (physics/continuity.py)               [density = continuity]
    d v_a/dt     pressure + artificial viscosity (momentum.py, viscosity.py)
                 + laminar viscosity (viscosity.py) + repulsive walls (walls.py) + body force
and for a dynamic-boundary wall particle its d rho/dt from fluid neighbours only. The same pass returns
the largest |mu_ab| for the acoustic time-step limit. See solver/scheme.py for the order of the passes.

Pairs beyond the support 2 h_ab, with h_ab = (h_a + h_b)/2, are skipped (they would add exactly 0).
"""
import numpy as np
from numba import njit

from solver.kernels import dwdr_over_r, w
from solver.physics.continuity import pair_rate
from solver.physics.eos import sound_speed
from solver.physics.viscosity import monaghan_pi, morris_factor_inv
from solver.physics.walls import repulsive_factor


@njit(cache=True)
def summation_density(x, m, h, kind, nbr_start, nbr, n_own, kernel, s, dim, support,
                      repulsive, out_rho):
    """rho_a = sum_b m_b W_ab over all neighbours, self included (paper eq. 7), for fluid rows."""
    for i in range(n_own):
        if kind[i] != 0:
            continue
        acc = 0.0
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[k]
            if repulsive and kind[j] != 0:
                continue
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r = (dx * dx + dy * dy) ** 0.5
            hij = 0.5 * (h[i] + h[j])
            if r < support * hij:
                acc += m[j] * w(kernel, r, hij, s, dim)
        out_rho[i] = acc


@njit(cache=True)
def forces(x, v, v_visc, rho, p, m, h, kind, nbr_start, nbr, n_own,
           kernel, s, dim, support, nu, rho0, c0, alpha, laminar, artificial,
           repulsive, rep_d, rep_r0, fx, fy, out_acc, out_drho):
    """Accelerations and density rates of the owned rows.

    Returns (max |mu_ab| over fluid pairs, max |a| over fluid particles) for the step-size limits.
    Per pair: one square root and two divisions (1/(r^2 + eta^2) and 1/(rho_a + rho_b)); P/rho^2 is
    computed once per particle.
    """
    n_all = x.shape[0]
    p_rho2 = np.empty(n_all)
    for j in range(n_all):
        p_rho2[j] = p[j] / (rho[j] * rho[j])
    max_mu = 0.0
    max_acc2 = 0.0
    for i in range(n_own):
        fluid_i = kind[i] == 0
        if not fluid_i and repulsive:
            out_acc[i, 0] = 0.0
            out_acc[i, 1] = 0.0
            out_drho[i] = 0.0
            continue
        ax = 0.0
        ay = 0.0
        dr = 0.0
        xi = x[i, 0]
        yi = x[i, 1]
        vxi = v[i, 0]
        vyi = v[i, 1]
        wxi = v_visc[i, 0]
        wyi = v_visc[i, 1]
        rhoi = rho[i]
        pri = p_rho2[i]
        hi = h[i]
        ci = sound_speed(rhoi, rho0, c0)
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[k]
            fluid_j = kind[j] == 0
            if not fluid_i and not fluid_j:
                continue  # wall-wall pairs add nothing
            dx = xi - x[j, 0]
            dy = yi - x[j, 1]
            r2 = dx * dx + dy * dy
            hij = 0.5 * (hi + h[j])
            rs = support * hij
            if r2 >= rs * rs or r2 == 0.0:
                continue
            inv_h = 1.0 / hij
            q = r2 ** 0.5 * inv_h
            hd2 = inv_h * inv_h * inv_h * inv_h  # s/h^(d+2) for d = 2
            f = s * hd2 * dwdr_over_r(kernel, q)  # (1/r) dW/dr
            gx = f * dx
            gy = f * dy
            vx = vxi - v[j, 0]
            vy = vyi - v[j, 1]
            inv_r2 = 1.0 / (r2 + 0.01 * hij * hij)
            if repulsive and not fluid_j:
                # a repulsive wall: no density or pressure coupling, only the wall force and viscosity
                fr = repulsive_factor(rep_d, rep_r0, r2)
                ax += fr * dx
                ay += fr * dy
            else:
                dr += pair_rate(m[j], vx, vy, gx, gy)
                if not fluid_i:
                    continue
                vdotr = vx * dx + vy * dy
                mu = hij * vdotr * inv_r2
                if abs(mu) > max_mu:
                    max_mu = abs(mu)
                bracket = pri + p_rho2[j]
                if artificial:
                    cj = sound_speed(rho[j], rho0, c0)
                    bracket += monaghan_pi(alpha, ci, cj, rhoi, rho[j], mu, vdotr)
                ax -= m[j] * bracket * gx
                ay -= m[j] * bracket * gy
            if laminar and fluid_i:
                fv = morris_factor_inv(m[j], nu, rhoi, rho[j], f * r2, inv_r2)
                ax += fv * (wxi - v_visc[j, 0])
                ay += fv * (wyi - v_visc[j, 1])
        if fluid_i:
            ax += fx
            ay += fy
            out_acc[i, 0] = ax
            out_acc[i, 1] = ay
            if ax * ax + ay * ay > max_acc2:
                max_acc2 = ax * ax + ay * ay
        else:
            out_acc[i, 0] = 0.0
            out_acc[i, 1] = 0.0
        out_drho[i] = dr
    return max_mu, max_acc2 ** 0.5

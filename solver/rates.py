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

from solver.kernels import dwdr_over_r, w, w_q
from solver.physics import shifting
from solver.physics.continuity import pair_rate
from solver.physics.eos import sound_speed
from solver.physics.momentum import p_over_rho2
from solver.physics.viscosity import monaghan_pi, morris_factor, mu_ab
from solver.physics.walls import repulsive_factor

PACKED = 10  # x, y, vx, vy, viscous-term vx, vy, P/rho^2, m, rho, h
# Fused multiply-adds and reciprocals, but no reassociation: sums keep their order, so results stay
# bitwise the same on any number of ranks (every rank runs the same machine code). With numpy's
# error model a division by zero gives inf (caught by the state check) instead of a test per division.
PAIR_MATH = {"contract", "arcp", "nsz"}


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


@njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
def forces(x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own,
           kernel, s, dim, support, nu, rho0, c0, alpha, laminar, artificial,
           repulsive, rep_d, rep_r0, fx, fy, out_acc, out_drho, with_shift, vol0, shift_grad):
    """Accelerations and density rates of every row, visiting each pair once (half lists).

    A pair's shared factors are computed once and added to both particles with the masses swapped
    (the momentum and continuity terms are antisymmetric, resp. symmetric, in a and b), in the global
    order of ``neighbours.build_half_lists``. Only owned rows' rates are complete.
    Returns (max |mu_ab| over fluid pairs, max |a| over owned fluid particles) for the step limits.
    """
    n_all = x.shape[0]
    # What the pair loop reads of a neighbour, one row per particle: two cache lines, not ten.
    q = np.empty((n_all, PACKED))
    for j in range(n_all):
        q[j, 0] = x[j, 0]
        q[j, 1] = x[j, 1]
        q[j, 2] = v[j, 0]
        q[j, 3] = v[j, 1]
        q[j, 4] = v_visc[j, 0]
        q[j, 5] = v_visc[j, 1]
        q[j, 6] = p_over_rho2(p[j], rho[j])
        q[j, 7] = m[j]
        q[j, 8] = rho[j]
        q[j, 9] = h[j]
        out_acc[j, 0] = 0.0
        out_acc[j, 1] = 0.0
        out_drho[j] = 0.0
    if with_shift:
        shift_grad[:] = 0.0
        w0 = s * w_q(kernel, 0.0)
        for j in range(n_all):
            shift_grad[j, 2] = vol0 * w0 / (h[j] * h[j])
    h_const = h[0] if n_all else 1.0  # constant h (the usual case): h_ab, 2 h_ab, 1/h_ab fixed
    const_h = True
    for j in range(n_all):
        if h[j] != h_const:
            const_h = False
            break
    rs2_const = (support * h_const) ** 2
    inv_h_const = 1.0 / h_const
    max_mu = 0.0
    for a in range(n_all):
        i = np.uint32(order[a])
        fluid_i = kind[i] == 0
        xi = q[i, 0]
        yi = q[i, 1]
        vxi = q[i, 2]
        vyi = q[i, 3]
        wxi = q[i, 4]
        wyi = q[i, 5]
        pri = q[i, 6]
        mi = q[i, 7]
        rhoi = q[i, 8]
        hi = q[i, 9]
        ci = sound_speed(rhoi, rho0, c0)
        ax = 0.0
        ay = 0.0
        dr = 0.0
        for k in range(hstart[a], hstart[a + 1]):
            j = np.uint32(hnbr[k])  # unsigned: no negative-index wraparound test per access
            fluid_j = kind[j] == 0
            if not fluid_i and not fluid_j:
                continue  # wall-wall pairs add nothing
            dx = xi - q[j, 0]
            dy = yi - q[j, 1]
            r2 = dx * dx + dy * dy
            if const_h:
                hij = h_const
                if r2 >= rs2_const or r2 == 0.0:
                    continue
                inv_h = inv_h_const
            else:
                hij = 0.5 * (hi + q[j, 9])
                rs = support * hij
                if r2 >= rs * rs or r2 == 0.0:
                    continue
                inv_h = 1.0 / hij
            qij = r2 ** 0.5 * inv_h
            sh2 = s * inv_h * inv_h
            f = sh2 * inv_h * inv_h * dwdr_over_r(kernel, qij)
            gx = f * dx  # grad_i W_ij; grad_j W_ji = -(gx, gy)
            gy = f * dy
            inv_r2 = 1.0 / (r2 + 0.01 * hij * hij)
            mj = q[j, 7]
            rhoj = q[j, 8]
            ex = 0.0  # acceleration of i per unit m_j; j gets -(ex, ey) per unit m_i
            ey = 0.0
            if repulsive and not (fluid_i and fluid_j):
                # fluid against a repulsive wall: only the wall force and viscosity, on the fluid side
                fr = repulsive_factor(rep_d, rep_r0, r2)
                if with_shift:  # a single wall row does not complete the kernel: do not shift
                    shift_grad[i, 7] = 1.0
                    shift_grad[j, 7] = 1.0
                if fluid_i:
                    ax += fr * dx
                    ay += fr * dy
                else:
                    out_acc[j, 0] -= fr * dx
                    out_acc[j, 1] -= fr * dy
            else:
                vx = vxi - q[j, 2]
                vy = vyi - q[j, 3]
                vg = pair_rate(1.0, vx, vy, gx, gy)
                dr += mj * vg
                out_drho[j] += mi * vg
                vdotr = vx * dx + vy * dy
                mu = mu_ab(hij, vdotr, inv_r2)
                if abs(mu) > max_mu:
                    max_mu = abs(mu)
                bracket = pri + q[j, 6]
                if artificial:
                    cj = sound_speed(rhoj, rho0, c0)
                    bracket += monaghan_pi(alpha, ci, cj, rhoi, rhoj, mu, vdotr)
                ex = -bracket * gx
                ey = -bracket * gy
            if with_shift and not (repulsive and not (fluid_i and fluid_j)):
                shifting.accumulate(shift_grad, i, j, vol0, kernel, qij, sh2, gx, gy, mi / rhoi,
                                    mj / rhoj, q[j, 4] - wxi, q[j, 5] - wyi)
            if laminar:
                kv = morris_factor(1.0, nu, rhoi, rhoj, f * r2, inv_r2)
                ex += kv * (wxi - q[j, 4])
                ey += kv * (wyi - q[j, 5])
            if fluid_i:
                ax += mj * ex
                ay += mj * ey
            if fluid_j:
                out_acc[j, 0] -= mi * ex
                out_acc[j, 1] -= mi * ey
        out_acc[i, 0] += ax
        out_acc[i, 1] += ay
        out_drho[i] += dr
    max_acc2 = 0.0
    for i in range(n_own):
        if kind[i] != 0:
            out_acc[i, 0] = 0.0
            out_acc[i, 1] = 0.0
            continue
        out_acc[i, 0] += fx
        out_acc[i, 1] += fy
        a2 = out_acc[i, 0] * out_acc[i, 0] + out_acc[i, 1] * out_acc[i, 1]
        if a2 > max_acc2:
            max_acc2 = a2
    if repulsive:
        for i in range(n_own):
            if kind[i] != 0:
                out_drho[i] = 0.0
    return max_mu, max_acc2 ** 0.5

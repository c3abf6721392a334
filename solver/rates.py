"""The pair loops that evaluate the right-hand sides, fusing the physics terms of solver/physics/.

One pass over each owned particle's neighbour list computes, for a fluid particle a,
    d rho_a/dt   continuity (physics/continuity.py)               [density = continuity]
                 + density diffusion (physics/density_diffusion.py) [density_diffusion]
    d v_a/dt     pressure + artificial viscosity (momentum.py, viscosity.py)
                 + laminar viscosity (viscosity.py) + repulsive walls (walls.py) + body force
and for a dynamic-boundary wall particle its d rho/dt from fluid neighbours only. The same pass returns
the largest |mu_ab| for the acoustic time-step limit. See solver/scheme.py for the order of the passes.
The pre-pass of the renormalised continuity equation and of Antuono et al.'s density diffusion (the
matrix L and the renormalised density gradient) is solver/prepass.py. It visits the force pass's
pairs (without repulsive walls) and keeps each pair's kernel factor F_ab = (1/r) dW/dr for it, so
the force pass takes no square root and no kernel of its own (a fifth of its time).

Pairs beyond the support 2 h_ab, with h_ab = (h_a + h_b)/2, are skipped (they would add exactly 0).
"""
from functools import lru_cache

import numpy as np
from numba import njit

from solver.kernels import gradient_factor, w, w_q
from solver.physics import density_diffusion, shifting
from solver.physics import renormalisation as renormalisation_terms
from solver.physics.continuity import pair_rate, renormalised_coefficient
from solver.physics.eos import sound_speed
from solver.physics.momentum import p_over_rho2
from solver.physics.viscosity import monaghan_pi, morris_factor, mu_ab
from solver.physics.walls import repulsive_factor
from solver.rounding import fused, rounded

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
def shift_density_change(x, rho, m, h, kind, order, hstart, hnbr, dr, kernel, s, support, out):
    """Density change of every row due to the displacements ``dr`` of a shift, Sun et al. (2019)'s
    ALE continuity with the shifting velocity integrated over the shift (physics/shifting.py):
        d rho_a = sum_b m_b (dr_a - dr_b) . grad_a W_ab + sum_b V_b (rho_a dr_a + rho_b dr_b) . grad_a W_ab
    over pairs with a fluid particle, each pair once in the global order of the half lists."""
    n_all = x.shape[0]
    for j in range(n_all):
        out[j] = 0.0
    for a in range(n_all):
        i = np.uint32(order[a])
        fluid_i = kind[i] == 0
        vol_i = m[i] / rho[i]
        for k in range(hstart[a], hstart[a + 1]):
            j = np.uint32(hnbr[k])
            if not fluid_i and kind[j] != 0:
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
            lag, div = shifting.ale_pair(dr[i, 0], dr[i, 1], dr[j, 0], dr[j, 1], rho[i], rho[j],
                                         gx, gy)
            out[i] += m[j] * lag + (m[j] / rho[j]) * div
            out[j] += m[i] * lag - vol_i * div


def forces(x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own,
           kernel, s, dim, support, nu, rho0, c0, alpha, laminar, artificial,
           repulsive, rep_d, rep_r0, fx, fy, out_acc, out_drho, with_shift, vol0, shift_grad,
           diffusion, diff_coeff, renorm, shift_form, dx0, shift_density, renormalised, q=None,
           pair_f=None, wall_diffusion=False):
    """Accelerations and density rates of every row, visiting each pair once (half lists).

    ``diffusion``: density_diffusion.NONE | MOLTENI | ANTUONO, with ``diff_coeff`` = delta c0;
    ``renormalised``: the renormalised continuity equation for fluid rows (continuity.py). Both
    ANTUONO and ``renormalised`` read ``renorm`` (prepass.renormalisation; halo rows refreshed).
    ``shift_form``: 0 Skillen, 1 delta+ (physics/shifting.py; ``dx0``: the lattice spacing for
    W(dx)); ``shift_density``: also accumulate grad rho for the shift's density correction.
    ``q``: a (rows, PACKED) work array (allocated here if None). ``pair_f``: the kernel factors
    of the half-list pairs as this evaluation's pre-pass kept them (None: computed here).
    ``wall_diffusion``: the density diffusion also over fluid-wall pairs, on both rows (Molteni's
    flux: walls carry no density gradient); only for walls whose density is integrated
    (Scheme.diffuses_walls).

    The pair loop is compiled once per combination of the options that select terms
    (``pair_pass``), so each combination runs branch-free; ``dim`` is not used (2D only).
    Returns (max |mu_ab| over fluid pairs, max |a| over owned fluid particles) for the step limits.
    """
    return bind_forces(x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own, kernel, s, dim,
                       support, nu, rho0, c0, alpha, laminar, artificial, repulsive, rep_d, rep_r0,
                       fx, fy, out_acc, out_drho, vol0, shift_grad, diffusion, diff_coeff, renorm,
                       shift_form, dx0, with_shift and shift_density, renormalised, q,
                       pair_f, wall_diffusion)(with_shift)


def bind_forces(x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own,
                kernel, s, dim, support, nu, rho0, c0, alpha, laminar, artificial,
                repulsive, rep_d, rep_r0, fx, fy, out_acc, out_drho, vol0, shift_grad,
                diffusion, diff_coeff, renorm, shift_form, dx0, shift_density, renormalised, q=None,
                pair_f=None, wall_diffusion=False):
    """``forces`` bound to its rows and options: returns ``call(with_shift)``, which runs the pass
    (with the shifting sums, and ``shift_density``'s, when ``with_shift``). The arrays are read
    when called, so a binding holds while the rows' arrays are only updated in place (between
    rebuilds) and h stays what it was (its constant-h test is made here)."""
    if q is None or q.shape[0] < x.shape[0]:
        q = np.empty((x.shape[0], PACKED))
    const_h = bool(constant(h))
    cached_f = pair_f is not None
    options = (kernel, const_h, bool(laminar), bool(artificial), bool(repulsive), int(diffusion),
               bool(renormalised), cached_f, bool(wall_diffusion))
    plain = pair_pass(*options, False, int(shift_form), False)
    shifted = pair_pass(*options, True, int(shift_form), bool(shift_density))
    args = (x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own, s, support, nu, rho0,
            c0, alpha, rep_d, rep_r0, fx, fy, out_acc, out_drho, vol0, shift_grad, diff_coeff,
            renorm, dx0, q, pair_f if cached_f else np.empty(0))

    def call(with_shift=False):
        return (shifted if with_shift else plain)(*args)

    return call


@njit(cache=True)
def constant(h):
    """Whether every row has the same smoothing length (the pair loop's fast path)."""
    for j in range(h.shape[0]):
        if h[j] != h[0]:
            return False
    return True


@lru_cache(maxsize=None)
def pair_pass(kernel, const_h, laminar, artificial, repulsive, diffusion, renormalised, cached_f,
              wall_diffusion, with_shift, shift_form, shift_density):
    """The fused pair pass for one combination of options, compiled (or loaded from numba's
    cache) on first use only: the options are closure constants, so the compiler drops the
    branches of the terms that are off. Each pair's sums keep the order and the expressions of
    the generic loop, so results are bitwise those of one loop with run-time flags.

    A pair's shared factors are computed once and added to both particles with the masses swapped
    (the momentum and continuity terms are antisymmetric, resp. symmetric, in a and b), in the global
    order of ``neighbours.build_half_lists``. Only owned rows' rates are complete."""

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(x, v, v_visc, rho, p, m, h, kind, order, hstart, hnbr, n_own, s, support, nu, rho0,
              c0, alpha, rep_d, rep_r0, fx, fy, out_acc, out_drho, vol0, shift_grad, diff_coeff,
              renorm, dx0, q, pair_f):
        n_all = x.shape[0]
        # What the pair loop reads of a neighbour, one row per particle: two cache lines, not ten.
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
                if cached_f:  # the pre-pass's F_ab, the same product of the same numbers
                    f = pair_f[k]
                    if f == 0.0:  # beyond the support (F_ab is not 0 within it)
                        continue
                dx = xi - q[j, 0]
                dy = yi - q[j, 1]
                r2 = dx * dx + dy * dy
                if const_h:
                    hij = h_const
                    if not cached_f and (r2 >= rs2_const or r2 == 0.0):
                        continue
                    inv_h = inv_h_const
                else:
                    hij = 0.5 * (hi + q[j, 9])
                    rs = support * hij
                    if not cached_f and (r2 >= rs * rs or r2 == 0.0):
                        continue
                    inv_h = 1.0 / hij
                if not cached_f:
                    f = gradient_factor(kernel, s, inv_h, r2)
                qij = 0.0  # q and s/h^2 for the shifting sums only
                sh2 = 0.0
                if with_shift:
                    qij = r2 ** 0.5 * inv_h
                    sh2 = s * inv_h * inv_h
                gx = f * dx  # grad_i W_ij; grad_j W_ji = -(gx, gy)
                gy = f * dy
                inv_r2 = 1.0 / fused(0.01 * hij, hij, r2)  # as the loop with run-time h fused it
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
                    # plain: m_b v_ab . grad_a W_ab; renormalised: rho_a V_b v_ab . L_a grad_a W_ab
                    # (walls have L = identity). One expression for both, with the operands chosen,
                    # so that the plain form compiles to exactly the arithmetic it always had.
                    if renormalised:
                        lix, liy = renormalisation_terms.apply(renorm[i, 0], renorm[i, 1],
                                                               renorm[i, 2], gx, gy)
                        ljx, ljy = renormalisation_terms.apply(renorm[j, 0], renorm[j, 1],
                                                               renorm[j, 2], gx, gy)
                        wi = renormalised_coefficient(rhoi, mj / rhoj)
                        wj = renormalised_coefficient(rhoj, mi / rhoi)
                    else:
                        lix, liy, ljx, ljy = gx, gy, gx, gy
                        wi, wj = mj, mi
                    dr += wi * pair_rate(1.0, vx, vy, lix, liy)
                    out_drho[j] += wj * pair_rate(1.0, vx, vy, ljx, ljy)
                    if diffusion != 0 and (wall_diffusion or (fluid_i and fluid_j)):
                        # a fluid-wall pair (wall_diffusion): Molteni's flux alone, the walls
                        # having no density gradient of their own
                        psi = rounded(density_diffusion.flux(rhoi, rhoj, f))
                        if diffusion == density_diffusion.ANTUONO and fluid_i and fluid_j:
                            psi += density_diffusion.correction(renorm[i, 3], renorm[i, 4],
                                                                renorm[j, 3], renorm[j, 4], gx, gy)
                        xd = diff_coeff * hij * psi
                        dr += xd * (mj / rhoj)
                        out_drho[j] -= xd * (mi / rhoi)
                    vdotr = vx * dx + vy * dy
                    mu = mu_ab(hij, vdotr, inv_r2)
                    if abs(mu) > max_mu:
                        max_mu = abs(mu)
                    bracket = pri + q[j, 6]
                    if artificial:
                        cj = sound_speed(rhoj, rho0, c0)
                        bracket += monaghan_pi(alpha, ci, cj, rhoi, rhoj, mu, vdotr)
                    ex = rounded(-bracket * gx)  # rounded before the viscous term joins it
                    ey = rounded(-bracket * gy)
                if with_shift and not (repulsive and not (fluid_i and fluid_j)):
                    if shift_form == 0:
                        shifting.accumulate(shift_grad, i, j, vol0, kernel, qij, sh2, gx, gy, mi / rhoi,
                                            mj / rhoj, q[j, 4] - wxi, q[j, 5] - wyi)
                    else:
                        shifting.accumulate_delta_plus(shift_grad, i, j, vol0, w_q(kernel, qij),
                                                       rounded(w_q(kernel, dx0 * inv_h)), sh2, gx, gy,
                                                       mi / rhoi, mj / rhoj, q[j, 4] - wxi,
                                                       q[j, 5] - wyi)
                    if shift_density and fluid_i and fluid_j:
                        shifting.accumulate_density(shift_grad, i, j, gx, gy, mi / rhoi, mj / rhoj,
                                                    rhoj - rhoi)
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

    return pass_

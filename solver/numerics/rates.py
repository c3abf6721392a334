"""The pair loop that evaluates the right-hand sides, fusing the physics terms of solver/numerics/physics/.

One pass over each owned particle's neighbour list computes, for a fluid particle a,
    d rho_a/dt   continuity (physics/continuity.py)               [density = continuity]
                 + density diffusion (physics/density_diffusion.py) [density_diffusion]
    d v_a/dt     pressure + artificial viscosity (momentum.py, viscosity.py)
                 + laminar viscosity (viscosity.py) + repulsive walls (walls.py) + body force
and for a dynamic-boundary wall particle its d rho/dt from fluid neighbours only. The same pass returns
the largest |mu_ab| for the acoustic time-step limit. See solver/numerics/scheme.py for the order of the passes.
The pre-pass of the renormalised continuity equation and of Antuono et al.'s density diffusion (the
matrix L and the renormalised density gradient) is solver/numerics/prepass.py. It visits the force pass's
pairs (without repulsive walls) and keeps each pair's kernel factor F_ab = (1/r) dW/dr for it, so
the force pass takes no square root and no kernel of its own (a fifth of its time).

The pass takes records (solver/numerics/pair_loop.py): ``ForceOptions`` (compile-time), ``ForceConstants``,
the ``Rows``, the ``HalfLists`` and its ``ForceArrays``.
"""
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.numerics.kernels import gradient_factor, w_q
from solver.numerics.pair_loop import PAIR_MATH, add_to_both, bound_call, constant, pair_geometry, row
from solver.numerics.physics import density_diffusion, shifting
from solver.numerics.physics import renormalisation as renormalisation_terms
from solver.numerics.physics.continuity import pair_rate, renormalised_coefficient
from solver.numerics.physics.eos import sound_speed
from solver.numerics.physics.gradients import difference_gradient
from solver.numerics.physics.momentum import p_over_rho2
from solver.numerics.physics.viscosity import monaghan_pi, morris_factor, mu_ab
from solver.numerics.physics.walls import repulsive_factor
from solver.numerics.rounding import fused, rounded

PACKED = 10  # x, y, vx, vy, viscous-term vx, vy, P/rho^2, m, rho, h


class ForceOptions(NamedTuple):
    """What the force pass computes: the terms that are on, compiled as constants (``pair_pass``)."""
    kernel: int                  # kernels.CUBIC_SPLINE | WENDLAND_C2
    laminar: bool                # Morris' laminar viscosity
    artificial: bool             # Monaghan's artificial viscosity
    repulsive: bool              # repulsive walls (else the walls are dynamic boundary particles)
    diffusion: int               # density_diffusion.NONE | MOLTENI | ANTUONO
    renormalised: bool           # the renormalised continuity equation for fluid rows
    wall_diffusion: bool         # the density diffusion also over fluid-wall pairs (Molteni's flux)
    shift_form: int              # 0 Skillen, 1 delta+ (physics/shifting.py)
    shift_density: bool = False  # with the shifting sums, also grad rho (the density correction)
    with_shift: bool = False     # the shifting sums (the step's second evaluation, when due)
    const_h: bool = False        # every row has the same h (set by ``bind_forces``)
    cached_f: bool = False       # the pre-pass kept each pair's kernel factor (ForceArrays.pair_f)


class ForceConstants(NamedTuple):
    s: float           # the kernel's normalisation (kernels.norm)
    support: float     # the support radius in units of h
    nu: float          # kinematic viscosity times the lattice normalisation of Morris' Laplacian
    rho0: float        # reference density
    c0: float          # numerical sound speed
    alpha: float       # artificial viscosity coefficient
    rep_d: float       # the repulsive force's D
    rep_r0: float      # the repulsive force's reach r0
    fx: float          # body force per unit mass, x
    fy: float          # body force per unit mass, y
    vol0: float        # the lattice volume dx^d of the shifting concentration
    diff_coeff: float  # delta c0 of the density diffusion
    dx0: float         # the lattice spacing, for the delta+ shift's W(dx)


class ForceArrays(NamedTuple):
    acc: np.ndarray         # (rows, 2) out: accelerations
    drho: np.ndarray        # (rows,) out: density rates
    shift_grad: np.ndarray  # (rows, shifting.COLUMNS) out: the shifting sums (with_shift only)
    renorm: np.ndarray      # (rows, prepass.RENORM) L and <grad rho>^L (halo rows refreshed)
    q: np.ndarray           # (rows, PACKED) work: the packed rows
    pair_f: np.ndarray      # the pre-pass's kernel factor of each half-list pair (cached_f only)


def force_arrays(acc, drho, shift_grad, renorm, q=None, pair_f=None):
    """ForceArrays with the packed rows allocated when ``q`` is None (or too short) and an empty
    ``pair_f`` for None (the force pass then computes its kernel factors)."""
    if q is None or q.shape[0] < acc.shape[0]:
        q = np.empty((acc.shape[0], PACKED))
    return ForceArrays(acc, drho, shift_grad, renorm, q, np.empty(0) if pair_f is None else pair_f)


def forces(rows, lists, arrays, consts, options):
    """Accelerations and density rates of every row, visiting each pair once (half lists).

    Both ANTUONO and ``renormalised`` read ``arrays.renorm`` (prepass.renormalisation; halo rows
    refreshed). ``wall_diffusion``: only for walls whose density is integrated (WallModel.diffuses).
    The pair loop is compiled once per combination of options (``pair_pass``), so each combination
    runs branch-free. Returns (max |mu_ab| over fluid pairs, max |a| over
    owned fluid particles) for the step limits."""
    return bind_forces(rows, lists, arrays, consts, options)(options.with_shift)


def bind_forces(rows, lists, arrays, consts, options):
    """``forces`` bound to its records: returns ``call(with_shift)``, which runs the pass (with the
    shifting sums, and ``options.shift_density``'s, when ``with_shift``). The arrays are read when
    called, so a binding holds while the rows' arrays are only updated in place (between rebuilds)
    and h stays what it was (its constant-h test is made here)."""
    options = options._replace(const_h=bool(constant(rows.h)), cached_f=bool(arrays.pair_f.size > 0))
    plain = bound_call(pair_pass(options._replace(with_shift=False, shift_density=False)),
                       rows, lists, arrays, consts)
    shifted = bound_call(pair_pass(options._replace(with_shift=True)), rows, lists, arrays, consts)

    def call(with_shift=False):
        return (shifted if with_shift else plain)()

    return call


@njit(cache=True, inline="always")
def _add_shift_sums(grad, i, j, fw, cw, gx, gy, vol_i, vol_j, du, dv):
    """Both rows' shifting sums of pair (i, j): grad C weighted by ``fw``, C by ``cw`` (a form's
    weights, physics/shifting.py) and the velocity gradients of (du, dv) = w_j - w_i."""
    grad[i, 0] += fw * gx
    grad[i, 1] += fw * gy
    grad[j, 0] -= fw * gx
    grad[j, 1] -= fw * gy
    add_to_both(grad, i, j, 2, cw, cw)
    uix, uiy = difference_gradient(vol_j, du, gx, gy)
    vix, viy = difference_gradient(vol_j, dv, gx, gy)
    ujx, ujy = difference_gradient(vol_i, du, gx, gy)
    vjx, vjy = difference_gradient(vol_i, dv, gx, gy)
    add_to_both(grad, i, j, 3, uix, ujx)
    add_to_both(grad, i, j, 4, uiy, ujy)
    add_to_both(grad, i, j, 5, vix, vjx)
    add_to_both(grad, i, j, 6, viy, vjy)


@lru_cache(maxsize=None)
def pair_pass(options):
    """The fused pair pass for one ``ForceOptions``, compiled (or loaded from numba's cache) on
    first use only: the options are closure constants, so the compiler drops the branches of the
    terms that are off. Each pair's sums keep the order and the expressions of the generic loop,
    so results are bitwise those of one loop with run-time flags.

    A pair's shared factors are computed once and added to both particles with the masses swapped
    (the momentum and continuity terms are antisymmetric, resp. symmetric, in a and b), in the global
    order of ``neighbours.build_half_lists``. Only owned rows' rates are complete."""
    (kernel, laminar, artificial, repulsive, diffusion, renormalised, wall_diffusion, shift_form,
     shift_density, with_shift, const_h, cached_f) = options

    @njit(cache=True, error_model="numpy", fastmath=PAIR_MATH)
    def pass_(rows, lists, arrays, consts):
        x, v, v_visc, rho, p, m, h, kind = rows
        order, hstart, hnbr, n_own = lists
        out_acc, out_drho, shift_grad, renorm, q, pair_f = arrays
        s, support, nu, rho0, c0, alpha, rep_d, rep_r0, fx, fy, vol0, diff_coeff, dx0 = consts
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
        inv_h_const = 1.0 / h_const
        max_mu = 0.0
        for a in range(n_all):
            i, fluid_i = row(order, kind, a)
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
                j, fluid_j = row(hnbr, kind, k)
                if not fluid_i and not fluid_j:
                    continue  # wall-wall pairs add nothing
                if cached_f:  # the pre-pass's F_ab, the same product of the same numbers
                    f = pair_f[k]
                    if f == 0.0:  # beyond the support (F_ab is not 0 within it)
                        continue
                dx, dy, r2, hij, inside = pair_geometry(xi, yi, hi, q[j, 0], q[j, 1], q[j, 9],
                                                        support, const_h, h_const)
                if not cached_f and (not inside or r2 == 0.0):
                    continue
                inv_h = inv_h_const if const_h else 1.0 / hij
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
                        fw, cw = shifting.skillen_weights(vol0, w_q(kernel, qij), sh2)
                    else:
                        fw, cw = shifting.delta_plus_weights(
                            vol0, w_q(kernel, qij), rounded(w_q(kernel, dx0 * inv_h)), sh2)
                    _add_shift_sums(shift_grad, i, j, fw, cw, gx, gy, mi / rhoi, mj / rhoj,
                                    q[j, 4] - wxi, q[j, 5] - wyi)
                    if shift_density and fluid_i and fluid_j:
                        d = rhoj - rhoi
                        gix, giy = difference_gradient(mj / rhoj, d, gx, gy)
                        gjx, gjy = difference_gradient(mi / rhoi, d, gx, gy)
                        add_to_both(shift_grad, i, j, 8, gix, gjx)
                        add_to_both(shift_grad, i, j, 9, giy, gjy)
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

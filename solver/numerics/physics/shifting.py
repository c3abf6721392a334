"""Particle shifting, in two forms (``shifting_form``), applied to fluid particles after a step.

Skillen form (``skillen``; Lind, Xu, Stansby & Rogers 2012, in the form of Skillen, Lind, Stansby &
Rogers 2013, eq. 13):

    delta r_a = -A h |v_a| dt grad C_a,     grad C_a = sum_b V0 grad_a W_ab.

It moves particles down gradients of particle
concentration, keeping the distribution near a lattice where the flow would otherwise bunch particles
along streamlines (the cavity: particles near the lid travel about one cavity length per viscous
time). Scaling with |v_a| dt makes the shift proportional to the distance moved in the step, so fluid
at rest is never shifted (and, in the Taylor-Green vortex, the stagnation points are barely shifted).

delta+ form (``delta_plus``; Sun, Colagrossi, Marrone & Zhang 2017, Comput. Methods Appl. Mech.
Engrg. 315, 25, eq. 7; the delta+-SPH model):

    delta r_a = -CFL Ma (2h)^2 sum_b [1 + R (W_ab / W(dx))^n] V0 grad_a W_ab,   R = 0.2, n = 4,

per time step, with Ma = U/c0 from the flow's reference speed U (the case's velocity scale), not
the local speed, so that stagnation points are regularised as much as the rest of the flow. The
bracket is Monaghan (2000)'s anti-clumping factor against pairing. Sun et al. (2017, p. 29) write
CFL Ma = U dt / h (CFL: the step's Courant number, dt = CFL h / c0), so per unit time
    delta r_a = -C 4 U h dt sum_b [1 + R (W_ab / W(dx))^n] V0 grad_a W_ab,
and the coefficient C (parameter ``shifting``) is 1 for Sun et al. (2017) exactly; Sun, Colagrossi,
Marrone, Antuono & Zhang (2019), Comput. Methods Appl. Mech. Engrg. 348, 912, write the same shift
as a velocity -Ma (2h) c0 sum_b [...] (i.e. C = 0.5). Published range: C = 0.5-1. In the per-step
notation dr = -C' Ma (2h)^2 grad C, C' = C c0 dt / h = C times the step's Courant number (about
0.25 here, so C = 0.8 is C' = 0.2). The shift is capped at ``max_shift`` like the Skillen form.

Common to both forms: the concentration uses the lattice volume V0 = dx^d for every particle
(a particle-number density), not m_b/rho_b: it then measures only how far the particles are from a
lattice, and a lattice of particles whose densities differ slightly (fluid next to dynamic-boundary
walls) is not shifted; a particle whose kernel is truncated (C_a = sum_b V0 W_ab below
``FULL_SUPPORT``: next to a free surface) is not shifted either, nor is a fluid particle that sees a
repulsive-wall particle (a single row that does not complete the kernel), since there grad C points
out of the fluid and pulls particles onto the wall. (With m_b/rho_b, the walls' density lag of
about 1e-4 drifted Poiseuille's layers towards the walls and raised its error at 80 across from
0.11 % to 1.2 %.) Each shift is capped at ``max_shift``. Wall particles take part in the sums (they
complete the kernel) but are not shifted. The velocity is corrected to first order,
v_a <- v_a + (delta r_a . grad) v_a, with grad v_a = sum_b (m_b/rho_b)(v_b - v_a) grad_a W_ab using
the walls' viscous-term velocities, so shifting does not carry momentum across streamlines.

The density after a shift (``shift_density``): ``none`` leaves it (the particle keeps its density);
``gradient`` samples the field at the new position to first order, rho_a <- rho_a + delta r_a . grad
rho_a with grad rho_a = sum_b (m_b/rho_b)(rho_b - rho_a) grad_a W_ab over fluid neighbours
(dynamic-boundary wall densities lag the fluid's and are not a sample of its field); ``ale`` is Sun
et al. (2019)'s ALE continuity equation with the shifting velocity, integrated over the shift,
    d rho_a = sum_b m_b (dr_a - dr_b) . grad_a W_ab + sum_b V_b (rho_a dr_a + rho_b dr_b) . grad_a W_ab
(density_passes.shift_density_change, a pair pass of its own; ``ale_pair``): the first sum is the change of
sum_b m_b W_ab the shift causes, the second the divergence of rho dr; for a uniform density they
cancel and for a translation their sum is dr . grad rho. It ties the density to the particle
arrangement like summation density does: in the Taylor-Green vortex it removed the plain continuity
equation's mean-density drift but raised the pressure noise to 1-2 Pa
(docs/decisions/2026-12-21-default-numerics.md).

The sums are accumulated in the pair loop of the step's second (midpoint) evaluation (rates.py adds
each pair's ``skillen_weights`` or ``delta_plus_weights`` and the difference gradients of
physics/gradients.py of the velocity and the density), so shifting costs no pass of its own (but for
``ale``); ``displacements`` and ``displacements_delta_plus`` turn them into the
shift applied after the corrector (Model.apply_shift).
"""
from numba import njit

FULL_SUPPORT = 0.95  # smallest sum_b V0 W_ab (1 on a full lattice) at which a particle is shifted
COLUMNS = 10  # per row: grad C (2), C, grad u (2), grad v (2), truncated (0 or 1), grad rho (2)
TENSILE_R = 0.2  # delta+ anti-clumping factor 1 + R (W_ab / W(dx))^n (Sun et al. 2017, p. 29)
TENSILE_N = 4


@njit(cache=True, inline="always")
def skillen_weights(vol0, wq, sh2):
    """A pair's weights (f, c) in the concentration sums of the Skillen form: grad C_a gets
    f grad_a W_ab (f = V0), C_a gets c = V0 W_ab; ``wq``: W in units of s/h^d, ``sh2`` = s/h^2."""
    return vol0, vol0 * sh2 * wq


@njit(cache=True, error_model="numpy")
def displacements(grad, v, h, kind, n_own, coeff, dt, max_shift, out_dr, out_dv):
    """Shift and first-order velocity correction of every owned fluid particle (not applied)."""
    for i in range(n_own):
        out_dr[i, 0] = 0.0
        out_dr[i, 1] = 0.0
        out_dv[i, 0] = 0.0
        out_dv[i, 1] = 0.0
        if kind[i] != 0 or grad[i, 7] > 0.0 or grad[i, 2] < FULL_SUPPORT:
            continue
        speed = (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]) ** 0.5
        amp = coeff * h[i] * speed * dt
        sx = -amp * grad[i, 0]
        sy = -amp * grad[i, 1]
        mag = (sx * sx + sy * sy) ** 0.5
        if mag > max_shift:
            sx *= max_shift / mag
            sy *= max_shift / mag
        out_dr[i, 0] = sx
        out_dr[i, 1] = sy
        out_dv[i, 0] = sx * grad[i, 3] + sy * grad[i, 4]
        out_dv[i, 1] = sx * grad[i, 5] + sy * grad[i, 6]


@njit(cache=True, inline="always")
def delta_plus_weights(vol0, wq, wq_dx, sh2):
    """As ``skillen_weights`` for the delta+ form: grad C weighted by f = V0 (1 + R (W_ab / W(dx))^n);
    ``wq``, ``wq_dx``: W in units of s/h^d at q and at q = dx/h."""
    t = wq / wq_dx
    t2 = t * t
    return vol0 * (1.0 + TENSILE_R * t2 * t2), vol0 * sh2 * wq


@njit(cache=True, inline="always")
def delta_plus_row(grad, h, kind, i, amp, max_shift):
    """(shifts, sx, sy) of row i: the delta+ shift -amp h sum_b [...] V0 grad_a W_ab, amp = 4 C U dt,
    at most ``max_shift`` long; (False, 0, 0) for a row that is not shifted (a wall, next to a
    repulsive wall, or without a full kernel support)."""
    if kind[i] != 0 or grad[i, 7] > 0.0 or grad[i, 2] < FULL_SUPPORT:
        return False, 0.0, 0.0
    sx = -amp * h[i] * grad[i, 0]
    sy = -amp * h[i] * grad[i, 1]
    mag = (sx * sx + sy * sy) ** 0.5
    if mag > max_shift:
        sx *= max_shift / mag
        sy *= max_shift / mag
    return True, sx, sy


@njit(cache=True, error_model="numpy")
def displacements_delta_plus(grad, h, kind, n_own, coeff, speed, dt, max_shift, with_density,
                             out_dr, out_dv, out_drho):
    """delta+ shift -C 4 U h dt sum_b [...] V0 grad_a W_ab of every owned fluid particle, its
    first-order velocity correction and (``with_density``) density correction (not applied)."""
    amp = 4.0 * coeff * speed * dt
    for i in range(n_own):
        out_dr[i, 0] = 0.0
        out_dr[i, 1] = 0.0
        out_dv[i, 0] = 0.0
        out_dv[i, 1] = 0.0
        out_drho[i] = 0.0
        shifts, sx, sy = delta_plus_row(grad, h, kind, i, amp, max_shift)
        if not shifts:
            continue
        out_dr[i, 0] = sx
        out_dr[i, 1] = sy
        out_dv[i, 0] = sx * grad[i, 3] + sy * grad[i, 4]
        out_dv[i, 1] = sx * grad[i, 5] + sy * grad[i, 6]
        if with_density:
            out_drho[i] = sx * grad[i, 8] + sy * grad[i, 9]


@njit(cache=True, error_model="numpy")
def shift_delta_plus(grad, h, kind, n_own, coeff, speed, dt, max_shift, with_density, x, v, rho):
    """``displacements_delta_plus`` applied in the same pass: x += dr, v += dv and (``with_density``)
    rho += drho, with no arrays between (a small run's shift was mostly its temporaries). Every
    owned row adds its (possibly zero) terms, as the array form did, so the bits are the same."""
    amp = 4.0 * coeff * speed * dt
    for i in range(n_own):
        shifts, sx, sy = delta_plus_row(grad, h, kind, i, amp, max_shift)
        dvx = 0.0
        dvy = 0.0
        drho = 0.0
        if shifts:
            dvx = sx * grad[i, 3] + sy * grad[i, 4]
            dvy = sx * grad[i, 5] + sy * grad[i, 6]
            if with_density:
                drho = sx * grad[i, 8] + sy * grad[i, 9]
        x[i, 0] += sx
        x[i, 1] += sy
        v[i, 0] += dvx
        v[i, 1] += dvy
        if with_density:
            rho[i] += drho


@njit(cache=True, error_model="numpy")
def density_correction(grad, n_own, out_dr, out_drho):
    """rho_a <- rho_a + delta r_a . grad rho_a after a Skillen-form shift (``displacements``)."""
    for i in range(n_own):
        out_drho[i] = out_dr[i, 0] * grad[i, 8] + out_dr[i, 1] * grad[i, 9]


@njit(cache=True, inline="always")
def ale_pair(dxa, dya, dxb, dyb, rho_a, rho_b, gx, gy):
    """The two pair factors of the ALE density change of a shift (density_passes.py):
    (dr_a - dr_b) . grad_a W_ab (times m_b: the change of sum_b m_b W_ab, the Lagrangian part) and
    (rho_a dr_a + rho_b dr_b) . grad_a W_ab (times V_b: the divergence of rho dr)."""
    lag = (dxa - dxb) * gx + (dya - dyb) * gy
    div = (rho_a * dxa + rho_b * dxb) * gx + (rho_a * dya + rho_b * dyb) * gy
    return lag, div

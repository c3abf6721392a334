"""Particle shifting (Lind, Xu, Stansby & Rogers 2012; in the form of Skillen, Lind, Stansby &
Rogers 2013, eq. 13):

    delta r_a = -A h |v_a| dt grad C_a,     grad C_a = sum_b V0 grad_a W_ab,

applied to fluid particles after each step. It moves particles down gradients of particle
concentration, keeping the distribution near a lattice where the flow would otherwise bunch particles
along streamlines (the cavity: particles near the lid travel about one cavity length per viscous
time). Scaling with |v_a| dt makes the shift proportional to the distance moved in the step, so fluid
at rest is never shifted. The concentration uses the lattice volume V0 = dx^d for every particle
(a particle-number density), not m_b/rho_b: it then measures only how far the particles are from a
lattice, and a lattice of particles whose densities differ slightly (fluid next to dynamic-boundary
walls) is not shifted; a particle whose kernel is truncated (C_a = sum_b V0 W_ab below
``FULL_SUPPORT``: next to a free surface) is not shifted either, nor is a fluid particle that sees a
repulsive-wall particle (a single row that does not complete the kernel), since there grad C points
out of the fluid and pulls particles onto the wall; with m_b/rho_b, the walls' density lag of about 1e-4 drifted Poiseuille's
layers towards the walls and raised its error at 80 across from 0.11 % to 1.2 %. Each shift is capped at ``max_shift``. Wall particles take part in the sums
(they complete the kernel) but are not shifted. The velocity is corrected to first order,
v_a <- v_a + (delta r_a . grad) v_a, with grad v_a = sum_b (m_b/rho_b)(v_b - v_a) grad_a W_ab using
the walls' viscous-term velocities, so shifting does not carry momentum across streamlines.
"""
from numba import njit

from solver.kernels import dwdr_over_r, w

FULL_SUPPORT = 0.95  # smallest sum_b V0 W_ab (1 on a full lattice) at which a particle is shifted


@njit(cache=True)
def shift(x, v, v_visc, rho, m, h, kind, nbr_start, nbr, n_own, kernel, s, dim, support,
          coeff, dt, max_shift, vol0, repulsive, out_dr, out_dv):
    """Shift and velocity correction of every owned fluid particle (does not apply them)."""
    for i in range(n_own):
        out_dr[i, 0] = 0.0
        out_dr[i, 1] = 0.0
        out_dv[i, 0] = 0.0
        out_dv[i, 1] = 0.0
        if kind[i] != 0:
            continue
        gx = 0.0
        gy = 0.0
        conc = 0.0
        truncated = False
        uxx = 0.0
        uxy = 0.0
        vyx = 0.0
        vyy = 0.0
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[k]
            if repulsive and kind[j] != 0:
                truncated = True
                break
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r2 = dx * dx + dy * dy
            hij = 0.5 * (h[i] + h[j])
            if r2 >= (support * hij) ** 2:
                continue
            r = r2 ** 0.5
            conc += vol0 * w(kernel, r, hij, s, dim)
            if r2 == 0.0:
                continue
            inv_h = 1.0 / hij
            g = s * inv_h * inv_h * inv_h * inv_h * dwdr_over_r(kernel, r * inv_h)  # (1/r) dW/dr
            gx += vol0 * g * dx
            gy += vol0 * g * dy
            f = m[j] / rho[j] * g
            du = v_visc[j, 0] - v_visc[i, 0]
            dv = v_visc[j, 1] - v_visc[i, 1]
            uxx += du * f * dx
            uxy += du * f * dy
            vyx += dv * f * dx
            vyy += dv * f * dy
        if truncated or conc < FULL_SUPPORT:
            continue
        speed = (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]) ** 0.5
        a = coeff * h[i] * speed * dt
        sx = -a * gx
        sy = -a * gy
        mag = (sx * sx + sy * sy) ** 0.5
        if mag > max_shift:
            sx *= max_shift / mag
            sy *= max_shift / mag
        out_dr[i, 0] = sx
        out_dr[i, 1] = sy
        out_dv[i, 0] = sx * uxx + sy * uxy
        out_dv[i, 1] = sx * vyx + sy * vyy

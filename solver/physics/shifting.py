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
out of the fluid and pulls particles onto the wall. (With m_b/rho_b, the walls' density lag of
about 1e-4 drifted Poiseuille's layers towards the walls and raised its error at 80 across from
0.11 % to 1.2 %.) Each shift is capped at ``max_shift``. Wall particles take part in the sums (they
complete the kernel) but are not shifted. The velocity is corrected to first order,
v_a <- v_a + (delta r_a . grad) v_a, with grad v_a = sum_b (m_b/rho_b)(v_b - v_a) grad_a W_ab using
the walls' viscous-term velocities, so shifting does not carry momentum across streamlines.

The sums are accumulated in the pair loop of the step's second (midpoint) evaluation (rates.forces
calls ``accumulate``), so shifting costs no pass of its own; ``displacements`` turns them into the
shift applied after the corrector.
"""
from numba import njit

from solver.kernels import w_q

FULL_SUPPORT = 0.95  # smallest sum_b V0 W_ab (1 on a full lattice) at which a particle is shifted
COLUMNS = 8  # per row: grad C (2), C, grad u (2), grad v (2), truncated (0 or 1)


@njit(cache=True, inline="always")
def accumulate(grad, i, j, vol0, kernel, q, sh2, gx, gy, vol_i, vol_j, du, dv):
    """Add pair (i, j) to both rows' sums; (gx, gy) = grad_i W_ij, (du, dv) = w_j - w_i."""
    c = vol0 * sh2 * w_q(kernel, q)
    grad[i, 0] += vol0 * gx
    grad[i, 1] += vol0 * gy
    grad[j, 0] -= vol0 * gx
    grad[j, 1] -= vol0 * gy
    grad[i, 2] += c
    grad[j, 2] += c
    # grad phi_a = sum_b V_b (phi_b - phi_a) grad_a W_ab, for a = i and a = j
    grad[i, 3] += vol_j * du * gx
    grad[i, 4] += vol_j * du * gy
    grad[i, 5] += vol_j * dv * gx
    grad[i, 6] += vol_j * dv * gy
    grad[j, 3] += vol_i * du * gx
    grad[j, 4] += vol_i * du * gy
    grad[j, 5] += vol_i * dv * gx
    grad[j, 6] += vol_i * dv * gy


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

"""The renormalisation (kernel-gradient correction) matrix of a particle.

Randles & Libersky (1996), Comput. Methods Appl. Mech. Engrg. 139, 375, and Bonet & Lok (1999),
Comput. Methods Appl. Mech. Engrg. 180, 97:

    L_a = [ sum_b (x_b - x_a) (x) grad_a W_ab V_b ]^-1,     V_b = m_b / rho_b.

On a full, regular support M = L^-1 is close to the identity; L_a grad_a W_ab in place of
grad_a W_ab makes the difference form sum_b V_b (phi_b - phi_a) L_a grad_a W_ab of a gradient exact
for every linear field phi on any particle arrangement (a strained lattice, a truncated support).
With a radial kernel grad_a W_ab = F_ab r_ab (r_ab = x_a - x_b), M = -sum_b F_ab V_b r_ab r_ab^T is
symmetric: three numbers per particle.

Used by the renormalised continuity equation (continuity.py) and Antuono et al.'s density diffusion
(density_diffusion.py). The sums run over a fluid particle's fluid and dynamic-wall neighbours
(the walls complete the support), not over repulsive-wall particles (a single row, not part of the
discretisation). ``moment_pair`` is one pair's term (prepass.py adds it to both rows), ``invert``
turns the sums into L.
"""
from numba import njit

COLUMNS = 3      # per row: L_xx, L_xy, L_yy
SINGULAR = 1e-6  # det M below this (det M = 1 on a full lattice): L = identity (no correction)


@njit(cache=True, inline="always")
def moment_pair(dx, dy, gx, gy):
    """The pair's (x_b - x_a) (x) grad_a W_ab as (xx, xy, yy); (dx, dy) = x_a - x_b, (gx, gy) =
    grad_a W_ab. Row a adds V_b times it to M_a, row b V_a times it (both factors change sign)."""
    return -dx * gx, -dx * gy, -dy * gy


@njit(cache=True, inline="always")
def invert(mxx, mxy, myy):
    """L = M^-1 of the symmetric 2 x 2 matrix M, as (L_xx, L_xy, L_yy); the identity when M is
    near singular (a particle with very few neighbours)."""
    det = mxx * myy - mxy * mxy
    if abs(det) < SINGULAR:
        return 1.0, 0.0, 1.0
    return myy / det, -mxy / det, mxx / det


@njit(cache=True, inline="always")
def apply(lxx, lxy, lyy, gx, gy):
    """L grad W."""
    return lxx * gx + lxy * gy, lxy * gx + lyy * gy

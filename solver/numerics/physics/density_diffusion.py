"""Density diffusion in the continuity equation (delta-SPH).

With continuity density, the density (hence pressure) field carries particle-scale noise that no
term of the paper's equations damps: in the Taylor-Green vortex at 50 x 50 its rms is 2.5-4 Pa
against an exact amplitude of 5 Pa. delta-SPH adds a diffusive flux to the continuity equation,

    d rho_a/dt = sum_b m_b v_ab . grad_a W_ab  +  delta h c0 sum_b psi_ab . grad_a W_ab V_b,

with V_b = m_b / rho_b, c0 the numerical sound speed, h = h_ab and delta ~ 0.1 (both papers).

Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861, eq. (8):
    psi_ab = 2 (rho_b - rho_a) (x_b - x_a) / |x_b - x_a|^2,
a discrete Laplacian: D_a ~ delta h c0 lap rho on a regular lattice (checked in the tests). It does
not vanish for a linear density field next to a truncated kernel (hydrostatics at a free surface).

Antuono, Colagrossi, Marrone & Molteni (2010), Comput. Phys. Commun. 181, 532, eqs. (5)-(6):
    psi_ab = 2 (rho_b - rho_a) (x_b - x_a) / |x_b - x_a|^2  -  (<grad rho>^L_a + <grad rho>^L_b),
    <grad rho>^L_a = L_a sum_b (rho_b - rho_a) grad_a W_ab V_b,
    L_a = [ sum_b (x_b - x_a) (x) grad_a W_ab V_b ]^-1         (renormalisation.py).
The renormalised gradient is exact for a linear field on any particle configuration, and then
psi_ab . grad_a W_ab = 0 pair by pair; for a quadratic field the trapezoidal identity
rho_b - rho_a = (grad rho_a + grad rho_b) . x_ab / 2 makes psi_ab normal to x_ab, so the term is a
fourth-order operator (~ delta c0 h^3 lap^2 rho): it damps particle-scale noise and leaves the
smooth field alone (Antuono et al. 2010, section 3).

With a radial kernel grad_a W_ab = F_ab r_ab, F_ab = (1/r) dW/dr, and r_ab = x_a - x_b:
    2 (rho_b - rho_a) (x_b - x_a) . grad_a W_ab / r^2 = 2 (rho_a - rho_b) F_ab,
finite at r -> 0 for both kernels, so no eta^2 regularisation is needed (``flux``).

psi_ab is symmetric and grad_b W_ba = -grad_a W_ab, so the pair (a, b) adds X V_b to a and -X V_a
to b: sum_a V_a D_a = 0 to round-off (the term redistributes density, it creates none).

Next to dynamic walls: Fourtakas, Dominguez, Vacondio & Rogers (2019), Comput. Fluids 190, 346
(the LUST paper), diffuse only the dynamic part rho^D = rho - rho^H of the density, rho^H the
hydrostatic density (the Tait inverse of rho0 g z), because with a wall's truncated or dummy support
the hydrostatic gradient itself drives a spurious flux; DualSPHysics offers it for fluid-fluid pairs
only (DensityDT = 2) or for fluid-wall pairs too (DensityDT = 3, "full"). Implemented here: the
fluid-fluid pairs always, and with ``wall_diffusion`` (off by default) the pairs of a fluid particle
and a dynamic-wall particle too, on both rows, with Molteni's flux alone (a wall row has no
renormalised gradient). The wall side is what matters: continuity alone moves a dynamic wall
particle's density and nothing brings it back, so where the flow keeps passing it (the cavity's lid
corners) it drifts for as long as the run lasts, until the run stops (WallModel.diffuses); the
flux pulls it toward its fluid neighbours' density, and being antisymmetric it still creates no
density (sum over fluid and wall rows of V_a D_a = 0). Walls whose density each evaluation sets
(the extrapolated wall pressure) and repulsive walls take no part. Why it is off: walls whose
density follows the fluid's no longer hold the fluid's mean density at rho0, as the extrapolated
wall pressure does not (the paper's cavity at 80 x 80: +0.11 % and a kinetic energy that varies by
1.2-1.5 % over the last l/U, against -0.03 % and 0.24 % without). The
renormalised gradient of a fluid particle sums over its fluid and dynamic-wall neighbours, like L
(the walls complete its support; repulsive-wall particles are left out). No case here has a body force across a wall (the Poiseuille force
is along the periodic axis), so rho^H is uniform and rho^D diffuses exactly as rho: the hydrostatic
subtraction is not implemented (it would matter for molteni under gravity; antuono's renormalised
form is exact for the linear hydrostatic field anyway).
"""
from numba import njit

NONE, MOLTENI, ANTUONO = 0, 1, 2
IDS = {"none": NONE, "molteni": MOLTENI, "antuono": ANTUONO}


@njit(cache=True, inline="always")
def flux(rho_a, rho_b, f):
    """Molteni's psi_ab . grad_a W_ab = 2 (rho_a - rho_b) F_ab, F_ab = (1/r) dW/dr."""
    return 2.0 * (rho_a - rho_b) * f


@njit(cache=True, inline="always")
def correction(ga_x, ga_y, gb_x, gb_y, gx, gy):
    """Antuono's - (<grad rho>^L_a + <grad rho>^L_b) . grad_a W_ab."""
    return -((ga_x + gb_x) * gx + (ga_y + gb_y) * gy)

"""Continuity equation, paper eq. (8) (Monaghan 1992):

    d rho_a / dt = sum_b m_b v_ab . grad_a W_ab

v_ab is the rate at which particle *positions* approach: wall particles enter with the velocity at which
they move (zero for every wall here, the sliding lid included: its particles carry U for the viscous
term but stay in place). Wall-wall pairs add nothing to a wall particle's density (Crespo et al. 2007's
dynamic boundary evolves wall density from the fluid only).

Renormalised form (``continuity_form = renormalised``; the velocity divergence with the
kernel-gradient correction of Randles & Libersky 1996 and Bonet & Lok 1999, renormalisation.py):

    d rho_a / dt = rho_a sum_b V_b v_ab . L_a grad_a W_ab,     V_b = m_b / rho_b,

i.e. -rho_a (div v)_a with a divergence that is exact for every linear velocity field on any
particle arrangement. Why: the plain form is exactly d/dt of the summation density sum_b m_b W_ab,
so it also counts as compression what is only the particle arrangement changing. A lattice strained
by a linear (divergence-free) flow, as at the hyperbolic stagnation points of the Taylor-Green
vortex, gains sum_b m_b W_ab at second order in the strain: measured there, the mean density rose
by 1.2 % (a mean pressure of 12 Pa, sixty times the flow's dynamic pressure at t = 2 L/U) within
0.2 L/U, while shifting put the particles back on a lattice without giving that density back; the
kinetic energy lost to that compression and the disorder forces of the large mean pressure
dominated the error (the fitted Taylor-Green amplitude 2.9 % low at t = 2 L/U, velocity noise 2 %
rms). With the renormalised form the mean pressure stays within 0.5 Pa of zero and the noise falls
to 0.2-0.4 % rms. Applied to fluid particles, over their fluid and dynamic-wall neighbours; a wall
particle takes L = identity, i.e. rho_w sum_f V_f v_wf . grad_w W_wf over its fluid neighbours f
(Antuono et al. 2010's form of the plain equation). The pair sum is no longer
antisymmetric, so sum_a V_a d rho_a/dt = 0 holds only to the order of the discretisation.
"""
from numba import njit


@njit(cache=True, inline="always")
def pair_rate(m_b, vx, vy, gx, gy):
    """m_b v_ab . grad_a W_ab for one pair (2D components)."""
    return m_b * (vx * gx + vy * gy)


@njit(cache=True, inline="always")
def renormalised_coefficient(rho_a, vol_b):
    """The factor rho_a V_b that takes the place of m_b in the renormalised form: the pair adds
    rho_a V_b pair_rate(1, v_ab, L_a grad_a W_ab) to d rho_a/dt."""
    return rho_a * vol_b

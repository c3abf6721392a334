"""Continuity equation, paper eq. (8) (Monaghan 1992):

    d rho_a / dt = sum_b m_b v_ab . grad_a W_ab

v_ab is the rate at which particle *positions* approach: wall particles enter with the velocity at which
they move (zero for every wall here, the sliding lid included: its particles carry U for the viscous
term but stay in place). Wall-wall pairs add nothing to a wall particle's density (Crespo et al. 2007's
dynamic boundary evolves wall density from the fluid only).
"""
from numba import njit


@njit(cache=True, inline="always")
def pair_rate(m_b, vx, vy, gx, gy):
    """m_b v_ab . grad_a W_ab for one pair (2D components)."""
    return m_b * (vx * gx + vy * gy)

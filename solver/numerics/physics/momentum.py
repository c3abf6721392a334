"""Pressure gradient in the momentum equation, paper eqs. (9)-(10) (Monaghan 1992):

    (d v_a/dt)_p = - sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2) grad_a W_ab

The symmetric form conserves linear momentum pair by pair. Artificial viscosity Pi_ab (viscosity.py)
enters the same bracket. The pair loop (rates.py) computes P/rho^2 once per particle (``p_over_rho2``) and adds the two.
"""
from numba import njit


@njit(cache=True, inline="always")
def p_over_rho2(p, rho):
    """P/rho^2 of one particle; a pair's bracket is P_a/rho_a^2 + P_b/rho_b^2 (times -m_b grad_a W_ab)."""
    return p / (rho * rho)

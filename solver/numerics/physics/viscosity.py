"""Viscous terms of the momentum equation.

Laminar viscosity, Morris, Fox & Zhu (1997), paper eq. (14):
    (d v_a/dt)_nu = sum_b m_b 4 nu (r_ab . grad_a W_ab) / ((rho_a + rho_b)(r^2 + eta^2)) v_ab
Artificial viscosity, Monaghan (1992), paper eqs. (11)-(13):
    Pi_ab = -alpha cbar_ab mu_ab / rhobar_ab  if v_ab . r_ab < 0, else 0,
    mu_ab = h v_ab . r_ab / (r^2 + eta^2), cbar_ab = (c_a + c_b)/2, rhobar_ab = (rho_a + rho_b)/2,
with eta^2 = 0.01 h^2. Pi_ab enters the pressure bracket of momentum.py.
v_ab here uses the viscous-term velocities: a wall particle carries its prescribed velocity or the one
extrapolated from the fluid (walls.py).
"""
from numba import njit


@njit(cache=True, inline="always")
def morris_factor(m_b, nu, rho_a, rho_b, r_dot_grad, inv_r2_eta2):
    """The scalar that multiplies v_ab in Morris' term, given 1/(r^2 + eta^2) (shared with mu_ab)."""
    return m_b * 4.0 * nu * r_dot_grad * inv_r2_eta2 / (rho_a + rho_b)


@njit(cache=True, inline="always")
def mu_ab(h, v_dot_r, inv_r2_eta2):
    """Monaghan's mu_ab = h v_ab . r_ab / (r^2 + eta^2); its largest |value| also bounds dt."""
    return h * v_dot_r * inv_r2_eta2


@njit(cache=True, inline="always")
def monaghan_pi(alpha, c_a, c_b, rho_a, rho_b, mu, v_dot_r):
    """Pi_ab, zero for receding pairs."""
    if v_dot_r >= 0.0:
        return 0.0
    return -alpha * 0.5 * (c_a + c_b) * mu / (0.5 * (rho_a + rho_b))

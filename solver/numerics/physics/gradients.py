"""The SPH difference gradient of a field phi, one pair at a time:

    grad phi_a = sum_b V_b (phi_b - phi_a) grad_a W_ab,     V_b = m_b / rho_b

(Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, 543: the form that vanishes for a constant field). For the pair (a, b) and
the same d = phi_b - phi_a, row b's term is V_a d grad_a W_ab: both factors change sign. Used for
Antuono et al.'s density gradient (density_diffusion.py, before its renormalisation) and for the
velocity and density gradients of the shifting corrections (shifting.py).
"""
from numba import njit


@njit(cache=True, inline="always")
def difference_gradient(vol_b, d, gx, gy):
    """V_b d grad_a W_ab, d = phi_b - phi_a, (gx, gy) = grad_a W_ab: the pair's term of row a."""
    return vol_b * d * gx, vol_b * d * gy

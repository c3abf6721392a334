"""Tait equation of state, paper eq. (15) (Monaghan 1994; Batchelor 1967):

    P = B ((rho / rho0)^gamma - 1),   B = c0^2 rho0 / gamma,   gamma = 7,
and its inverse rho = rho0 (1 + P/B)^(1/gamma). The local sound speed is c = c0 (rho/rho0)^((gamma-1)/2).
"""
import numpy as np
from numba import njit

GAMMA = 7.0


@njit(cache=True, error_model="numpy")
def pressure(rho, rho0, c0, out):
    """P_a = B ((rho_a/rho0)^7 - 1) for every particle, written into ``out``."""
    b = c0 * c0 * rho0 / GAMMA
    for i in range(rho.shape[0]):
        r = rho[i] / rho0
        r2 = r * r
        out[i] = b * (r2 * r2 * r2 * r - 1.0)


@njit(cache=True, inline="always")
def density_at(p, rho0, c0):
    """Inverse of ``pressure`` for one particle: rho = rho0 (1 + P/B)^(1/7) (1 + P/B at least 1e-12)."""
    b = c0 * c0 * rho0 / GAMMA
    return rho0 * max(1.0 + p / b, 1e-12) ** (1.0 / GAMMA)


@njit(cache=True)
def density(p, rho0, c0, out):
    """Inverse of ``pressure``: rho_a = rho0 (1 + P_a/B)^(1/7)."""
    for i in range(p.shape[0]):
        out[i] = density_at(p[i], rho0, c0)


@njit(cache=True, inline="always")
def sound_speed(rho, rho0, c0):
    """c = c0 (rho/rho0)^3 for gamma = 7."""
    r = rho / rho0
    return c0 * r * r * r


def pressure_of(rho, rho0, c0):
    """Convenience for arrays outside the hot path."""
    out = np.empty_like(np.asarray(rho, dtype=np.float64))
    pressure(np.asarray(rho, dtype=np.float64), rho0, c0, out)
    return out


def density_of(p, rho0, c0):
    out = np.empty_like(np.asarray(p, dtype=np.float64))
    density(np.asarray(p, dtype=np.float64), rho0, c0, out)
    return out

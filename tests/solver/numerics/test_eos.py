"""Tait equation of state and its inverse."""
import numpy as np

from solver.numerics.physics.eos import GAMMA, density_of, pressure_of


def test_pressure_is_zero_at_reference_density():
    assert pressure_of(np.array([1000.0]), 1000.0, 0.1)[0] == 0.0


def test_pressure_follows_tait():
    rho = np.array([990.0, 1000.0, 1012.0])
    b = 0.1**2 * 1000.0 / GAMMA
    np.testing.assert_allclose(pressure_of(rho, 1000.0, 0.1), b * ((rho / 1000.0) ** 7 - 1), rtol=1e-14)


def test_inverse_recovers_density():
    rho = np.linspace(800.0, 1200.0, 101)
    np.testing.assert_allclose(density_of(pressure_of(rho, 1000.0, 0.05), 1000.0, 0.05), rho, rtol=1e-13)

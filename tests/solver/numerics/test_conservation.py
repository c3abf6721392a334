"""Conservation laws and equilibria of the discrete equations."""
import numpy as np
import pytest

from solver.contract.domain import Domain
from solver.numerics.halo import PeriodicImages
from solver.numerics.integrator import INTEGRATORS, Midpoint
from solver.numerics.model import Model
from solver.contract.config import resolve
from solver.contract.particles import FLUID, Particles, grid_points
from solver.numerics.setup import build


def periodic_strip(run):
    """A model of fluid only: periodic in x, free above and below; no walls, no body force."""
    params = run.params
    model = build(run)
    dx = model.scheme.dx
    nx, ny = 16, 12
    x = grid_points(nx, ny, dx, 0.0, 0.0)
    rng = np.random.default_rng(7)
    x += rng.uniform(-0.1, 0.1, x.shape) * dx
    p = Particles.lattice(x, np.full(len(x), FLUID), np.zeros_like(x), params["rho0"],
                          params["rho0"] * dx * dx, model.scheme.h0)
    p.v[:] = rng.normal(scale=1e-3, size=x.shape)
    p.rho[:] *= rng.uniform(0.999, 1.001, len(x))
    period = nx * dx
    domain = Domain(lower=(-2 * dx, -10 * dx), upper=(period + 2 * dx, (ny + 10) * dx),
                    fluid_lower=(0.0, -10 * dx), fluid_upper=(period, (ny + 10) * dx),
                    periodic=(True, False))
    return Model(p, domain, model.scheme, PeriodicImages(domain))


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
@pytest.mark.parametrize("viscosity", ["laminar", "artificial", "both"])
@pytest.mark.parametrize("kernel", ["cubic_spline", "wendland_c2"])
def test_total_momentum_is_conserved_to_round_off(viscosity, kernel, integrator):
    """The SPH equations conserve momentum pair by pair. (Particle shifting's first-order velocity
    correction is an interpolation, not a pair force, so it is switched off here.)"""
    run = resolve("poiseuille", {
        "body_force": 0.0, "viscosity": viscosity, "kernel": kernel, "sound_speed": 0.05,
        "resolution": 20, "shifting": 0.0})
    model = periodic_strip(run)
    stepper = INTEGRATORS[integrator](model)
    n = model.n_own

    def momentum():
        return (model.p.m[:n, None] * model.p.v[:n]).sum(axis=0)

    scale = (model.p.m[:n, None] * np.abs(model.p.v[:n])).sum()
    before = momentum()
    for _ in range(100):
        stepper.step(1e-3)
    drift = np.abs(momentum() - before).max() / scale
    assert drift < 1e-12


@pytest.mark.parametrize("case", ["cavity", "poiseuille"])
@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_fluid_at_rest_between_walls_stays_at_rest(case, density):
    force = {"lid_velocity": 0.0} if case == "cavity" else {"body_force": 0.0}
    run = resolve(case, {**force, "density": density, "resolution": 20, "sound_speed": 0.05})
    params = run.params
    model = build(run)
    stepper = Midpoint(model)
    x0 = model.p.x[:model.n_own].copy()
    for _ in range(200):
        stepper.step(1.0)
    assert np.abs(model.p.v[:model.n_own]).max() < 1e-15
    assert np.abs(model.p.x[:model.n_own] - x0).max() < 1e-15
    rho = model.p.rho[:model.n_own] / params["rho0"]
    assert np.abs(rho - 1.0).max() < 1e-12

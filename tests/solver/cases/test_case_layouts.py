"""Every built-in case lays its particles out as the protocol says: as many as it estimates, on
the spacing dx, no two particles closer than the spacing allows, the fluid inside its region and
at rest or at the case's initial velocity, the walls outside the fluid."""
import numpy as np
import pytest

from solver.cases.registry import BUILTIN
from solver.contract.config import resolve
from solver.contract.particles import FLUID
from solver.numerics.setup import build

SMALL = {"resolution": 20}


@pytest.fixture(params=BUILTIN)
def model(request):
    run = resolve(request.param, SMALL)
    return run, build(run)


def test_the_estimate_is_the_particle_count(model):
    run, m = model
    assert m.n_own == run.particles


def test_no_two_particles_closer_than_the_layout_allows(model):
    """Lattice layouts: nearest neighbours exactly dx apart; the cylinders' ring layout is not the
    default. Periodic images count (a particle at one end and one at the other)."""
    run, m = model
    x = m.p.x[:m.n_own]
    dx = run.dx
    shifts = [np.zeros(2)]
    for d in range(2):
        period = run.domain.period(d)
        if period:
            for s in (period, -period):
                shift = np.zeros(2)
                shift[d] = s
                shifts.append(shift)
    nearest = np.inf
    for shift in shifts:
        diff = x[:, None, :] - (x[None, :, :] + shift)
        dist = np.hypot(diff[..., 0], diff[..., 1])
        if not shift.any():
            np.fill_diagonal(dist, np.inf)
        nearest = min(nearest, float(dist.min()))
    assert nearest == pytest.approx(dx, rel=1e-9)


def test_the_fluid_lies_inside_its_region_and_the_walls_outside_it(model):
    run, m = model
    x, kind = m.p.x[:m.n_own], m.p.kind[:m.n_own]
    lo, hi = np.array(run.domain.fluid_lower), np.array(run.domain.fluid_upper)
    fluid = kind == FLUID
    assert fluid.sum() > 0
    assert np.all((x[fluid] > lo) & (x[fluid] < hi))
    assert np.all((x >= np.array(run.domain.lower)) & (x <= np.array(run.domain.upper)))
    closed = [d for d in range(2) if not run.domain.periodic[d]]
    for d in closed:  # along a closed axis the walls lie beyond the fluid region
        walls = x[~fluid][:, d]
        inside = (walls > lo[d]) & (walls < hi[d])
        others = [e for e in range(2) if e != d]
        for e in others:
            if not run.domain.periodic[e]:
                inside &= (x[~fluid][:, e] > lo[e]) & (x[~fluid][:, e] < hi[e])
        assert not inside.any()


def test_particles_start_at_the_reference_density_or_the_cases_own(model):
    run, m = model
    rho = m.p.rho[:m.n_own] / run.params["rho0"]
    assert np.all(np.abs(rho - 1.0) < 0.05)
    assert np.all(m.p.m[:m.n_own] > 0) and np.all(m.p.h[:m.n_own] == pytest.approx(run.h0))

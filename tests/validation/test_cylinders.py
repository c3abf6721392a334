"""Stokes flow through a periodic square array of cylinders against Sangani & Acrivos (1982), Table 1.

K = F / (mu U) with U the superficial velocity and F the force per cylinder under the full pressure
(solver/cases/cylinders/__init__.py says why). Fast tests: the layout (solid fraction by particle count, no
fluid inside the cylinder, lattice spacing), the drag re-evaluated from a snapshot against the
solver's own momentum balance, and the wall drag against the body force at steady state on a
coarse cell. Slow tests (``@pytest.mark.slow``; the module also holds fast ones, so no module-wide
``pytestmark``): the targets at phi = 0.1 and 0.2, 50 across, and the convergence with resolution, as the case
declares them (``VALIDATION`` in solver/cases/cylinders/__init__.py, what `wcsph validate` judges).
"""
import math

import numpy as np
import pytest

from solver.cases import cylinders

from solver.cases.cylinders import drag as cylinders_drag
from solver.contract.config import resolve
from solver.contract.particles import FLUID
from solver.numerics.setup import build
from solver.validation.runner import judge_runs

TARGETS = {0.1: 24.83, 0.2: 51.53}  # Sangani & Acrivos (1982), Table 1


def layout_of(**overrides):
    run = resolve("cylinders", overrides)
    particles = run.case.layout(run.params, run.geometry(run.params["rho0"] * run.dx**2))
    length = run.params["length"]
    r = np.hypot(particles.x[:, 0] - 0.5 * length, particles.x[:, 1] - 0.5 * length)
    return run, particles, r, particles.kind == FLUID


# --- layout -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [30, 50, 70])
@pytest.mark.parametrize("phi", [0.05, 0.1, 0.2, 0.3, 0.4])
def test_solid_fraction_by_particle_count(n, phi):
    """1 - fluid count / n^2 is within half a shell of lattice points (points at one distance from
    the centre) of phi: the shells straddling these radii hold at most 16 points, so within 8 / n^2
    (0.0032 at 50 across). The case's estimate is the particle count."""
    run, particles, _, fluid = layout_of(solid_fraction=phi, resolution=n)
    counted = 1.0 - fluid.sum() / n**2
    assert abs(counted - phi) <= 8.0 / n**2 + 1e-12, counted
    assert run.particles == len(particles)


@pytest.mark.parametrize("phi", [0.1, 0.2])
def test_target_layouts_hold_the_area_within_one_percent(phi):
    _, _, _, fluid = layout_of(solid_fraction=phi)
    assert abs(1.0 - fluid.sum() / 50**2 - phi) <= 0.01 * phi


@pytest.mark.parametrize("layout", ["area", "radius", "rings"])
@pytest.mark.parametrize("phi", [0.1, 0.2, 0.5])
def test_no_fluid_inside_the_cylinder(layout, phi):
    """Every fluid particle lies outside every wall particle, both within dx/2 of r = a; the wall
    fills the cylinder to the wall depth (the kernel support) and no deeper than one more layer."""
    run, particles, r, fluid = layout_of(solid_fraction=phi, cylinder_layout=layout)
    a, dx = cylinders.radius(run.params), run.dx
    assert r[~fluid].max() < r[fluid].min()
    assert a - 0.5 * dx < r[fluid].min() < a + 0.5 * dx
    assert a - 0.5 * dx - 1e-12 <= r[~fluid].max() < a + 0.5 * dx
    assert a - (run.wall_layers + 1) * dx <= r[~fluid].min() <= a - (run.wall_layers - 1) * dx


@pytest.mark.parametrize("phi", [0.1, 0.2])
def test_lattice_spacing(phi):
    """Fluid and wall particles sit on the cell-centred lattice of spacing dx, one per site, and
    they hold every site out to the deepest wall particle (no holes in the wall or the fluid)."""
    run, particles, r, fluid = layout_of(solid_fraction=phi)
    dx, n, length = run.dx, run.params["resolution"], run.params["length"]
    ij = particles.x / dx - 0.5
    assert np.allclose(ij, np.round(ij), atol=1e-9)
    assert len({tuple(s) for s in np.round(ij).astype(int)}) == len(particles)
    grid = (np.arange(n) + 0.5) * dx
    gx, gy = np.meshgrid(grid, grid)
    sites = np.hypot(gx - 0.5 * length, gy - 0.5 * length) >= r[~fluid].min()
    assert sites.sum() == len(particles)


def test_rings_are_spaced_by_dx():
    run, particles, r, fluid = layout_of(cylinder_layout="rings")
    dx, a = run.dx, cylinders.radius(run.params)
    wall = particles.x[~fluid]
    for k in range(run.wall_layers):
        ring = wall[np.abs(r[~fluid] - (a - (k + 0.5) * dx)) < 1e-9 * a]
        gaps = 2 * math.pi * (a - (k + 0.5) * dx) / len(ring)
        assert abs(gaps - dx) <= 0.1 * dx


def test_reference_only_where_tabulated():
    assert cylinders.reference_K(0.1) == 24.83 and cylinders.reference_K(0.2) == 51.53
    assert math.isnan(cylinders.reference_K(0.15))
    # the dilute-limit series and the table agree where the series holds
    assert abs(cylinders.dilute_series_K(0.05) / 15.56 - 1) < 0.001
    assert abs(cylinders.dilute_series_K(0.1) / 24.83 - 1) < 0.002


def test_default_reynolds_number_is_below_a_tenth():
    for phi in (0.01, 0.05, 0.1, 0.2, 0.4, 0.6):
        run = resolve("cylinders", {"solid_fraction": phi})
        u = cylinders.estimated_velocity(run.params)
        assert u * 2 * cylinders.radius(run.params) / run.params["nu"] < 0.05


# --- the drag ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", [{}, {"wall_pressure": "extrapolated"}, {"viscosity": "both"},
                                     {"wall_velocity": "prescribed"}, {"boundary": "repulsive"},
                                     {"variable_h": True}, {"cylinder_layout": "rings"},
                                     {"kernel": "wendland_c2", "h_over_dx": 1.414}],
                         ids=["default", "wall_pressure", "artificial", "prescribed", "repulsive",
                              "variable_h", "rings", "wendland"])
def test_wall_force_is_the_fluids_momentum_balance(variant):
    """The force on the wall particles re-evaluated from a snapshot equals minus the wall's share of
    the fluid's accelerations in the solver's own pair loop (fluid-fluid pairs cancel)."""
    run = resolve("cylinders", {"resolution": 24, "solid_fraction": 0.2, **variant})
    model = build(run)
    p, n = model.p, model.n_own
    fluid = p.kind[:n] == FLUID
    rng = np.random.default_rng(1)
    length, u0 = run.params["length"], 1e-4
    x, y = p.x[:n, 0] / length, p.x[:n, 1] / length
    p.v[:n, 0] = np.where(fluid, u0 * (1 + 0.3 * np.sin(2 * np.pi * y)), 0.0)
    p.v[:n, 1] = np.where(fluid, u0 * 0.2 * np.cos(2 * np.pi * x), 0.0)
    p.rho[:n] *= 1.0 + 0.002 * rng.standard_normal(n)
    model.evaluate()
    acc = model.acc[:n][fluid]
    force_x, _ = run.case.body_force(run.params)
    from_loop = -(p.m[:n][fluid, None] * (acc - np.array([force_x, 0.0]))).sum(axis=0)
    snap = model.snapshot(0.0, 0)
    from_snapshot = cylinders_drag.wall_forces(snap, run).sum(axis=0)
    assert np.abs(from_snapshot - from_loop).max() <= 1e-10 * np.abs(from_loop).max(), \
        (from_snapshot, from_loop)


def test_wall_drag_balances_the_body_force_at_steady_state(run):
    """Coarse cell (30 across), run until the mean flow has relaxed: the drag from the wall
    particles equals the body force on the fluid, and K from either within 0.1 %."""
    r = run("cylinders", resolution=30, solid_fraction=0.2, t_end=0.3, output_interval=0.03)
    assert r.result.state == "succeeded", r.result.message
    last = r.profiles().isel(time=-1)
    assert abs(float(last.drag_wall / last.drag_body_force) - 1.0) < 1e-3
    fig = r.summary["figures"]
    assert abs(fig["K"] / fig["K_body_force"] - 1.0) < 1e-3
    assert fig["steadiness"] < 2e-3
    assert abs(last.mean_velocity - last.mean_fluid_velocity * (1 - last.solid_fraction_particles)) \
        < 1e-12
    assert {"cylinders_velocity.png", "cylinders_drag.png"} <= set(r.summary["files"])


# --- against Sangani & Acrivos ------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("phi", sorted(TARGETS))
def test_drag_within_two_percent_of_sangani_acrivos(run, phi):
    r = run("cylinders", solid_fraction=phi)
    assert r.result.state == "succeeded", r.result.message
    fig = r.summary["figures"]
    print(f"phi = {phi}: K = {fig['K']:.4g} (body force {fig['K_body_force']:.4g}), reference "
          f"{fig['reference_K']}, error {fig['relative_error']:+.2%}, steadiness "
          f"{fig['steadiness']:.1e}, Re_d {fig['reynolds_diameter']:.3g}, "
          f"density {r.summary['density_range']}")
    assert fig["reference_K"] == TARGETS[phi]
    # the declared checks (solver/cases/cylinders/__init__.py): K and K from the body force within 2 %,
    # steadiness <= 1e-3, Re_d <= 0.1, density within 0.98-1.02 rho0
    tag = f"phi{phi:g}".replace(".", "")
    for name in ("50", "50_body_force", "50_steady", "50_stokes", "50_density"):
        verdict = judge_runs("cylinders", f"{tag}_{name}", r.out)
        assert verdict.passed, (name, verdict)


@pytest.mark.slow
@pytest.mark.parametrize("phi", sorted(TARGETS))
def test_convergence_with_resolution(run, phi):
    """30, 50 and 70 across: reported; within 4 % at every one of them (measured -3.6 % at 30,
    phi = 0.1, from the lattice count of its area; +2.3 % at 70, phi = 0.2, where the count
    exceeds phi by 0.8 % and K carries a +1 % bias of the particle lattice; see the case docstring)."""
    errors, runs = {}, []
    for n in (30, 50, 70):
        runs.append(run("cylinders", solid_fraction=phi, resolution=n))
        fig = runs[-1].summary["figures"]
        errors[n] = (fig["relative_error"], fig["solid_fraction_particles"])
    print(f"phi = {phi}: " + ", ".join(f"{n} across: {e:+.2%} (phi by count {c:.4f})"
                                        for n, (e, c) in errors.items()))
    verdict = judge_runs("cylinders", f"phi{phi:g}".replace(".", "") + "_convergence", *(r.out for r in runs))
    assert verdict.passed, verdict

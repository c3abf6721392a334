"""The integrators (solver/numerics/integrator.py): the midpoint scheme evaluates the rates twice a step,
pec once (its predictor reuses the last midpoint's rates) under half the viscous bound, and
``integrator = auto`` takes pec wherever that costs fewer evaluations per unit of simulated time."""
import numpy as np
import pytest

from solver.contract.config import integrator_for, resolve
from solver.contract.errors import ParameterError
from solver.numerics.integrator import INTEGRATORS, LaggedMidpoint, Midpoint
from solver.numerics.physics.walls import relax_density
from solver.numerics.setup import build, wall_model
from solver.app.simulation import Simulation
from solver.contract.stability import VISCOUS_LIMIT


def simulation(case, steps, **overrides):
    r = resolve(case, {"max_steps": steps, **overrides})
    model = build(r)
    sim = Simulation(model, INTEGRATORS[r.params["integrator"]](model), r.params["t_end"],
                     r.params["output_interval"], steps)
    return r, sim


@pytest.mark.parametrize("case,overrides,expected", [
    ("cavity", {}, "pec"),               # the paper's Re = 1 at 40 x 40: the acoustic limit binds
    ("cavity", {"nu": 1e-8, "resolution": 50}, "pec"),  # Re = 100
    ("taylor_green", {}, "pec"),
    ("poiseuille", {}, "midpoint"),      # the viscous limit binds: both cost the same
    ("couette", {}, "midpoint"),
    ("cavity", {"nu": 1e-3, "viscosity": "artificial"}, "pec"),  # no viscous limit at all
])
def test_auto_takes_pec_unless_the_midpoints_viscous_limit_binds(case, overrides, expected):
    r = resolve(case, overrides)
    assert r.params["integrator"] == expected
    if r.params["viscosity"] != "artificial":
        acoustic = r.params["cfl"] * r.h0 / r.c0
        binds = VISCOUS_LIMIT["midpoint"] * r.h0 ** 2 / r.params["nu"] <= acoustic
        assert binds == (expected == "midpoint")


def cost_per_time(integrator, acoustic, viscous):
    """Evaluations per unit of simulated time, steps limited as solver/contract/stability.py says."""
    per_step = {"midpoint": 2, "pec": 1}[integrator]
    return per_step / min(acoustic, VISCOUS_LIMIT[integrator] * viscous)


@pytest.mark.parametrize("ratio", [0.01, 0.05, 0.1, 0.124, 0.125, 0.2, 1.0])
def test_auto_is_the_cheaper_scheme_per_unit_of_time(ratio):
    """With A / V = ratio (A = cfl h0/c0, V = h0^2/nu), auto takes pec where it is strictly the
    cheaper and the midpoint scheme where they cost the same; pec is never dearer."""
    h0, c0, cfl = 1e-3, 1.0, 0.25
    acoustic = cfl * h0 / c0
    nu = ratio * h0 * h0 / acoustic  # V = acoustic / ratio
    values = {"cfl": cfl, "viscosity": "laminar", "nu": nu, "boundary": "dynamic",
              "wall_velocity": "extrapolated", "wall_pressure": "continuity",
              "wall_density_floor": False, "wall_diffusion": False, "wall_relaxation": 1.0,
              "transport_velocity": False}
    mid = cost_per_time("midpoint", acoustic, h0 * h0 / nu)
    pec = cost_per_time("pec", acoustic, h0 * h0 / nu)
    assert pec <= mid * (1 + 1e-12)
    assert integrator_for(values, h0, c0) == ("pec" if pec < mid * (1 - 1e-9) else "midpoint")


def test_the_repulsive_boundary_keeps_the_midpoint_scheme_and_refuses_pec():
    assert resolve("cavity", {"boundary": "repulsive"}).params["integrator"] == "midpoint"
    with pytest.raises(ParameterError, match="'integrator'.*pec.*boundary = repulsive"):
        resolve("cavity", {"boundary": "repulsive", "integrator": "pec"})


def test_the_extrapolated_wall_pressure_runs_pec():
    assert resolve("cavity", {"wall_pressure": "extrapolated"}).params["integrator"] == "pec"


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_extrapolated_wall_density_is_set_by_the_evaluation_not_integrated(integrator):
    """With the extrapolated wall pressure a wall row's density is a function of the fluid around
    it: after a step it is what the step's last evaluation set, never a continuity integral
    (under pec, whose steps start from the last corrector's state, that integral drifted as the
    dynamic boundary's does and stopped the paper's cavity at t = 0.079 s)."""
    _, sim = simulation("cavity", 12, resolution=16, nu=1e-8, wall_pressure="extrapolated",
                        integrator=integrator)
    m = sim.model
    evaluate, seen = m.evaluate, []

    def recording(*args, **kwargs):
        out = evaluate(*args, **kwargs)
        seen.append(m.p.rho[:m.n_own][m.p.kind[:m.n_own] != 0].copy())
        return out

    m.evaluate = recording
    sim.run(lambda s: None)
    walls = m.p.kind[:m.n_own] != 0
    np.testing.assert_array_equal(m.p.rho[:m.n_own][walls], seen[-1])
    assert np.ptp(seen[-1]) > 0.0  # the walls do take the fluid's pressure


def test_pec_keeps_the_extrapolated_walls_in_the_papers_cavity():
    """The paper's cavity past t = 0.079 s, where pec stopped while it integrated the walls'
    density: fluid and walls stay within 0.98-1.02 rho0."""
    r, sim = simulation("cavity", 0, t_end=0.15, output_interval=0.15,
                        wall_pressure="extrapolated", integrator="pec")
    sim.run(lambda s: None)
    assert sim.time == pytest.approx(0.15)
    rho = sim.model.p.rho[:sim.model.n_own] / r.params["rho0"]
    assert 0.98 < rho.min() and rho.max() < 1.02


def test_under_pec_the_summation_density_is_the_midpoint_evaluations():
    """With summation density a fluid row's density is a function of the positions: under pec,
    whose steps start from the last corrector's state, it is after a step what the midpoint
    evaluation summed, never a continuity integral (which chained from step to step beside the
    evaluations' sums and stopped the paper's cavity at t = 0.042 s, a lid-corner particle at
    1.2 rho0)."""
    _, sim = simulation("cavity", 12, resolution=16, density="summation", integrator="pec")
    m = sim.model
    evaluate, seen = m.evaluate, []

    def recording(*args, **kwargs):
        out = evaluate(*args, **kwargs)
        seen.append(m.p.rho[:m.n_own][m.fluid].copy())
        return out

    m.evaluate = recording
    sim.run(lambda s: None)
    np.testing.assert_array_equal(m.p.rho[:m.n_own][m.fluid], seen[-1])
    assert np.ptp(seen[-1]) > 0.0


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_summation_density_runs_the_papers_cavity_with_either_integrator(integrator):
    """Past t = 0.042 s, where pec stopped while it integrated the summation density: the fluid
    stays within 0.98-1.02 rho0 (measured to t = 0.3 s: the vortex centre of the midpoint scheme
    and of pec agree to 0.0005)."""
    r, sim = simulation("cavity", 0, t_end=0.08, output_interval=0.08, density="summation",
                        integrator=integrator)
    sim.run(lambda s: None)
    assert sim.time == pytest.approx(0.08)
    rho = sim.model.p.rho[:sim.model.n_own][sim.model.fluid] / r.params["rho0"]
    assert 0.98 < rho.min() and rho.max() < 1.02


def test_the_transport_velocity_keeps_the_midpoint_scheme():
    assert resolve("cavity", {"transport_velocity": True}).params["integrator"] == "midpoint"


def test_an_explicit_integrator_is_kept():
    assert resolve("cavity", {"integrator": "pec"}).params["integrator"] == "pec"
    assert resolve("taylor_green", {"integrator": "midpoint"}).params["integrator"] == "midpoint"


@pytest.mark.parametrize("integrator,per_step", [("midpoint", 2), ("pec", 1)])
def test_evaluations_per_step(integrator, per_step):
    """pec evaluates once a step, plus once at the start of a fresh run (no last rates yet)."""
    _, sim = simulation("cavity", 30, resolution=12, integrator=integrator)
    sim.run(lambda s: None)
    first = 1 if integrator == "pec" else 0
    assert sim.phases()["phase_calls"]["forces"] == per_step * sim.step + first


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_the_step_keeps_within_the_integrators_viscous_bound(integrator):
    """In start-up Couette flow the viscous limit sets dt: pec's steps are half the midpoint's."""
    r, sim = simulation("couette", 5, integrator=integrator)
    sim.run(lambda s: None)
    bound = INTEGRATORS[integrator].VISCOUS_LIMIT * r.h0 ** 2 / r.params["nu"]
    assert sim.dt <= bound * (1 + 1e-12)
    assert sim.dt == pytest.approx(bound, rel=1e-12)  # binding: the acoustic limit is longer


def test_the_last_rates_travel_with_their_rows_through_a_rebuild():
    """pec's predictor reads the rates of the last midpoint: a rebuild (rows in a new cell order)
    must carry each particle's rates with it."""
    _, sim = simulation("cavity", 40, resolution=12, nu=1e-8, integrator="pec")
    sim.run(lambda s: None)
    m = sim.model
    n = m.n_own
    before = {int(i): (a.copy(), d) for i, a, d in zip(m.p.id[:n], m.acc[:n], m.drho[:n])}
    m.p.x[:n] = m.p.x[:n][::-1].copy()  # move every row: the new cell order differs
    order_before = m.p.id[:n].copy()
    m.rebuild()
    assert not np.array_equal(m.p.id[:n], order_before)
    for i, a, d in zip(m.p.id[:n], m.acc[:n], m.drho[:n]):
        np.testing.assert_array_equal(a, before[int(i)][0])
        assert d == before[int(i)][1]


def test_checkpoint_state_round_trips_the_limits():
    _, sim = simulation("cavity", 3, resolution=12, nu=1e-8, integrator="pec")
    sim.run(lambda s: None)
    state = sim.integrator.state()
    other = LaggedMidpoint(sim.model)
    other.restore(state)
    assert other.midpoint_limits == sim.integrator.midpoint_limits
    assert other.steps == sim.integrator.steps and isinstance(Midpoint(sim.model).state(), dict)


@pytest.mark.parametrize("treatment", ["none", "wall_diffusion", "wall_relaxation"])
def test_the_lid_corner_walls_drift_unless_a_treatment_holds_them(treatment):
    """Re = 100 at 20 x 20 to 8 l/U: with neither treatment continuity alone moves the dynamic
    walls' density, and the lid-corner particles' falls to 0.921 rho0 at 4 l/U and 0.912 at 8 (at
    50 x 50 it goes on falling, 0.874 at 4 l/U, 0.832 at 15, and at 100 x 100 the run stops at
    13 l/U). The density diffusion over fluid-wall pairs holds it near the fluid's (0.981 and
    0.972; at 50 x 50 0.955-0.966 from 4 to 15 l/U); so does the relaxation toward rho0 over
    l/U (0.977 and 0.961 here; at 50 x 50 0.946-0.956 from 2 to 15 l/U)."""
    lowest = {}

    def record(sim):
        m, n = sim.model, sim.model.n_own
        lowest[round(sim.time, 6)] = m.p.rho[:n][m.p.kind[:n] != 0].min() / 1000.0

    options = {"none": {"wall_relaxation": 0.0},
               "wall_diffusion": {"wall_diffusion": True, "wall_relaxation": 0.0},
               "wall_relaxation": {}}[treatment]  # the default
    _, sim = simulation("cavity", 10 ** 7, resolution=20, nu=1e-8, t_end=8.0, output_interval=4.0,
                        **options)
    sim.run(record)
    at_4, at_8 = lowest[4.0], lowest[8.0]
    print(f"{treatment}: lowest wall density {at_4:.4f} rho0 at 4 l/U, {at_8:.4f} at 8")
    if treatment == "none":
        assert at_4 < 0.94 and at_8 < at_4
    else:
        assert min(at_4, at_8) > 0.95


def test_the_wall_relaxation_pulls_wall_rows_toward_rho0_over_tau():
    """d rho_w/dt gains -(rho_w - rho0)/tau on wall rows only; tau = wall_relaxation L/U, so 2 l/U
    in the paper's cavity (L = 1 mm, U = 1 mm/s) is a rate of 0.5 /s."""
    def relax_rate(overrides):
        return wall_model(resolve("cavity", overrides)).relax_rate

    assert relax_rate({"wall_relaxation": 2.0}) == pytest.approx(0.5)
    assert relax_rate({}) == pytest.approx(1.0)  # the default: tau = l/U
    assert relax_rate({"wall_relaxation": 0.0}) == 0.0
    rho = np.array([1010.0, 990.0, 1020.0])
    drho = np.array([1.0, 2.0, 3.0])
    relax_density(rho, drho, np.array([0, 1, 1], dtype=np.int8), 3, 1000.0, 0.5)
    np.testing.assert_array_equal(drho, [1.0, 2.0 + 5.0, 3.0 - 10.0])


@pytest.mark.parametrize("floor", [True, False])
def test_wall_density_is_held_at_rho0_or_above_with_the_floor(floor):
    """The moving lid's corner particles go into tension; with ``wall_density_floor`` a wall row
    never drops below rho0."""
    r, sim = simulation("cavity", 400, resolution=20, nu=2.5e-9, wall_density_floor=floor)
    sim.run(lambda s: None)
    m = sim.model
    n = m.n_own
    walls = m.p.kind[:n] != 0
    lowest = m.p.rho[:n][walls].min() / r.params["rho0"]
    if floor:
        assert lowest >= 1.0
    else:
        assert lowest < 1.0 - 1e-3
    assert m.p.rho[:n][~walls].min() < r.params["rho0"]  # the fluid's own density is free

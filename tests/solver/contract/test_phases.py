"""The loop's time per phase (solver/contract/phases.py) in summary.json, and the rounding controls of the
specialised pair pass (solver/numerics/rounding.py). Timings are reported, never asserted: only their
bookkeeping is (every phase present, non-negative, adding up to the loop)."""
import math
from fractions import Fraction

from numba import njit

from solver.contract.config import resolve
from solver.numerics.integrator import Midpoint
from solver.contract.phases import PHASES, PhaseTimer
from solver.numerics.rounding import fused, rounded
from solver.numerics.setup import build
from solver.app.simulation import Simulation
from solver.io.summary import _phases


def run(steps, **overrides):
    r = resolve("cavity", {"resolution": 12, "max_steps": steps, **overrides})
    model = build(r)
    sim = Simulation(model, Midpoint(model), r.params["t_end"], r.params["output_interval"], steps)
    sim.run(lambda s: None)
    return sim


def test_phases_add_up_to_the_loop():
    """Every phase is reported; the phases (with 'other', the rest) add up to the loop time; the
    pair pass runs twice a step, the state check once, the output callback at each output time."""
    sim = run(20)
    report = sim.phases()
    seconds = report["phase_seconds"]
    assert set(seconds) == set(PHASES)
    assert all(v >= 0.0 for v in seconds.values())
    assert math.isclose(sum(seconds.values()), sim.wall_seconds, rel_tol=1e-9)
    calls = report["phase_calls"]
    assert calls["forces"] == 2 * sim.step and calls["state_check"] == sim.step
    assert calls["neighbour_lists"] >= 0 and report["force_evaluation_seconds"] > 0.0
    assert report["fixed_seconds_per_step"] is not None and report["loop_cpu_seconds"] >= 0.0


def test_summary_carries_the_phases():
    """summary.json gets 'phase_seconds' (and the derived figures) from the run's timer."""
    sim = run(4)
    summary = _phases(sim, sim.model.halo)
    assert set(summary["phase_seconds"]) == set(PHASES)
    assert {"phase_calls", "fixed_seconds_per_step", "rebuild_over_force_evaluation"} <= set(summary)


def test_timer_laps_chain():
    """lap adds the time since its argument and returns the next phase's start."""
    timer = PhaseTimer()
    t = timer.lap("forces", timer.lap("halo", 0.0))
    assert timer.calls["halo"] == 1 and timer.calls["forces"] == 1
    assert timer.seconds["halo"] > 0.0 and t > 0.0
    timer.reset()
    assert sum(timer.seconds.values()) == 0.0


@njit
def _fma(a, b, c):
    return fused(a, b, c)


@njit(fastmath={"contract"})
def _kept(a, b, c):
    return rounded(a * b) + c  # without rounded, contract may fuse this into one fma


def test_fused_is_one_rounding_and_rounded_keeps_the_product():
    """fused(a, b, c) is a b + c rounded once (exact rationals as the reference), rounded(x) is x:
    a case where one rounding and two differ."""
    a, b, c = 1.0 + 2.0 ** -30, 1.0 - 2.0 ** -30, -1.0
    exact = float(Fraction(a) * Fraction(b) + Fraction(c))
    assert _fma(a, b, c) == exact == -(2.0 ** -60)
    assert a * b + c == 0.0  # two roundings
    assert _kept(a, b, c) == 0.0
    assert _kept(1.0, 2.0, 3.0) == 5.0

"""Wall time per phase of the time loop: where a run's time went (summary.json ``phase_seconds``,
printed by `wcsph bench`).

A phase is timed where it is called, with one ``perf_counter`` per boundary and no per-pair
cost: ``t = timer.lap("forces", t)`` adds the time since ``t`` to that phase and returns now, so
consecutive phases share one clock read. Phases do not nest; what the loop spends outside them
(Python glue, the step's bookkeeping) is ``other`` (``Simulation`` fills it in from the loop time).
"""
from time import perf_counter

PHASES = (
    "neighbour_lists",  # cell sort and list builds (neighbours.Grid.lists)
    "rebuild",          # the rest of a rebuild: wrap, migration, cell order, halo selection
    "halo",             # halo refreshes between passes (periodic images or MPI exchange)
    "reductions",       # global min/max and the per-step agreement
    "summation",        # summation density pass
    "pressure",         # equation of state (and variable h)
    "wall_state",       # wall velocity/pressure (extrapolation or prescribed)
    "renormalisation",  # the matrix L and the renormalised density gradient
    "forces",           # the fused pair pass
    "transport",        # the transport-velocity pass [transport_velocity]
    "integrator",       # predictor, corrector, time-step limits
    "shifting",         # particle shifting after a step
    "state_check",      # NaN / escape / density band check
    "output",           # the callbacks: writers, checkpoints, progress
    "other",            # the rest of the loop
)

clock = perf_counter


class PhaseTimer:
    """Seconds and calls per phase (``PHASES``)."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.calls = dict.fromkeys(PHASES, 0)

    def lap(self, phase, since):
        """Add the time since ``since`` to ``phase``; returns now (the next phase's start)."""
        now = perf_counter()
        self.seconds[phase] += now - since
        self.calls[phase] += 1
        return now

    def add(self, phase, seconds):
        """Add ``seconds`` to ``phase`` as one call."""
        self.seconds[phase] += seconds
        self.calls[phase] += 1

    def report(self, loop_seconds, steps):
        """The summary's figures: seconds per phase (``other``: the loop minus the rest), calls,
        the time per step outside the pair passes (the loop minus the pair passes (the wall
        extrapolation is one), lists, rebuilds and output, per step: ``fixed_seconds_per_step``,
        the O(N) sweeps and the fixed cost together), one force evaluation (every pair pass of one
        evaluation of the rates: pre-pass, wall state, force pass) and one rebuild (lists and the
        rest) in units of it."""
        seconds = dict(self.seconds)
        seconds["other"] = max(0.0, loop_seconds - sum(v for k, v in seconds.items() if k != "other"))
        evaluation = ("summation", "renormalisation", "forces", "transport", "wall_state")
        passes = (*evaluation, "neighbour_lists", "rebuild", "output")
        fixed = loop_seconds - sum(seconds[k] for k in passes)
        # one evaluation of the rates: every pair pass it makes (the force pass is one per evaluation)
        calls = self.calls["forces"]
        forces = sum(seconds[k] for k in evaluation) / calls if calls else None
        rebuilds = self.calls["neighbour_lists"]
        rebuild = (seconds["neighbour_lists"] + seconds["rebuild"]) / rebuilds if rebuilds else None
        return {"phase_seconds": seconds, "phase_calls": dict(self.calls),
                "fixed_seconds_per_step": fixed / steps if steps else None,
                "force_evaluation_seconds": forces, "rebuild_seconds": rebuild,
                "rebuild_over_force_evaluation": rebuild / forces if rebuild and forces else None}

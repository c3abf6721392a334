"""Running a case end to end: parameters -> model -> simulation -> output files.

This is the entry the CLI (and, through it, the job service's launchers) uses. It owns the progress
file, the summary and the signal handling; numerics live in the model, files in solver/output.py.
"""
import json
import signal
import time as clock
from importlib.metadata import PackageNotFoundError, version as dist_version
from pathlib import Path

from solver.checks import Unstable
from solver.integrator import Midpoint
from solver.setup import RHO_BAND, build, resolve_auto

try:
    VERSION = dist_version("wcsph")
except PackageNotFoundError:  # running from a source tree
    VERSION = "0+unknown"


class RunResult:
    def __init__(self, state, summary, message=None, root=True):
        self.state, self.summary, self.message = state, summary, message
        self.root = root  # False on the MPI ranks other than 0, which write and print nothing


def run_case(case_name, params, out_dir, progress_bar=True):
    """Run ``case_name`` with resolved ``params`` into ``out_dir``; returns a RunResult.

    state is 'succeeded', 'interrupted' (SIGINT/SIGTERM: stopped cleanly, last snapshot kept) or
    'failed' (unstable: the message says where and when; the last good snapshot is kept).

    Under mpiexec with several ranks every rank runs this on its strip (solver/decomposition.py);
    rank 0 gathers the snapshots and alone writes the files and the progress. An exception on one
    rank ends every rank (MPI_Abort) with that rank's message.
    """
    from solver.decomposition import Strips, guarded, world_from_environment

    rank, size = world_from_environment()
    if size > 1:
        return guarded(_run_case, case_name, params, out_dir, progress_bar, rank, Strips.world)
    return _run_case(case_name, params, out_dir, progress_bar)


def _run_case(case_name, params, out_dir, progress_bar=True, rank=0, halo=None):
    from solver.decomposition import install_test_failure
    from solver.output import Outputs

    root = rank == 0
    out_dir = Path(out_dir)
    if root:
        out_dir.mkdir(parents=True, exist_ok=True)
    params = resolve_auto(case_name, params)
    model, case = build(case_name, params, halo)
    sim = simulation_for(model, params)
    install_test_failure(sim, rank)
    outputs = progress = None
    if root:
        outputs = Outputs(out_dir, case_name, params, VERSION, model.scheme.kernel, model.scheme.h0,
                          model.scheme.dx)
        progress = Progress(out_dir / "progress.json", params["t_end"], outputs, progress_bar)
    previous = {s: signal.signal(s, sim.request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    state, message = "succeeded", None
    recent = []  # the snapshots of the last FIGURE_WINDOW viscous times, for the summary's figures
    window = FIGURE_WINDOW * params["length"] ** 2 / params["nu"]

    def on_output(snap):
        if snap is None:  # another rank writes the files
            return
        recent.append(snap)
        while recent[0]["time"] < snap["time"] - window or recent[0]["time"] <= 0.0 < snap["time"]:
            recent.pop(0)
        outputs.snapshot(snap)

    try:
        sim.run(on_output, progress.update if root else None)
        if sim.stopped_by == "interrupted":
            state, message = "interrupted", f"stopped by a signal at t = {sim.time:.6g} s"
    except Unstable as exc:
        state, message = "failed", str(exc)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    summary = make_summary(sim, model, case_name, params, recent, state, message)
    if root:
        outputs.finish(summary)
        progress.finish(sim, state, message)
    return RunResult(state, summary, message, root)


FIGURE_WINDOW = 0.5  # viscous times l^2/nu over which the summary averages a steady flow's figures


def simulation_for(model, params):
    from solver.simulation import Simulation

    return Simulation(model, Midpoint(model), params["t_end"], params["output_interval"],
                      params["max_steps"], RHO_BAND)


def case_figures(case_name, snaps, params, scheme):
    """The case's headline figures for summary.json, from the last snapshot(s).

    Cavity: ``vortex_centre`` of the stream function averaged over the snapshots of the last
    FIGURE_WINDOW viscous times (``vortex_centre_window``: their first and last time), and
    ``vortex_centre_last`` of the last snapshot alone.
    """
    from solver import profiles

    snap = snaps[-1]
    if case_name == "cavity":
        mean = profiles.cavity_mean_vortex_centre(snaps, params, scheme.h0, scheme.kernel)
        last = profiles.cavity_vortex_centre(snap, params, scheme.h0, scheme.kernel)
        return {"vortex_centre": list(mean), "vortex_centre_last": list(last),
                "vortex_centre_window": [snaps[0]["time"], snap["time"]], "time": snap["time"]}
    return {"max_relative_error": profiles.poiseuille_error(snap, params, scheme.dx),
            "time": snap["time"]}


def make_summary(sim, model, case_name, params, snaps, state, message):
    """The summary (collective under MPI: counts and the density range are global)."""
    halo = model.halo
    particles = halo.sum(model.n_own)
    steps = sim.step
    wall = sim.wall_seconds
    summary = {
        "case": case_name, "state": state, "message": message, "version": VERSION,
        "steps": steps, "time": sim.time, "particles": particles,
        "fluid_particles": halo.sum(int(model.fluid.sum())),
        "wall_seconds": wall, "jit_seconds": sim.jit_seconds,
        "particle_steps_per_second": particles * steps / wall if wall > 0 else None,
        "density_range": [halo.min(sim.density_range[0]), halo.max(sim.density_range[1])],
        "sound_speed": params["sound_speed"], "parameters": params, "ranks": halo.size,
    }
    if hasattr(halo, "describe"):
        summary["decomposition"] = halo.describe()
    if snaps:
        summary["figures"] = case_figures(case_name, snaps, params, model.scheme)
    return summary


class Progress:
    """progress.json (for the job service) and a tqdm bar (for a person at a terminal)."""

    def __init__(self, path, t_end, outputs, show_bar):
        self.path, self.t_end, self.outputs = path, t_end, outputs
        self.bar = None
        if show_bar:
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, unit="s", unit_scale=False, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}]{postfix}")
        self.write({"step": 0, "time": 0.0, "t_end": t_end, "dt": 0.0, "wall_seconds": 0.0,
                    "eta_seconds": None, "state": "running", "message": None})

    def write(self, obj):
        self.outputs.write_json_atomic(self.path, obj)

    def update(self, sim):
        self.write({"step": sim.step, "time": sim.time, "t_end": self.t_end, "dt": sim.dt,
                    "wall_seconds": sim.wall_seconds, "eta_seconds": sim.eta(), "state": "running",
                    "message": None})
        if self.bar is not None:
            self.bar.n = min(sim.time, self.t_end)
            self.bar.set_postfix_str(f"step={sim.step} dt={sim.dt:.3g}s", refresh=False)
            self.bar.refresh()

    def finish(self, sim, state, message):
        if self.bar is not None:
            self.bar.close()
        self.write({"step": sim.step, "time": sim.time, "t_end": self.t_end, "dt": sim.dt,
                    "wall_seconds": sim.wall_seconds, "eta_seconds": 0.0, "state": state,
                    "message": message})

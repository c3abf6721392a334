"""summary.json's contents: what the run did, how fast, and the case's headline figures."""
import numpy as np

from solver.particles import FLUID


class DensityRange:
    """The fluid's density range over the output times, in rho0 (global under MPI at the end)."""

    def __init__(self, model):
        self.model, self.low, self.high = model, np.inf, -np.inf

    def update(self):
        m = self.model
        rho = m.p.rho[:m.n_own][m.p.kind[:m.n_own] == FLUID] / m.scheme.rho0
        if rho.size:
            self.low, self.high = min(self.low, float(rho.min())), max(self.high, float(rho.max()))


def _phases(sim, halo):
    """The loop's time per phase (solver/phases.py), of the slowest rank per phase under MPI."""
    report = sim.phases()
    report["phase_seconds"] = {k: halo.max(v) for k, v in report["phase_seconds"].items()}
    return report


def make_summary(sim, model, run, density, snaps, state, message, version):
    """The summary (collective under MPI: counts and the density range are global)."""
    halo = model.halo
    particles = halo.sum(model.n_own)
    steps, wall = sim.step, sim.wall_seconds
    summary = {
        "case": run.case_name, "case_source": run.case.source, "state": state, "message": message,
        "version": version, "stopped_by": sim.stopped_by,
        "steps": steps, "time": sim.time, "particles": particles,
        "fluid_particles": halo.sum(int(model.fluid.sum())),
        "wall_seconds": wall, "jit_seconds": sim.jit_seconds,
        "particle_steps_per_second": particles * steps / wall if wall > 0 else None,
        **_phases(sim, halo),
        "density_range": [halo.min(density.low), halo.max(density.high)],
        "sound_speed": run.c0, "parameters": dict(run.params), "ranks": halo.size,
        "derived": {"dx": run.dx, "h0": run.h0, "wall_layers": run.wall_layers,
                    "neighbour_radius": run.radius, "max_ranks": run.max_ranks},
    }
    if hasattr(halo, "describe"):
        summary["decomposition"] = halo.describe()
    if snaps:
        summary["figures"] = run.case.figures(snaps, run)
    return summary

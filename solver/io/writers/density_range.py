"""The fluid's density range over the output times, in rho0 (summary.json ``density_range``)."""
import numpy as np

from solver.contract.particles import FLUID
from solver.contract.schedules import TimeInterval
from solver.io.writers.base import Writer


class DensityRange(Writer):
    """A writer without a file: at every output time (as the snapshots), the owned fluid rows'
    extremes; global (collective) in the checkpoint and the summary."""

    name, at_end = "density range", True

    def __init__(self, model, output_interval, resumed=False):
        self.model, self.low, self.high = model, np.inf, -np.inf
        self.schedule, self.at_start = TimeInterval(output_interval), not resumed

    def write(self, sim=None):
        m = self.model
        rho = m.p.rho[:m.n_own][m.p.kind[:m.n_own] == FLUID] / m.scheme.rho0
        if rho.size:
            self.low, self.high = min(self.low, float(rho.min())), max(self.high, float(rho.max()))

    def restore(self, state):
        self.low, self.high = state["density_range"]
        self.schedule.count = state["output_count"]  # the snapshots' schedule, which it follows

    def checkpoint_state(self):
        halo = self.model.halo
        return {"density_range": [halo.min(self.low), halo.max(self.high)]}

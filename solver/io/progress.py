"""progress.json (for the job service) and a tqdm bar (for a person at a terminal)."""
from tqdm import tqdm

from solver.io.writers.atomic import write_json_atomic


class Progress:
    def __init__(self, path, t_end, show_bar):
        self.path, self.t_end = path, t_end
        self.bar = None
        if show_bar:
            self.bar = tqdm(total=t_end, unit="s", unit_scale=False, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}]{postfix}")
        self.write({"step": 0, "time": 0.0, "t_end": t_end, "dt": 0.0, "wall_seconds": 0.0,
                    "eta_seconds": None, "state": "running", "message": None})

    def write(self, obj):
        write_json_atomic(self.path, obj)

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

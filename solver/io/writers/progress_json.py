"""The writer of progress.json (for the job service) and of a tqdm bar (for a person at a terminal),
about every second of wall time and at the end (solver/io/progress.py); rank 0 only."""
from solver.io.progress import Progress
from solver.contract.schedules import WallTimeInterval
from solver.io.writers.base import Writer


class ProgressWriter(Writer):
    name, at_end = "progress", True

    def __init__(self, out_dir, sim, show_bar):
        self.sim, self.progress = sim, Progress(out_dir / "progress.json", sim.t_end, show_bar)
        self.schedule = WallTimeInterval(1.0)

    def write(self, sim):
        self.progress.update(sim)

    def finish(self, state, message, output_failed):
        try:  # after a failed write this may fail too: the run's state is said all the same
            self.progress.finish(self.sim, state, message)
        except OSError:
            if not output_failed:
                raise

"""When a callback runs (Oceananigans' schedules): every so much simulated time, every so many steps,
or every so many wall-clock seconds. A schedule is asked once per step, after the step, whether it is
due; a time schedule also tells the loop its next time, so the step is clipped to hit it exactly."""
import time as clock


class TimeInterval:
    """Due at t = k * interval, k = 1, 2, ... (the loop clips the step to land on them)."""

    def __init__(self, interval):
        self.interval = float(interval)
        self.count = 1

    def next_time(self):
        return self.count * self.interval

    def due(self, sim):
        if sim.time >= self.next_time() - sim.eps:
            self.count += 1
            return True
        return False


class IterationInterval:
    """Due every ``steps`` steps."""

    def __init__(self, steps=1):
        self.steps = int(steps)

    def next_time(self):
        return None

    def due(self, sim):
        return sim.step % self.steps == 0


class WallTimeInterval:
    """Due when ``seconds`` of wall-clock time have passed since it was last due."""

    def __init__(self, seconds):
        self.seconds = float(seconds)
        self.last = clock.perf_counter()

    def next_time(self):
        return None

    def due(self, sim):
        now = clock.perf_counter()
        if now - self.last >= self.seconds:
            self.last = now
            return True
        return False

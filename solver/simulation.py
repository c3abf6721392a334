"""The simulation: the time loop around a model (Oceananigans' split of model and simulation).

Stop conditions: t_end, max_steps, or a stop request (SIGINT/SIGTERM). Snapshots every
output_interval of simulated time (the step is clipped so output times are hit exactly), at t = 0
and at the end. The state check (NaN, escape through a wall, density band) runs after every step and
cannot be turned off; on failure the last good snapshot is already on disk.
"""
import time as clock

import numpy as np

from solver.checks import StateCheck, Unstable


class Simulation:
    def __init__(self, model, integrator, t_end, output_interval, max_steps=0, rho_band=(0.8, 1.2)):
        self.model = model
        self.integrator = integrator
        self.t_end = t_end
        self.output_interval = output_interval
        self.max_steps = max_steps
        self.check = StateCheck(model.domain, model.scheme.rho0, rho_band)
        self.time = 0.0
        self.step = 0
        self.dt = 0.0
        self.stop_requested = False
        self.stop_agreed = False  # the stop request as every rank saw it at the last state check
        self.stopped_by = None
        self.wall_seconds = 0.0
        self.jit_seconds = 0.0
        self.density_range = [np.inf, -np.inf]

    def request_stop(self, *_):
        self.stop_requested = True

    def warm_up(self):
        """Compile every numba function the loop uses, so the loop's timing excludes compilation."""
        start = clock.perf_counter()
        m = self.model
        m.evaluate(shift_sums=m.scheme.shifting > 0.0)
        if m.scheme.shifting > 0.0:
            m.apply_shift(0.0)
        self._check(0, 0.0)
        self.jit_seconds = clock.perf_counter() - start

    def run(self, on_output, on_progress=None, progress_every=1.0):
        """Run to the end; calls on_output(snapshot) at output times, on_progress(self) ~every second."""
        self.warm_up()
        on_output(self.model.snapshot(self.time, self.step))
        self._track_density()
        n_out = 1
        next_out = self.output_interval
        start = last_report = clock.perf_counter()
        eps = 1e-9 * self.t_end
        try:
            while self.time < self.t_end - eps:
                if self.stop_agreed:
                    self.stopped_by = "interrupted"
                    break
                if self.max_steps and self.step >= self.max_steps:
                    self.stopped_by = "max_steps"
                    break
                target = min(next_out, self.t_end)
                self.dt = self.integrator.step(target - self.time)
                self.step += 1
                self.time = target if abs(self.time + self.dt - target) <= eps else self.time + self.dt
                self._check(self.step, self.time)
                if self.time >= target - eps and target < self.t_end - eps:
                    self.wall_seconds = clock.perf_counter() - start
                    self._track_density()
                    on_output(self.model.snapshot(self.time, self.step))
                    n_out += 1
                    next_out = n_out * self.output_interval
                now = clock.perf_counter()
                if on_progress and now - last_report >= progress_every:
                    self.wall_seconds = now - start
                    on_progress(self)
                    last_report = now
        finally:
            self.wall_seconds = clock.perf_counter() - start
        self._track_density()
        on_output(self.model.snapshot(self.time, self.step))
        if on_progress:
            on_progress(self)

    def _check(self, step, time):
        """The state check, and the stop request, agreed by every rank (one reduction per step), so
        that all ranks stop at the same step, with the failing rank's message."""
        error = None
        try:
            self.check(self.model, step, time)
        except Unstable as exc:
            error = exc
        self.stop_agreed, error = self.model.halo.agree(self.stop_requested, error)
        if error is not None:
            raise error

    def _track_density(self):
        rho = self.model.p.rho[:self.model.n_own][self.model.fluid] / self.model.scheme.rho0
        if rho.size:
            self.density_range[0] = min(self.density_range[0], float(rho.min()))
            self.density_range[1] = max(self.density_range[1], float(rho.max()))

    def eta(self):
        """Seconds of wall time left, from the rate so far."""
        if self.time <= 0.0 or self.wall_seconds <= 0.0:
            return None
        by_time = self.wall_seconds * (self.t_end - self.time) / self.time
        if self.max_steps:
            by_steps = self.wall_seconds * (self.max_steps - self.step) / max(self.step, 1)
            return max(0.0, min(by_time, by_steps))
        return max(0.0, by_time)


__all__ = ["Simulation", "Unstable"]

"""Time integration: the symplectic midpoint predictor-corrector (Leimkuhler et al. 1996; as in
DualSPHysics, Crespo et al. 2015), second order, two evaluations of the rates per step
(``integrator = midpoint``):

    predictor:  x* = x + dt/2 v,   v* = v + dt/2 a(x, v, rho),   rho* = rho + dt/2 D(x, v, rho)
    corrector:  v' = v + dt a*,    x' = x + dt (v + v')/2,
                rho' = rho (2 - eps)/(2 + eps),  eps = -(D*/rho*) dt
with a*, D* the rates at the predicted state. Particle shifting (if on) uses sums gathered in the
second evaluation and is applied after the corrector, every SHIFT_EVERY steps with the time since
the last shift (a slow regularisation: this halves its cost at the same strength). Only fluid particles move; wall particles keep their
positions and evolve density only (held at or above rho0 with ``wall_density_floor``). The step
size comes from the rates at the start of the step
(Scheme.time_step), reduced over all ranks, and is clipped so output times are hit exactly.

``integrator = pec`` is the same step with one evaluation: the predictor reuses the rates of the
last step's midpoint (a*, D* of step n-1) instead of evaluating them at the start, as PySPH's
PECIntegrator does. The lagged rates are off by O(dt), so the predicted state is off by O(dt^2) and
the step stays second order. What it gives up is half the viscous stability bound (solver/contract/stability.py:
0.0625 h^2/nu instead of 0.125 h^2/nu). Where the midpoint's own viscous limit binds, pec takes
twice the steps for half the evaluations each and gains nothing; anywhere else it costs fewer
evaluations per unit of simulated time, which is where ``integrator = auto`` (solver/contract/config.py)
takes it.
"""
from functools import lru_cache

import numpy as np
from numba import njit

from solver.contract.phases import clock
from solver.contract.stability import VISCOUS_LIMIT


@lru_cache(maxsize=None)
def steps_for(walls_evolve, fluid_evolves):
    """(predict, correct) for one density rule, compiled (or loaded from numba's cache) on first
    use: whether wall rows (``WallModel.integrates_density``) and fluid rows
    (``Midpoint.fluid_evolves``) integrate density are closure constants, so the test per row goes.
    Plain arrays, not records: a record's typing at each call cost 5-8 us, twice a step, against a
    fixed cost of 130-500 us a step on the small cases."""

    @njit(cache=True, error_model="numpy")
    def predict(x, v, rho, acc, drho, fluid, n, half, x0, v0, rho0, wall_min):
        """Save the state at the start of the step in (x0, v0, rho0) and advance the first n rows
        half a step; a wall row's density is kept at or above ``wall_min``, and a row whose
        density the rule does not integrate is left to each evaluation."""
        for i in range(n):
            rho0[i] = rho[i]
            if (fluid[i] and fluid_evolves) or (not fluid[i] and walls_evolve):
                rho[i] += half * drho[i]
            if not fluid[i] and rho[i] < wall_min:
                rho[i] = wall_min
            for d in range(x.shape[1]):
                x0[i, d] = x[i, d]
                v0[i, d] = v[i, d]
                if fluid[i]:
                    x[i, d] += half * v[i, d]
                    v[i, d] += half * acc[i, d]

    @njit(cache=True, error_model="numpy")
    def correct(x, v, rho, acc, drho, fluid, n, dt, x0, v0, rho0, wall_min):
        """The full step from the start-of-step state, with the rates at the midpoint; a row whose
        density the rule does not integrate keeps the midpoint evaluation's."""
        for i in range(n):
            if (fluid[i] and fluid_evolves) or (not fluid[i] and walls_evolve):
                eps = -drho[i] / rho[i] * dt
                rho[i] = rho0[i] * (2.0 - eps) / (2.0 + eps)
            if not fluid[i] and rho[i] < wall_min:
                rho[i] = wall_min
            if fluid[i]:
                for d in range(x.shape[1]):
                    v_new = v0[i, d] + dt * acc[i, d]
                    x[i, d] = x0[i, d] + 0.5 * dt * (v0[i, d] + v_new)
                    v[i, d] = v_new

    return predict, correct


SHIFT_EVERY = 2  # steps between particle shifts; each shift uses the time since the last one


class Midpoint:
    """Two evaluations a step: at the start (the predictor's rates and the step size) and at the
    midpoint (the corrector's)."""

    VISCOUS_LIMIT = VISCOUS_LIMIT["midpoint"]  # C_nu of dt <= C_nu h^2/nu (solver/contract/stability.py)

    def __init__(self, model):
        self.model = model
        self.steps = 0
        self.since_shift = 0.0
        self.midpoint_limits = None  # (max |mu|, max |a|) of the last midpoint evaluation

    @property
    def fluid_evolves(self):
        """Fluid rows' density is integrated: always here, summation density included, where the
        step starts from the start evaluation's summation and the corrector's density estimates
        the end of the step (the next evaluation sets it again)."""
        return True

    def state(self):
        """What a checkpoint keeps of the integrator (solver/io/checkpoint.py)."""
        return {"steps": self.steps, "since_shift": self.since_shift}

    def restore(self, state):
        self.steps, self.since_shift = int(state["steps"]), float(state["since_shift"])

    def warm_up(self):
        """Compile the predictor and corrector (on no rows: the state is left as it is)."""
        m = self.model
        x0, v0, rho0 = np.empty((0, m.p.dim)), np.empty((0, m.p.dim)), np.empty(0)
        low, (predict, correct) = self._density_rule()
        predict(m.p.x, m.p.v, m.p.rho, m.acc, m.drho, m.fluid, 0, 0.0, x0, v0, rho0, low)
        correct(m.p.x, m.p.v, m.p.rho, m.acc, m.drho, m.fluid, 0, 0.0, x0, v0, rho0, low)

    def _density_rule(self):
        """The walls' least density and the (predict, correct) of this run's density rule."""
        walls = self.model.scheme.walls
        return (walls.density_min(self.model.scheme.rho0),
                steps_for(walls.integrates_density, self.fluid_evolves))

    def step(self, dt_max):
        """Advance one step of at most ``dt_max``; returns the dt taken."""
        self.model.maybe_rebuild()  # times itself
        return self._advance(self.model.evaluate(), dt_max)

    def next_step_limit(self):
        """This rank's limit on the next step, when it is known before the step starts (pec:
        from the last midpoint's rates), for the state check to reduce with its own values; None
        when the step must reduce its own."""
        return None

    def agreed_step_limit(self, value):
        """The least of every rank's ``next_step_limit``, as the state check agreed it."""

    def _step_size(self, limits, dt_max):
        """dt from (max |mu|, max |a|), the least over the ranks, at most ``dt_max``."""
        m = self.model
        t = clock()
        dt = min(self._local_limit(limits), dt_max)
        t = m.timer.lap("integrator", t)
        dt = m.halo.min(dt)
        m.timer.lap("reductions", t)
        return dt

    def _local_limit(self, limits):
        m = self.model
        h_min = m.h_min()
        if m.scheme.variable_h:  # otherwise h = h0 on every rank; the other limits reduce exactly
            t = clock()
            h_min = m.halo.min(h_min)
            m.timer.lap("reductions", t)
        return m.scheme.time_step(limits[0], limits[1], h_min, self.VISCOUS_LIMIT)

    def _advance(self, limits, dt_max, dt=None):
        """Predict with the rates in the model, evaluate at the midpoint, correct, shift; returns
        the dt taken. ``limits`` = (max |mu|, max |a|) of the rates the predictor uses; ``dt``, if
        given, the step already agreed by every rank."""
        m = self.model
        n, p, timer = m.n_own, m.p, m.timer
        if dt is None:
            dt = self._step_size(limits, dt_max)
        t = clock()
        if getattr(self, "_x0", None) is None or self._x0.shape[0] != n:
            self._x0, self._v0, self._rho0 = np.empty((n, p.dim)), np.empty((n, p.dim)), np.empty(n)
        low, (predict, correct) = self._density_rule()
        predict(p.x, p.v, p.rho, m.acc, m.drho, m.fluid, n, 0.5 * dt, self._x0, self._v0, self._rho0,
                low)
        transport = m.scheme.transport  # transport velocity: x moves with v~ = v + dt a^b / 2
        if transport is not None:
            transport.advect(p.x, m.fluid, n, 0.5 * dt, dt)
        self.steps += 1
        shifting = m.scheme.shifting > 0.0 and self.steps % SHIFT_EVERY == 0
        timer.lap("integrator", t)
        self.midpoint_limits = m.evaluate(shift_sums=shifting)
        t = clock()
        correct(p.x, p.v, p.rho, m.acc, m.drho, m.fluid, n, dt, self._x0, self._v0, self._rho0, low)
        if transport is not None:
            transport.advect(p.x, m.fluid, n, dt, dt)
        self.since_shift += dt
        timer.lap("integrator", t)
        if shifting:
            m.apply_shift(self.since_shift)  # times itself
            self.since_shift = 0.0
        return dt


class LaggedMidpoint(Midpoint):
    """``integrator = pec``: one evaluation a step, the predictor using the last step's midpoint
    rates (kept in the particles' ``acc`` and ``drho`` columns, which migrate, sort and checkpoint
    with the rows). The first step of a fresh run evaluates at the start as the midpoint does."""

    VISCOUS_LIMIT = VISCOUS_LIMIT["pec"]  # half the midpoint's (solver/contract/stability.py)

    def __init__(self, model):
        super().__init__(model)
        self._agreed = None          # the next step's limit agreed by the last state check

    def state(self):
        """Collective under MPI: the limits are this rank's maxima, and the step takes the least
        dt over the ranks, which is the dt of the largest |mu| and |a| (dt falls with both), so
        the checkpoint keeps the maxima over all ranks: a resume on any rank count steps alike."""
        limits = None
        if self.midpoint_limits is not None:
            limits = [self.model.halo.max(float(v)) for v in self.midpoint_limits]
        return {**super().state(), "midpoint_limits": limits}

    def restore(self, state):
        super().restore(state)
        limits = state.get("midpoint_limits")
        self.midpoint_limits = None if limits is None else tuple(limits)

    @property
    def fluid_evolves(self):
        """Not with summation density: pec's step starts from the last corrector's state, not
        from an evaluation, so integrating it chained the corrector's continuity densities step
        after step beside the evaluations' summation, and the state check stopped the paper's
        cavity at t = 0.042 s (a lid-corner particle at 1.2 rho0 in the chained density). The
        fluid keeps the midpoint evaluation's summation density instead."""
        return not self.model.scheme.summation

    def step(self, dt_max):
        m = self.model
        m.maybe_rebuild()  # reorders the rows, the lagged rates with them
        limits = self.midpoint_limits if self.midpoint_limits is not None else m.evaluate()
        dt, self._agreed = self._agreed, None
        # min over the ranks of min(limit, dt_max) is min(agreed limit, dt_max): the same bits
        return self._advance(limits, dt_max, None if dt is None else min(dt, dt_max))

    def next_step_limit(self):
        """Known at the end of a step, from its midpoint rates, except with variable h (whose
        limit takes the global least h: its own reduction) and before the first step."""
        if self.midpoint_limits is None or self.model.scheme.variable_h:
            return None
        return self._local_limit(self.midpoint_limits)

    def agreed_step_limit(self, value):
        self._agreed = value


INTEGRATORS = {"midpoint": Midpoint, "pec": LaggedMidpoint}

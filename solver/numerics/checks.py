"""The state checks that run after every step (always on): a run that goes unstable stops with the
step, the time and the particle, instead of writing garbage. :class:`StateCheckCallback` is the
simulation's first callback, every step (solver/app/simulation.py)."""
import numpy as np
from numba import njit

from solver.numerics.neighbours import max_displacement
from solver.contract.phases import clock

OK, NOT_FINITE, ESCAPED, DENSITY = 0, 1, 2, 3
REASONS = {NOT_FINITE: "non-finite position, velocity or density",
           ESCAPED: "fluid particle left the fluid region (through a wall)",
           DENSITY: "density outside the allowed band"}


class Unstable(RuntimeError):
    """The run went unstable; carries where and when."""

    def __init__(self, reason, step, time, particle_id, position, density):
        self.reason, self.step, self.time = reason, step, time
        self.particle_id, self.position, self.density = particle_id, position, density
        where = ", ".join(f"{c:.6g}" for c in position)
        super().__init__(f"unstable at step {step}, t = {time:.6g} s: {reason}; particle id "
                         f"{particle_id} at ({where}) m, density {density:.6g} kg/m^3")


@njit(cache=True)
def first_bad(x, v, rho, kind, n, lower, upper, check_axis, rho_low, rho_high):
    """(code, row) of the first bad owned particle, or (OK, -1)."""
    for i in range(n):
        ok = np.isfinite(rho[i])
        for d in range(x.shape[1]):
            ok = ok and np.isfinite(x[i, d]) and np.isfinite(v[i, d])
        if not ok:
            return NOT_FINITE, i
        if kind[i] == 0:
            for d in range(x.shape[1]):
                if check_axis[d] and (x[i, d] < lower[d] or x[i, d] > upper[d]):
                    return ESCAPED, i
        if rho[i] < rho_low or rho[i] > rho_high:
            return DENSITY, i
    return OK, -1


@njit(cache=True)
def first_bad_and_displacement(x, v, rho, kind, n, lower, upper, check_axis, rho_low, rho_high,
                               x_built):
    """``first_bad`` and, when every row is good, the largest distance a row moved since the
    lists were built (neighbours.max_displacement), in one compiled call per step."""
    code, row = first_bad(x, v, rho, kind, n, lower, upper, check_axis, rho_low, rho_high)
    if code != OK:
        return code, row, 0.0
    return code, row, max_displacement(x, x_built, n)


class StateCheck:
    """Checks the owned rows of a model against its domain and a density band."""

    def __init__(self, domain, rho0, band):
        # Along a periodic axis particles wrap around at rebuilds: only closed axes are checked.
        self.check_axis = np.array([not periodic for periodic in domain.periodic])
        self.lower = np.array(domain.fluid_lower, dtype=np.float64)
        self.upper = np.array(domain.fluid_upper, dtype=np.float64)
        self.rho_low, self.rho_high = band[0] * rho0, band[1] * rho0

    def __call__(self, model, step, time):
        """Raise Unstable at the first bad owned row; else return the largest displacement since
        the lists were built (the next step's rebuild test)."""
        p = model.p
        code, row, moved = first_bad_and_displacement(p.x, p.v, p.rho, p.kind, model.n_own,
                                                      self.lower, self.upper, self.check_axis,
                                                      self.rho_low, self.rho_high, model.x_built)
        if code != OK:
            raise Unstable(REASONS[code], step, time, int(p.id[row]), tuple(p.x[row]),
                           float(p.rho[row]))
        return moved


class StateCheckCallback:
    """The state check of every step, and the stop request, agreed by every rank (one reduction
    per step), so that all ranks stop at the same step, with the failing rank's message; the same
    reduction carries the largest displacement since the lists were built (the next step's
    rebuild test) and, where the integrator knows it already, the next step's size limit. It
    times itself (phases ``state_check`` and ``reductions``)."""

    def __init__(self, model, band):
        self.check = StateCheck(model.domain, model.scheme.rho0, band)

    def __call__(self, sim):
        model = sim.model
        error, timer, moved = None, model.timer, 0.0
        t = clock()
        try:
            moved = self.check(model, sim.step, sim.time)  # with the displacement
        except Unstable as exc:
            error = exc
        limit = sim.integrator.next_step_limit()  # the next dt, where already known (pec)
        t = timer.lap("state_check", t)
        sim.stop_agreed, error, moved, limit = model.halo.agree(sim.stop_requested, error, moved, limit)
        timer.lap("reductions", t)
        if error is not None:
            raise error
        model.agreed_displacement = moved  # the next step's rebuild test, for these positions
        sim.integrator.agreed_step_limit(limit)

"""The scheme: which terms run, in what order, and with which options (PySPH's idea of a scheme).

``Scheme.steps()`` is the ordered list of what one evaluation of the right-hand side runs (passes,
the force pass's pair terms, halo refreshes; solver/numerics/steps.py), ``Scheme.describe()`` prints it, and
``Scheme.bind()`` binds exactly those steps to a model's rows, so the description and what runs
cannot disagree. With every option on, an evaluation runs: the halo refresh of x, v, rho; the
summation density (density_passes.py) and its refresh; the smoothing length (paper eq. 6); the
Tait pressure (physics/eos.py); the wall state (wall_pass.py, physics/walls.py; the wall model's
rules are solver/contract/wall_model.py); the renormalisation pre-pass (prepass.py) and its refresh; one
fused force pass (rates.py) over the pair terms of solver/numerics/physics/; the walls' relaxation; the
transport-velocity pass (transport_pass.py). After the step (integrator.py): particle shifting,
with the first-order velocity (and optionally density) correction (Model.apply_shift).
The time-step limits (docs/method.md) are in ``time_step``.
"""
from dataclasses import dataclass

import numpy as np

from solver.numerics import prepass, rates, steps, wall_pass
from solver.numerics.density_passes import DensityConstants, DensityOptions, summation_density
from solver.numerics.kernels import SUPPORT
from solver.numerics.pair_loop import bound_call, full_lists, half_lists, rows_of
from solver.numerics.physics import density_diffusion, eos, walls
from solver.contract.particles import FLUID
from solver.contract.phases import clock
from solver.contract.stability import time_step as stable_step
from solver.contract.wall_model import WallModel
from solver.numerics.wall_pass import WallOptions

SKILLEN, DELTA_PLUS = 0, 1
SHIFTING_FORMS = {"skillen": SKILLEN, "delta_plus": DELTA_PLUS}
SHIFT_DENSITY_NONE, SHIFT_DENSITY_GRADIENT, SHIFT_DENSITY_ALE = 0, 1, 2
SHIFT_DENSITY = {"none": SHIFT_DENSITY_NONE, "gradient": SHIFT_DENSITY_GRADIENT,
                 "ale": SHIFT_DENSITY_ALE}


@dataclass
class BoundPasses:
    """A model's evaluation bound to its rows (Scheme.bind): ``steps``, the listed steps,
    ``calls``, one callable per step, ``call(shift_sums, out) -> out`` (out: (max |mu|, max |a|)),
    and ``laps``: whether the phase timer laps after each (the last step of its phase)."""
    steps: list
    calls: list
    laps: list


@dataclass
class Scheme:
    kernel: int
    norm: float
    dim: int
    dx: float
    h0: float
    h_max: float        # largest h any particle may take (sets the cell size)
    skin: float
    nu: float
    viscous_norm: float  # lattice normalisation of Morris' Laplacian (setup.laplacian_norm)
    rho0: float
    c0: float
    alpha: float
    laminar: bool
    artificial: bool
    summation: bool
    variable_h: bool
    walls: WallModel    # the wall parameters and their rules (solver/contract/wall_model.py)
    repulsive_d: float
    repulsive_r0: float
    body_force: tuple
    cfl: float
    shifting: float     # shifting coefficient (A for skillen, C for delta_plus); 0: off
    support: float = SUPPORT
    diffusion: int = density_diffusion.NONE  # density_diffusion.IDS[...]
    delta: float = 0.1                       # delta-SPH coefficient
    shifting_form: int = 0                   # SKILLEN | DELTA_PLUS
    shift_density: int = SHIFT_DENSITY_NONE  # density correction after a shift
    shift_speed: float = 0.0                 # reference speed U of the delta+ shift, m/s
    renormalised: bool = False               # renormalised continuity equation
    transport: object = None                 # transport_pass.Transport [transport_velocity]

    @property
    def shift_density_gradient(self):
        """The shift's density correction is the gradient one (its sums in the force pass)."""
        return self.shift_density == SHIFT_DENSITY_GRADIENT

    @property
    def needs_renormalisation(self):
        """The pre-pass of the matrix L (and Antuono's density gradient) runs."""
        return self.renormalised or self.diffusion == density_diffusion.ANTUONO

    @property
    def keeps_pair_factors(self):
        """The pre-pass keeps each pair's kernel factor for the force pass (prepass.renormalisation):
        where it runs over the same pairs as the force pass, i.e. without repulsive walls."""
        return self.needs_renormalisation and not self.walls.repulsive

    @property
    def radius(self):
        """Neighbour-list radius: the largest kernel support plus the skin."""
        return self.support * self.h_max + self.skin

    def steps(self):
        """The ordered steps of one evaluation (solver/numerics/steps.py)."""
        return steps.steps(self)

    def describe(self):
        """``steps()`` as text, one step a line with the force pass's terms below it."""
        return steps.describe(self.steps())

    def evaluate(self, model, shift_sums=False):
        """Run the bound steps; returns (max |mu_ab|, max |a|) for the step-size limits."""
        passes = model.passes
        if passes is None:
            passes = model.passes = self.bind(model)
        timer, out = model.timer, None
        t = clock()
        for step, call, lap in zip(passes.steps, passes.calls, passes.laps):
            out = call(shift_sums, out)
            if lap:
                t = timer.lap(step.phase, t)
        return out

    def bind(self, model):
        """The steps of ``steps()`` bound to the model's rows: made once per rebuild, which is when
        the rows' arrays change (between rebuilds they are updated in place)."""
        listed = self.steps()
        laps = [k + 1 == len(listed) or listed[k + 1].phase != step.phase
                for k, step in enumerate(listed)]
        return BoundPasses(listed, [self._bind_step(step, model) for step in listed], laps)

    def _bind_step(self, step, model):
        """The call of one listed step: ``call(shift_sums, out) -> out``."""
        if step.name == "forces":
            forces = self._pass(lambda: self._bind_forces(model, step.terms), with_shift=True)
            return lambda shift_sums, out: forces(shift_sums)
        if step.name == "transport":
            return lambda shift_sums, out: self.transport.evaluate(self, model, out)
        effect = self._effect(step, model)

        def call(shift_sums, out):
            effect()
            return out

        return call

    def _effect(self, step, model):
        """A step that only writes arrays, as a call without arguments."""
        p, n, halo = model.p, model.n_own, model.halo
        rows = rows_of(p, model.v_visc)
        if step.name == "halo":
            a, columns = model.arrays(), step.columns
            return lambda: halo.refresh(a, n, columns)
        if step.name == "summation":
            lists, consts, options = full_lists(model), self.density_constants(), self.density_options()
            return lambda: summation_density(rows, lists, consts, options)
        if step.name == "smoothing_length":
            def smoothing_length():
                p.h[:] = self.h0 * (self.rho0 / p.rho) ** (1.0 / self.dim)
            return smoothing_length
        if step.name == "pressure":
            return lambda: eos.pressure(p.rho, self.rho0, self.c0, p.p)
        if step.name == "wall_extrapolation":
            lists, consts = full_lists(model), self.density_constants()
            options = WallOptions(self.kernel, self.dim, self.walls.sets_density)
            return bound_call(wall_pass.extrapolation_pass(options), rows, lists, p.wall_v, consts)
        if step.name == "prescribed_velocity":
            return lambda: walls.prescribed_velocity(p.kind, p.v, p.wall_v, model.v_visc)
        if step.name == "wall_density":
            wall = np.flatnonzero(p.kind[:n] != FLUID)

            def wall_density():
                p.rho[wall] = eos.density_of(p.p[wall], self.rho0, self.c0)
            return wall_density
        if step.name == "renormalisation":
            return self._pass(lambda: self._bind_renormalisation(model))
        if step.name == "relaxation":
            rate = self.walls.relax_rate
            return lambda: walls.relax_density(p.rho, model.drho, p.kind, n, self.rho0, rate)
        raise ValueError(f"no binding for the step {step.name!r}")

    def _pass(self, bind, with_shift=False):
        """A pair pass's call, bound once; with a variable h bound at each call instead, after the
        smoothing-length step (its constant-h test with this h)."""
        if not self.variable_h:
            return bind()
        if with_shift:
            return lambda shift_sums: bind()(shift_sums)
        return lambda: bind()()

    def _bind_renormalisation(self, model):
        arrays = prepass.PrepassArrays(model.renorm_sums, model.renorm,
                                       np.empty(0) if model.pair_f is None else model.pair_f)
        options = prepass.options_for(self.kernel, self.walls.repulsive,
                                      self.diffusion == density_diffusion.ANTUONO, model.p.h,
                                      model.pair_f is not None)
        return prepass.bind_renormalisation(rows_of(model.p, model.v_visc), half_lists(model),
                                            arrays, self.density_constants(), options)

    def _bind_forces(self, model, terms):
        """rates.bind_forces with the options of the listed ``terms``."""
        on = {t.name for t in terms}
        # a listed term's ForceOptions field of its name is on; the pass's fixed parts have none
        switches = {name: name in on for name in rates.ForceOptions._fields
                    if rates.ForceOptions.__annotations__[name] is bool and name in steps.TERM_NAMES}
        options = rates.ForceOptions(
            self.kernel, diffusion=self.diffusion if "diffusion" in on else density_diffusion.NONE,
            shift_form=self.shifting_form, **switches)
        consts = rates.ForceConstants(
            self.norm, self.support, self.nu * self.viscous_norm, self.rho0, self.c0, self.alpha,
            self.repulsive_d, self.repulsive_r0, self.body_force[0], self.body_force[1],
            self.dx ** self.dim, self.delta * self.c0, self.dx)
        arrays = rates.force_arrays(model.acc, model.drho, model.shift_grad, model.renorm,
                                    model.pair_q, model.pair_f)
        return rates.bind_forces(rows_of(model.p, model.v_visc), half_lists(model), arrays, consts,
                                 options)

    def density_constants(self):
        return DensityConstants(self.norm, self.support)

    def density_options(self):
        return DensityOptions(self.kernel, self.dim, self.walls.repulsive)

    def time_step(self, max_mu, max_acc, h_min, viscous_limit=0.125):
        """dt = min(C_cfl h/(c0 + max mu), 0.25 sqrt(h/max|a|), C_nu h^2/nu) (docs/method.md), C_nu the
        integrator's viscous bound (0.125 for the midpoint scheme, solver/numerics/integrator.py): the rule of
        solver/contract/stability.py, which the job layer's estimate and the benchmarks share."""
        return stable_step(self.cfl, self.c0, h_min, self.nu if self.laminar else 0.0, max_mu, max_acc,
                           viscous_limit)

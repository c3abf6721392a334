"""The scheme: which terms run, in what order, and with which options (PySPH's idea of a scheme).

One evaluation of the right-hand side, on owned rows, in this order:
  1. halo refresh of x, v, rho                              (halo.py / parallel/strips.py)
  2. summation density, then halo refresh of rho            [density = summation]   rates.py
  3. smoothing length h_a = h0 (rho0/rho_a)^(1/d)           [variable_h]            (paper eq. 6)
  4. pressure from the Tait EOS, every row                                           physics/eos.py
  5. wall velocity for the viscous term (and wall pressure), halo refresh            physics/walls.py
  6. renormalisation matrix L and renormalised density gradient (keeping each pair's kernel
     factor for step 7), then halo refresh of them
     [continuity_form = renormalised or density_diffusion = antuono]     prepass.py,
     physics/renormalisation.py, physics/density_diffusion.py
  7. continuity + density diffusion + pressure + viscosity + repulsion + body force, one fused
     pass (and, in the step's second evaluation when a shift is due, the shifting sums)  rates.py
The terms of the pair pass, each in its own unit of solver/physics/:
  continuity.py (paper eq. 8, or its renormalised form: Randles & Libersky 1996's corrected
  divergence), density_diffusion.py (delta-SPH: Molteni & Colagrossi 2009 or
  Antuono et al. 2010, over fluid-fluid pairs as Fourtakas et al. 2019 and fluid-dynamic-wall
  pairs with wall_diffusion), momentum.py (eqs. 9-10),
  viscosity.py (Monaghan 1992 artificial, Morris 1997 laminar), walls.py (repulsive force),
  shifting.py (the sums of the Skillen et al. 2013 or delta+ (Sun et al. 2017) shift).
After the step (integrator.py): particle shifting, with the first-order velocity (and optionally
density) correction (Model.apply_shift).
The time-step limits (method.md) are in ``time_step``.
"""
from dataclasses import dataclass

import numpy as np

from solver import prepass, rates
from solver.kernels import SUPPORT
from solver.physics import density_diffusion, eos, walls
from solver.particles import FLUID
from solver.phases import clock
from solver.stability import time_step as stable_step


SKILLEN, DELTA_PLUS = 0, 1
SHIFTING_FORMS = {"skillen": SKILLEN, "delta_plus": DELTA_PLUS}
SHIFT_DENSITY_NONE, SHIFT_DENSITY_GRADIENT, SHIFT_DENSITY_ALE = 0, 1, 2
SHIFT_DENSITY = {"none": SHIFT_DENSITY_NONE, "gradient": SHIFT_DENSITY_GRADIENT,
                 "ale": SHIFT_DENSITY_ALE}


@dataclass
class BoundPasses:
    """A model's pair passes bound to its rows (Scheme.bind): ``renormalisation()`` (None when the
    scheme has no pre-pass) and ``forces(with_shift)``."""
    renormalisation: object
    forces: object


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
    extrapolated_velocity: bool
    extrapolated_pressure: bool
    repulsive: bool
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
    wall_density_floor: bool = False         # wall rows' density held at or above rho0
    wall_diffusion: bool = False             # density diffusion over fluid-wall pairs too
    wall_relax_rate: float = 0.0             # 1/tau of the walls' relaxation to rho0; 0: off

    @property
    def wall_density_min(self):
        """The least density a wall row may take: rho0 with ``wall_density_floor`` (DualSPHysics'
        rule for its dynamic boundary particles, "to prevent absorption of fluid particles by
        boundaries": a wall in tension pulls fluid onto itself), else none."""
        return self.rho0 if self.wall_density_floor else -np.inf

    @property
    def diffuses_walls(self):
        """The density diffusion runs over fluid-wall pairs too, on both rows (``wall_diffusion``):
        where the walls' density is integrated (the dynamic boundary) and diffusion is on.
        Continuity alone moves a dynamic wall particle's density, and nothing brings it back:
        where the flow keeps passing it (the cavity's lid corners) it drifts for as long as the
        run lasts (0.83 rho0 by 15 l/U at Re = 100, 50 x 50; unstable at 13 l/U at 100 x 100).
        The pair's flux, antisymmetric as between fluid rows, pulls it toward its fluid
        neighbours' density (0.95-1.04 rho0 from 4 l/U to 15 l/U on the same run). Off by
        default: walls whose density follows the fluid's no longer hold the fluid's mean density
        at rho0 (solver/params.py, physics/density_diffusion.py)."""
        return (self.wall_diffusion and self.diffusion != density_diffusion.NONE
                and self.dynamic_walls)

    @property
    def relaxes_walls(self):
        """The dynamic walls' density relaxes toward rho0 (``wall_relaxation``, walls.py):
        where it is integrated and a relaxation time is set."""
        return self.wall_relax_rate > 0.0 and self.dynamic_walls

    @property
    def dynamic_walls(self):
        """The walls are the dynamic boundary: rows with a density that continuity integrates
        (neither repulsive nor set by each evaluation from the fluid)."""
        return self.walls_evolve and not self.repulsive

    @property
    def extrapolates_walls(self):
        """Each evaluation sets the wall rows' viscous velocity (and pressure) from the fluid."""
        return not self.repulsive and (self.extrapolated_velocity or self.extrapolated_pressure)

    @property
    def walls_evolve(self):
        """Wall rows' density is integrated in time (the dynamic boundary's continuity); with the
        extrapolated wall pressure each evaluation sets it from the fluid instead, and the
        integrator leaves it alone. (Integrating it too, as the step once did, kept a density that
        nothing read but the state check and the output: under pec, whose steps start from the
        last corrector's state rather than an evaluation, it drifted as the dynamic boundary's does
        and stopped the paper's cavity at t = 0.079 s, a side-wall particle by the lid at 1.2 rho0.)"""
        return self.repulsive or not self.extrapolated_pressure

    @property
    def needs_renormalisation(self):
        """The pre-pass of the matrix L (and Antuono's density gradient) runs."""
        return self.renormalised or self.diffusion == density_diffusion.ANTUONO

    @property
    def keeps_pair_factors(self):
        """The pre-pass keeps each pair's kernel factor for the force pass (prepass.renormalisation):
        where it runs over the same pairs as the force pass, i.e. without repulsive walls."""
        return self.needs_renormalisation and not self.repulsive

    @property
    def radius(self):
        """Neighbour-list radius: the largest kernel support plus the skin."""
        return self.support * self.h_max + self.skin

    def evaluate(self, model, shift_sums=False):
        a, n, p = model.arrays(), model.n_own, model.p
        halo, timer = model.halo, model.timer
        t = clock()
        halo.refresh(a, n, ("x", "v", "rho"))
        t = timer.lap("halo", t)
        if self.summation:
            rates.summation_density(p.x, p.m, p.h, p.kind, model.nbr_start, model.nbr, n, self.kernel,
                                    self.norm, self.dim, self.support, self.repulsive, p.rho)
            t = timer.lap("summation", t)
            halo.refresh(a, n, ("rho",))
            t = timer.lap("halo", t)
        if self.variable_h:
            p.h[:] = self.h0 * (self.rho0 / p.rho) ** (1.0 / self.dim)
        eos.pressure(p.rho, self.rho0, self.c0, p.p)
        t = timer.lap("pressure", t)
        passes = model.passes
        if passes is None or self.variable_h:  # variable h: the constant-h test with this h
            passes = model.passes = self.bind(model)
        pending = self._wall_state(model)  # times itself; the halo columns it changed
        t = clock()
        if self.needs_renormalisation:
            if "rho" in pending:  # the pre-pass reads the halo's (extrapolated wall) density
                halo.refresh(a, n, pending)
                pending = ()
                t = timer.lap("halo", t)
            passes.renormalisation()
            t = timer.lap("renormalisation", t)
            # one exchange for L and the wall velocity: the pre-pass does not read the latter
            halo.refresh(a, n, (*pending, "renorm"))
            t = timer.lap("halo", t)
        elif pending:
            halo.refresh(a, n, pending)
            t = timer.lap("halo", t)
        out = passes.forces(shift_sums)
        if self.relaxes_walls:
            walls.relax_density(p.rho, model.drho, p.kind, n, self.rho0, self.wall_relax_rate)
        t = timer.lap("forces", t)
        if self.transport is not None:  # transport velocity: its own pair pass (transport_pass.py)
            out = self.transport.evaluate(self, model, out)
            timer.lap("transport", t)
        return out

    def bind(self, model):
        """The pair passes bound to the model's rows and this scheme's options (rates.bind_forces):
        made once per rebuild, which is when the rows' arrays change (between rebuilds they are
        updated in place), instead of forty arguments and two cache lookups per evaluation."""
        p, n = model.p, model.n_own
        renormalisation = None
        if self.needs_renormalisation:
            renormalisation = prepass.bind_renormalisation(
                p.x, p.rho, p.m, p.h, p.kind, model.order, model.hstart, model.hnbr, n, self.kernel,
                self.norm, self.support, self.repulsive, self.diffusion == density_diffusion.ANTUONO,
                model.renorm_sums, model.renorm, model.pair_f)
        forces = rates.bind_forces(
            p.x, p.v, model.v_visc, p.rho, p.p, p.m, p.h, p.kind, model.order, model.hstart,
            model.hnbr, n,
            self.kernel, self.norm, self.dim, self.support, self.nu * self.viscous_norm, self.rho0,
            self.c0, self.alpha,
            self.laminar, self.artificial, self.repulsive, self.repulsive_d, self.repulsive_r0,
            self.body_force[0], self.body_force[1], model.acc, model.drho,
            self.dx ** self.dim, model.shift_grad,
            self.diffusion, self.delta * self.c0, model.renorm, self.shifting_form, self.dx,
            self.shift_density == SHIFT_DENSITY_GRADIENT, self.renormalised, model.pair_q,
            model.pair_f, self.diffuses_walls)
        return BoundPasses(renormalisation, forces)

    def _wall_state(self, model):
        """Viscous-term velocity of every row (and the extrapolated wall pressure, if chosen);
        returns the names of the columns whose halo rows are now stale (the caller refreshes
        them, with the next exchange that can carry them)."""
        n, p = model.n_own, model.p
        t = clock()
        extrapolate = self.extrapolates_walls
        if extrapolate:
            walls.extrapolate(p.x, p.v, p.p, p.kind, p.wall_v, model.nbr_start, model.nbr, n,
                              self.kernel, p.h, self.norm, self.dim, self.support,
                              self.extrapolated_pressure, model.v_visc, p.p)
        if not (extrapolate and self.extrapolated_velocity):
            walls.prescribed_velocity(p.kind, p.v, p.wall_v, model.v_visc)
        names = ()
        if extrapolate:
            names = ("v_visc",)
            if self.extrapolated_pressure:
                wall = np.flatnonzero(p.kind[:n] != FLUID)
                p.rho[wall] = eos.density_of(p.p[wall], self.rho0, self.c0)
                names += ("p", "rho")
        model.timer.lap("wall_state", t)
        return names

    def time_step(self, max_mu, max_acc, h_min, viscous_limit=0.125):
        """dt = min(C_cfl h/(c0 + max mu), 0.25 sqrt(h/max|a|), C_nu h^2/nu) (method.md), C_nu the
        integrator's viscous bound (0.125 for the midpoint scheme, solver/integrator.py): the rule of
        solver/stability.py, which the job layer's estimate and the benchmarks share."""
        return stable_step(self.cfl, self.c0, h_min, self.nu if self.laminar else 0.0, max_mu, max_acc,
                           viscous_limit)

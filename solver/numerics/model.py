"""The model: the particle state and its physics (Oceananigans' split: the time loop is elsewhere).

``Model.evaluate`` runs the scheme (solver/numerics/scheme.py) on the current state and leaves the rates in
``acc`` and ``drho``. Rows 0..n_own-1 are owned; rows after them are halo copies (periodic images, or
other ranks' particles) refreshed from their owners before each pass that reads them.
"""
from dataclasses import fields

import numpy as np

from solver.numerics import prepass, rates
from solver.numerics.density_passes import shift_density_change
from solver.numerics.halo import ALL_FIELDS, PeriodicImages
from solver.numerics.neighbours import Grid, max_displacement
from solver.numerics.pair_loop import half_lists, rows_of
from solver.contract.phases import PhaseTimer, clock
from solver.contract.particles import FLUID, Particles
from solver.numerics.physics import shifting
from solver.numerics.scheme import (DELTA_PLUS, SHIFT_DENSITY_ALE, SHIFT_DENSITY_GRADIENT,
                           SHIFT_DENSITY_NONE, Scheme)


MAX_SHIFT = 0.1  # largest shift per step, in dx


class Model:
    def __init__(self, particles, domain, scheme: Scheme, halo):
        self.scheme = scheme
        self.domain = domain
        self.halo = halo
        self.n_own = len(particles)
        self.p = particles
        del particles  # the first rebuild frees the layout's rows as it sorts them (peak memory)
        self.timer = PhaseTimer()  # seconds per phase of the loop (solver/contract/phases.py)
        self.grid = Grid(np.array(domain.lower) - scheme.radius, np.array(domain.upper) + scheme.radius,
                         scheme.radius)
        self.rebuild()

    # --- neighbour structure -------------------------------------------------------------------
    def rebuild(self):
        """Wrap periodic positions, migrate to the owners, store owned rows in cell order, refresh
        the halo, relist."""
        t = clock()
        n, single = self.n_own, isinstance(self.halo, PeriodicImages)
        # no MPI strips (nothing migrates): wrap the current rows in place and take them in cell
        # order
        own = self.p if single else self.owned()
        self.p = None  # let the old rows go before the new ones are built (peak memory)
        self.acc = self.drho = self.shift_grad = self.v_visc = self.nbr = self.hnbr = None
        self.renorm_sums = self.renorm = self.pair_q = self.pair_f = None
        self._arrays = self.passes = None
        for d in range(self.domain.dim):  # wrap into the period [lower, upper) of a periodic axis
            L = self.domain.period(d)
            if L is not None:
                lo = self.domain.fluid_lower[d]
                xs = own.x[:n, d]
                xs[xs < lo] += L
                xs[xs >= lo + L] -= L
        if single:  # the images are chosen from the sorted positions, then every row is copied
            # once: the owned rows in cell order and, as placeholders, the images (the refresh
            # below writes them)
            order = self.grid.cell_order(own.x[:n], own.id[:n])
            n_halo = self.halo.select(own.x[order], self.scheme.radius)
            self.p = own.take(np.concatenate([order, np.full(n_halo, order[0] if n else 0)]))
            del own  # the old rows go now, not after the lists are built (peak memory)
        else:
            own = self.halo.migrate(own)
            self.n_own = len(own)
            own = own.take(self.grid.cell_order(own.x, own.id))
            # the selected rows' values go with the selection (one round of messages)
            rows = {f.name: getattr(own, f.name) for f in fields(own)}
            n_halo = self.halo.select(own.x, self.scheme.radius, rows)
            self.p = Particles.concat([own, own.take(np.zeros(n_halo, dtype=np.int64))])
        self.v_visc = np.zeros_like(self.p.x)
        self._arrays = None  # arrays() of the new rows, made on first use
        self.halo.refresh(self.arrays(), self.n_own, ALL_FIELDS)
        t_lists = clock()
        (self.nbr_start, self.nbr), (self.order, self.hstart, self.hnbr) = self.grid.lists(
            self.p.x, self.p.id, self.p.kind, self.n_own, self.scheme.radius, self.scheme.summation)
        t_rest = clock()
        self.timer.add("neighbour_lists", t_rest - t_lists)
        self.x_built = self.p.x[:self.n_own].copy()
        self.agreed_displacement = None
        # rates of every row (the particles' own columns, so that the last step's rates move with
        # the rows): pair loops add to halo rows too; only owned rows are used
        self.acc, self.drho = self.p.acc, self.p.drho
        self.pair_q = np.empty((len(self.p), rates.PACKED))  # the pair pass's packed rows
        # each half-list pair's kernel factor, from the pre-pass to the force pass
        self.pair_f = np.empty(len(self.hnbr)) if self.scheme.keeps_pair_factors else None
        rows = len(self.p) if self.scheme.shifting > 0.0 else 0
        self.shift_grad = np.zeros((rows, shifting.COLUMNS))
        rows = len(self.p) if self.scheme.needs_renormalisation else 0
        self.renorm_sums = np.zeros((rows, prepass.RENORM))
        self.renorm = np.zeros((rows, prepass.RENORM))  # L and <grad rho>^L of every row
        self.fluid = self.p.kind[:self.n_own] == FLUID
        self._arrays = None  # arrays() again, now with the pre-pass's columns (renorm)
        self.passes = None   # the scheme's pair passes, bound to these rows at the next evaluation
        self._h_min = None
        self.timer.add("rebuild", (t_lists - t) + (clock() - t_rest))

    def h_min(self):
        """The least h of the owned rows (inf without any); h changes only at rebuilds unless it is
        variable, so it is found once per rebuild otherwise."""
        if self._h_min is None or self.scheme.variable_h:
            n = self.n_own
            self._h_min = float(self.p.h[:n].min()) if n else np.inf
        return self._h_min

    def max_displacement(self):
        return max_displacement(self.p.x, self.x_built, self.n_own)

    def maybe_rebuild(self):
        """Rebuild when any particle may have moved by half the skin (a global decision). The
        largest displacement agreed at the last state check (``agreed_displacement``, for these very
        positions) saves a reduction per step; without one it is reduced here."""
        moved = self.agreed_displacement
        if moved is None:
            t = clock()
            moved = self.halo.max(self.max_displacement())
            self.timer.lap("reductions", t)
        self.agreed_displacement = None
        if moved > 0.5 * self.scheme.skin:
            self.rebuild()
            return True
        return False

    # --- views ---------------------------------------------------------------------------------
    def owned(self):
        return self.p.take(np.arange(self.n_own))

    def arrays(self):
        """The per-row arrays by name (what the halo refreshes); one dict per rebuild, since the
        step updates the arrays in place (a new dict per pass showed in the fixed cost per step)."""
        if self._arrays is None:
            self._arrays = {f.name: getattr(self.p, f.name) for f in fields(self.p)}
            self._arrays["v_visc"] = self.v_visc
            self._arrays["renorm"] = self.renorm
        return self._arrays

    def evaluate(self, shift_sums=False):
        """Rates at the current state; returns (max |mu_ab|, max |a|) for the step-size limits.
        With ``shift_sums`` the particle-shifting sums are accumulated too (see apply_shift)."""
        return self.scheme.evaluate(self, shift_sums)

    def apply_shift(self, dt):
        """Particle shifting (physics/shifting.py) of fluid rows, in the scheme's form (Skillen or
        delta+), from the sums that the last ``evaluate(shift_sums=True)`` accumulated; the
        velocity corrected to first order and, with ``shift_density``, the density too."""
        sch, n, p = self.scheme, self.n_own, self.p
        t = clock()
        gradient = sch.shift_density == SHIFT_DENSITY_GRADIENT
        if sch.shifting_form == DELTA_PLUS and sch.shift_density != SHIFT_DENSITY_ALE:
            shifting.shift_delta_plus(self.shift_grad, p.h, p.kind, n, sch.shifting, sch.shift_speed,
                                      dt, MAX_SHIFT * sch.dx, gradient, p.x, p.v, p.rho)
            self.timer.lap("shifting", t)
            return
        dr = np.zeros((len(p), p.dim))
        dv = np.empty((n, p.dim))
        drho = np.zeros(len(p))
        if sch.shifting_form == DELTA_PLUS:
            shifting.displacements_delta_plus(self.shift_grad, p.h, p.kind, n, sch.shifting,
                                              sch.shift_speed, dt, MAX_SHIFT * sch.dx, gradient,
                                              dr, dv, drho)
        else:
            shifting.displacements(self.shift_grad, p.v, p.h, p.kind, n, sch.shifting, dt,
                                   MAX_SHIFT * sch.dx, dr, dv)
            if gradient:
                shifting.density_correction(self.shift_grad, n, dr, drho)
        if sch.shift_density == SHIFT_DENSITY_ALE:
            # the pair pass needs the halo's current positions, densities and displacements
            self.halo.refresh(self.arrays(), n, ("x", "rho"))
            self.halo.refresh({"shift_dr": dr}, n, ("shift_dr",))
            shift_density_change(rows_of(p, self.v_visc), half_lists(self), dr,
                                 sch.density_constants(), sch.density_options(), drho)
            drho[:n][~self.fluid] = 0.0
        p.x[:n] += dr[:n]
        p.v[:n] += dv
        if sch.shift_density != SHIFT_DENSITY_NONE:
            p.rho[:n] += drho[:n]
        self.timer.lap("shifting", t)

    def checkpoint_arrays(self):
        """Every particle field and the positions at the last list build, rows sorted by id, on
        rank 0 (None elsewhere): what solver/io/checkpoint.py saves."""
        own = self.owned()
        built = self.owned()
        built.x = self.x_built.copy()
        if self.halo.size > 1:
            own, built = self.halo.gather(own), self.halo.gather(built)
            if own is None:
                return None
        own = own.take(np.argsort(own.id, kind="stable"))
        built = built.take(np.argsort(built.id, kind="stable"))
        arrays = {f.name: getattr(own, f.name) for f in fields(own)}
        arrays["x_built"] = built.x
        return arrays

    def restore_positions(self, ids, x):
        """Set the owned rows' positions to ``x`` of the particles ``ids`` (sorted), keeping the
        lists built from the positions the model was made with (a resumed run)."""
        own = self.p.id[:self.n_own]
        self.p.x[:self.n_own] = x[np.searchsorted(ids, own)]
        self.agreed_displacement = None

    def snapshot(self, time, step):
        """The particles of every rank as a snapshot dict on rank 0, rows sorted by id (None on
        the other ranks): a gather of every row, for tests and tools. The run's outputs use
        ``solver.io.snapshots.of_model``, which hands rank 0 the rows in bounded pieces instead."""
        if self.halo.size == 1:  # one copy of the owned rows, straight into id order
            own = self.p.take(np.argsort(self.p.id[:self.n_own], kind="stable"))
        else:
            own = self.halo.gather(self.owned())
            if own is None:
                return None
            own = own.take(np.argsort(own.id, kind="stable"))
        return {"time": time, "step": step, "id": own.id, "kind": own.kind, "position": own.x,
                "velocity": own.v, "density": own.rho, "pressure": own.p, "mass": own.m, "h": own.h}

"""A Taylor-Green-like vortex array in a doubly periodic square (a test case: both axes periodic).

Fluid only, no walls, in the period [0, l) x [0, l), initially at density rho0 with
    u = -U cos(2 pi x / l) sin(2 pi y / l),   v = U sin(2 pi x / l) cos(2 pi y / l).
It follows the protocol of solver/cases/base.py, so ``solver.contract.config.resolve`` takes it as any case.

Run as a module it is the MPI test's runner (tests/solver/parallel/test_mpi_periodic.py), from the repository
root, under ``mpiexec -n N`` or not:

    python -m tests.support.periodic_case OUT.npz [--strips] [--borders=F1,F2,...] [KEY=VALUE ...]

It resolves the case for the rank count, builds the model (MPI strips on several ranks, or with
``--strips`` on one; PeriodicImages otherwise; ``--borders``: the strips start with these interior
borders, fractions of the period, instead of balanced ones), runs it with its integrator to ``max_steps``
and rank 0 writes the last snapshot (rows sorted by id) and the decomposition to OUT.npz.
"""
import importlib
import json
import sys

import numpy as np

from solver.cases.base import Case
from solver.contract.config import resolve
from solver.contract.domain import Domain
from solver.numerics.integrator import INTEGRATORS
from solver.parallel.strips import Strips, guarded, world_from_environment
from solver.contract.params import Param
from solver.contract.particles import FLUID, Particles, grid_points
from solver.numerics.setup import build
from solver.app.simulation import Simulation

NAME = "periodic_vortex"
PARAMS = (
    Param("velocity", float, 0.1, "m/s", "vortex velocity scale U", 0.0, None, True),
)
DEFAULTS = {"t_end": 1.0, "output_interval": 1.0, "resolution": 20, "nu": 1e-6, "length": 1e-3}


def scales(params):
    return params["velocity"], params["length"], 0.0


def domain(params, geom):
    l = params["length"]
    return Domain(lower=(0.0, 0.0), upper=(l, l), fluid_lower=(0.0, 0.0), fluid_upper=(l, l),
                  periodic=(True, True))


def layout(params, geom):
    n, l, u = params["resolution"], params["length"], params["velocity"]
    x = grid_points(n, n, geom.dx, 0.0, 0.0)
    p = Particles.lattice(x, np.full(len(x), FLUID), np.zeros_like(x), geom.rho0, geom.mass, geom.h0)
    k = 2.0 * np.pi / l
    p.v[:, 0] = -u * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])
    p.v[:, 1] = u * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])
    return p


def estimate(params, geom):
    return params["resolution"] ** 2


def the_case():
    """This module as a Case (imported by its name: run as a script it is also ``__main__``)."""
    name = "tests.support.periodic_case"
    return Case(importlib.import_module(name), name)


def _value(text):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main(argv):
    out, rest = argv[0], argv[1:]
    flags = [a for a in rest if a.startswith("--")]
    force_strips = "--strips" in flags
    for flag in flags:
        if flag.startswith("--borders="):
            Strips.initial_borders = [float(f) for f in flag.removeprefix("--borders=").split(",")]
    overrides = dict(a.split("=", 1) for a in rest if not a.startswith("--"))
    overrides = {k: _value(v) for k, v in overrides.items()}
    rank, size = world_from_environment()
    run = resolve(the_case(), overrides, ranks=size)
    model = build(run, Strips.world if size > 1 or force_strips else None)
    sim = Simulation(model, INTEGRATORS[run.params["integrator"]](model), run.params["t_end"], run.params["output_interval"],
                     run.params["max_steps"])
    sim.run()
    snap = model.snapshot(sim.time, sim.step)
    halo = model.halo
    decomposition = halo.describe() if hasattr(halo, "describe") else {"ranks": 1}
    if rank == 0:
        np.savez(out, **{k: np.asarray(v) for k, v in snap.items()},
                 decomposition=json.dumps(decomposition), max_ranks=run.max_ranks)
    return 0


if __name__ == "__main__":
    if world_from_environment()[1] > 1:
        sys.exit(guarded(main, sys.argv[1:]))
    sys.exit(main(sys.argv[1:]))

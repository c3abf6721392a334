"""The solver's command line with test faults injected: ``python -m tests.support.fault_injection run
CASE [ARGS...]`` (from the repository root, under ``mpiexec`` or not) is ``wcsph run CASE [ARGS...]``
(``wcsph.main``) after these environment variables, read at start-up, have patched the solver:

* ``WCSPH_TEST_BORDERS="f1,f2,..."``: the MPI strips start with these interior borders (fractions of
  the x extent, rounded to bins) instead of balanced ones (``Strips.initial_borders``).
* ``WCSPH_TEST_FAIL_RANK=R`` (with ``WCSPH_TEST_FAIL_STEP=S``, default 3, and
  ``WCSPH_TEST_FAIL_MODE`` = raise | unstable | kill, default raise): rank R fails after its step S
  (each integrator's ``step`` wrapped): ``raise`` raises a RuntimeError, ``unstable`` sets the owned densities
  to NaN (the state check then fails the run cleanly), ``kill`` sends itself SIGKILL.

The solver itself knows nothing of these hooks.
"""
import os
import signal
import sys

import numpy as np

from solver.numerics.integrator import INTEGRATORS
from solver.parallel.strips import Strips, world_from_environment
from wcsph import main as wcsph_main


def install_borders(environ=os.environ):
    fractions = environ.get("WCSPH_TEST_BORDERS")
    if fractions:
        Strips.initial_borders = [float(f) for f in fractions.split(",")]


def install_failure(environ=os.environ):
    """Wrap every integrator's step so that this rank fails after step WCSPH_TEST_FAIL_STEP."""
    target = environ.get("WCSPH_TEST_FAIL_RANK")
    rank, _ = world_from_environment()
    if target is None or int(target) != rank:
        return
    at = int(environ.get("WCSPH_TEST_FAIL_STEP", "3"))
    mode = environ.get("WCSPH_TEST_FAIL_MODE", "raise")
    if mode not in ("raise", "unstable", "kill"):
        raise SystemExit(f"fault_injection: unknown WCSPH_TEST_FAIL_MODE {mode!r}")

    def failing(inner):
        def step(self, dt_max):
            dt = inner(self, dt_max)
            if self.steps >= at:  # self.steps counts the steps taken, this one included
                if mode == "kill":
                    os.kill(os.getpid(), signal.SIGKILL)
                elif mode == "unstable":
                    self.model.p.rho[:self.model.n_own] = np.nan
                else:
                    raise RuntimeError(f"test failure injected on rank {rank} after step {self.steps}")
            return dt
        return step

    for integrator in INTEGRATORS.values():
        integrator.step = failing(integrator.step)


def main(argv=None):
    install_borders()
    install_failure()
    return wcsph_main(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())

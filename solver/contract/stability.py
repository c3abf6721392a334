"""The time-step rule and the viscous stability bound C_nu of each integrator, without numba, so that
the scheme, the job layer's cost estimate and the benchmarks share one rule.

dt = min(C_cfl h/(c0 + max mu), 0.25 sqrt(h/max|a|), C_nu h^2/nu) (Morris et al. 1997; Monaghan
1992): the acoustic limit (with the artificial viscosity's largest mu), the force limit and the
viscous limit, the last only where the laminar term runs.

C_nu (solver/numerics/integrator.py derives them): midpoint: the amplification 1 + lambda + lambda^2/2 of
v' = -k v, lambda = -k dt, is stable for lambda >= -2; Morris et al. (1997)'s C_nu = 0.125 keeps
within it. pec: the lagged predictor's recurrence 2 z^2 - (2 + 3 lambda) z + lambda = 0 is stable
for lambda >= -1 only, half the range, so half the bound.
"""
import numpy as np

VISCOUS_LIMIT = {"midpoint": 0.125, "pec": 0.0625}


def time_step(cfl, c0, h, nu=0.0, max_mu=0.0, max_acc=0.0, viscous_limit=VISCOUS_LIMIT["midpoint"]):
    """The largest stable step, s: ``nu`` 0 where no laminar term runs, ``max_acc`` 0 leaves out
    the force limit (an estimate made before the run has forces)."""
    dt = cfl * h / (c0 + max_mu)
    if max_acc > 0.0:
        dt = min(dt, 0.25 * np.sqrt(h / max_acc))
    if nu > 0.0:
        dt = min(dt, viscous_limit * h * h / nu)
    return dt


def run_time_step(params, h, c0, integrator=None):
    """The step of a run before it starts (its acoustic and viscous limits) from its parameters:
    the job layer's estimate and the benchmarks' (``integrator``: default the run's own)."""
    laminar = params["viscosity"] in ("laminar", "both")
    limit = VISCOUS_LIMIT[integrator or params["integrator"]]
    return time_step(params["cfl"], c0, h, params["nu"] if laminar else 0.0, viscous_limit=limit)

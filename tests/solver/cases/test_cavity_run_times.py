"""The cavity's t_end = 'auto' rule and its steadiness figure (solver/cases/cavity/__init__.py,
solver/cases/cavity/steadiness.py), and how 'auto' goes through the gate (solver.contract.config.resolve),
which the CLI and the job layer share."""
import math

import numpy as np
import pytest

from solver.cases.cavity import steadiness as cavity_steadiness
from solver.contract.config import resolve
from solver.contract.errors import ParameterError
from solver.contract.particles import FLUID, WALL


@pytest.mark.parametrize("nu, t_end, interval", [
    (1e-6, 2.0, 0.1),                     # Re = 1: two viscous times (the paper's 2 s)
    (1e-4, 2e-2, 1e-3),                   # Re = 0.01: two viscous times, 20 snapshots
    (1e-8, 15.0, 0.1),                    # Re = 100: 1.5 sqrt(Re) l/U
    (2.5e-9, 30.0, 0.1),                  # Re = 400
    (1e-9, 1.5 * math.sqrt(1000.0), 0.1), # Re = 1000
    (1e-6 / 1.5, 2.0, 0.1),               # Re = 1.5: at least 2 l/U
])
def test_t_end_follows_re(nu, t_end, interval):
    run = resolve("cavity", {"nu": nu})
    assert run.params["t_end"] == pytest.approx(t_end, rel=1e-12)
    assert run.params["output_interval"] == pytest.approx(interval, rel=1e-12)


def test_t_end_scales_with_the_crossing_time():
    """Twice the lid speed at the same Re (nu doubled): half the run, half the interval."""
    run = resolve("cavity", {"nu": 2e-8, "lid_velocity": 2e-3})
    assert run.params["t_end"] == pytest.approx(7.5, rel=1e-12)
    assert run.params["output_interval"] == pytest.approx(0.05, rel=1e-12)


def test_auto_and_numbers_are_checked_together():
    """A number for t_end beside the automatic interval, and the other way round, are checked once
    derived; a case without a rule refuses 'auto' with a ParameterError naming t_end."""
    assert resolve("cavity", {"t_end": 0.3}).params["output_interval"] == pytest.approx(0.1)
    with pytest.raises(ParameterError, match="output_interval.*at most t_end = 0.05"):
        resolve("cavity", {"t_end": 0.05})
    with pytest.raises(ParameterError, match="'t_end'.*no rule"):
        resolve("poiseuille", {"t_end": "auto"})


def snap(time, speed):
    """Four fluid particles of mass 2 at ``speed`` along x and a wall particle at 10x that."""
    v = np.zeros((5, 2))
    v[:4, 0] = speed
    v[4, 0] = 10 * speed
    return {"time": time, "kind": np.array([FLUID] * 4 + [WALL]), "velocity": v,
            "mass": np.full(5, 2.0)}


def test_kinetic_energy_change_over_the_last_crossing():
    """E = sum_fluid m v^2 / 2 (walls left out): 4 at speed 1, 4.41 at 1.05; the change is taken
    against the snapshot nearest t_last - l/U."""
    snaps = [snap(0.0, 0.5), snap(1.0, 1.0), snap(1.5, 2.0), snap(2.0, 1.05)]
    assert cavity_steadiness.kinetic_energy(snaps[1]) == 4.0
    change, interval = cavity_steadiness.steadiness(snaps, [s["time"] for s in snaps], 1.0)
    assert change == pytest.approx((4.41 - 4.0) / 4.41, rel=1e-12) and interval == 1.0
    one = cavity_steadiness.steadiness(snaps[:1], [0.0], 1.0)
    assert all(math.isnan(x) for x in one)


def test_lid_at_rest_runs_two_viscous_times():
    """U = 0 (Re = 0, fluid at rest): t_end = 2 l^2/nu, no division by the lid speed anywhere."""
    run = resolve("cavity", {"lid_velocity": 0.0, "sound_speed": 0.05})
    assert run.params["t_end"] == pytest.approx(2.0)
    assert run.params["output_interval"] == pytest.approx(0.1)
    assert run.case.summary_window(run.params) == pytest.approx(1.05)

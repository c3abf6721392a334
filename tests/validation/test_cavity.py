"""Lid-driven cavity at Re = 1 against the primary vortex centre of Schreiber & Keller (1983) and
the paper's SPH (0.50, 0.765)."""
import json

import h5py
import numpy as np
import pytest

from solver.validation.runner import judge_runs

pytestmark = pytest.mark.slow


def kinetic_energy(out, t):
    with h5py.File(out / "particles.h5") as f:
        snaps = f["snapshots"]
        times = {name: snaps[name].attrs["time"] for name in snaps}
        name = min(times, key=lambda k: abs(times[k] - t))
        g = snaps[name]
        fluid = g["kind"][:] == 0
        v = g["velocity"][:][fluid]
        return 0.5 * float((g["mass"][:][fluid] * (v * v).sum(axis=1)).sum()), times[name]


def test_paper_set_up_finds_the_vortex_centre(run):
    r = run("cavity")
    assert r.result.state == "succeeded", r.result.message  # no particle left the cavity
    x, y = r.summary["figures"]["vortex_centre"]
    print(f"vortex centre 40x40: ({x:.4f}, {y:.4f})")
    # the declared checks (solver/cases/cavity.py): within 0.01 of (0.50, 0.765); 0.97-1.03 rho0
    for name in ("re1_40", "re1_40_density"):
        verdict = judge_runs("cavity", name, r.out)
        assert verdict.passed, (name, verdict)
    t_end = r.summary["time"]
    e_end, _ = kinetic_energy(r.out, t_end)
    e_before, _ = kinetic_energy(r.out, t_end - 1.0)  # one viscous time l^2/nu earlier
    change = abs(e_end - e_before) / e_end
    print(f"kinetic energy change over the last viscous time: {change:.3%}")
    # What the README states: the kinetic energy changes by 1-3 % over the last viscous time
    # (measured 1.3 % to 3.2 % with the shifting variants tried; the particles keep reordering under
    # shifting, while the Stokes flow itself settles within about 0.3 s).
    assert change < 0.05


@pytest.mark.parametrize("variant", [{"boundary": "repulsive"}, {"wall_velocity": "prescribed"}],
                         ids=["repulsive", "prescribed"])
def test_other_walls_keep_the_fluid_inside(run, variant):
    r = run("cavity", t_end=1.0, **variant)
    assert r.result.state == "succeeded", r.result.message
    print(f"{variant}: vortex centre {r.summary['figures']['vortex_centre']}")

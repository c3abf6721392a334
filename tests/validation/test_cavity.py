"""Lid-driven cavity at Re = 1 against the primary vortex centre of Schreiber & Keller (1983) and
the paper's SPH (0.50, 0.765)."""
import h5py
import numpy as np
import pytest
import xarray as xr

from solver.validation.runner import judge_runs

pytestmark = pytest.mark.slow


def test_paper_set_up_finds_the_vortex_centre(run):
    """The Re = 1 target at 40 x 40: the centre of every snapshot after t = 1 s within 0.01 of
    (0.50, 0.765), not only the average (measured: within 0.0036 / 0.0050), density within
    0.97-1.03 rho0 (0.990-1.009), no particle pairs (nearest neighbour at least 0.84 dx; the old
    Skillen A = 1000 default paired half the particles below 0.5 dx), and steady: the kinetic energy
    changes by 0.25 % over the last l/U (1.3-3.2 % with the old default; bound 1 %)."""
    r = run("cavity")
    assert r.result.state == "succeeded", r.result.message  # no particle left the cavity
    x, y = r.summary["figures"]["vortex_centre"]
    print(f"vortex centre 40x40: ({x:.4f}, {y:.4f})")
    # the declared checks (solver/cases/cavity/checks.py): the mean centre and that of every snapshot
    # after t = 1 s within 0.01 of (0.50, 0.765); 0.97-1.03 rho0
    for name in ("re1_40", "re1_40_every", "re1_40_density"):
        verdict = judge_runs("cavity", name, r.out)
        assert verdict.passed, (name, verdict)
    with xr.open_dataset(r.out / "profiles.nc", engine="h5netcdf") as p:
        assert (p.time.values > 1.0 + 1e-9).sum() == 10
    change = r.summary["figures"]["kinetic_energy_change"]
    print(f"kinetic energy change over the last l/U: {change:.3%}")
    assert change < 0.01
    assert nearest_neighbour(r.out, 40).min() > 0.7


def nearest_neighbour(out, n):
    """Each fluid particle's nearest-neighbour distance / dx in the last snapshot."""
    with h5py.File(out / "particles.h5") as f:
        snaps = f["snapshots"]
        g = snaps[sorted(snaps)[-1]]
        x = g["position"][:][g["kind"][:] == 0]
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d2, np.inf)
    return np.sqrt(d2.min(axis=1)) * n / 1e-3


@pytest.mark.parametrize("variant", [{"boundary": "repulsive"}, {"wall_velocity": "prescribed"}],
                         ids=["repulsive", "prescribed"])
def test_other_walls_keep_the_fluid_inside(run, variant):
    r = run("cavity", t_end=1.0, **variant)
    assert r.result.state == "succeeded", r.result.message
    print(f"{variant}: vortex centre {r.summary['figures']['vortex_centre']}")

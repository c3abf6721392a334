"""End to end with the real solver: a small Poiseuille job through the service, its fields.nc
against the exact transient solution, and one of its plots."""
import subprocess
import time
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from fake_runs import TEST_RANKS, wait_for
from jobs.launchers.local import default_mpiexec, default_solver_command
from solver.cases.poiseuille import exact_u
from solver.contract.config import resolve

pytestmark = [pytest.mark.slow, pytest.mark.mpi, pytest.mark.timeout(300)]

SMALL = {"resolution": 10, "periodic_particles": 8, "t_end": 0.05, "output_interval": 0.01}


@pytest.fixture(scope="module")
def real_solver(tmp_path_factory):
    """`wcsph run` must work here (it is this repository's solver); this run also fills numba's
    cache for the job below."""
    out = tmp_path_factory.mktemp("probe")
    argv = [default_mpiexec(), "-n", str(TEST_RANKS), default_solver_command(), "run", "poiseuille",
            "--out", str(out), *[f"--set={k}={v}" for k, v in SMALL.items()]]
    try:
        probe = subprocess.run(argv, capture_output=True, text=True, timeout=240)
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.fail(f"the solver CLI is not usable: {exc}")
    if probe.returncode != 0 or not (out / "fields.nc").exists():
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        pytest.fail(f"the solver CLI failed (exit {probe.returncode}): {last}")
    return default_solver_command()


def test_a_small_poiseuille_job_matches_the_exact_solution_and_has_plots(start_server, real_solver,
                                                                        tmp_path):
    server = start_server(WCSPH_SOLVER_COMMAND=real_solver)
    with server.client(timeout=60) as client:
        response = client.post("/jobs", json={"case": "poiseuille", "parameters": SMALL,
                                              "ranks": 2})
        assert response.status_code == 202
        job_id = response.json()["id"]
        done = wait_for(lambda: (j := client.get(f"/jobs/{job_id}").json())["state"]
                        in ("succeeded", "failed") and j, timeout=240, interval=0.2)
        assert done["state"] == "succeeded", done["reason"] + client.get(f"/jobs/{job_id}/log").text
        assert done["progress"]["fraction"] == 1.0

        names = {f["name"] for f in client.get(f"/jobs/{job_id}/results").json()["files"]}
        assert {"particles.h5", "fields.nc", "profiles.nc"} <= names
        fields = client.get(f"/jobs/{job_id}/results/fields.nc", params={"vars": "u"})
        assert fields.status_code == 200
        plot = next(name for name in sorted(names) if name.endswith(".png"))
        png = client.get(f"/jobs/{job_id}/results/{plot}")
        assert png.status_code == 200 and png.content[:4] == b"\x89PNG"

    path = Path(tmp_path / "fields.nc")
    path.write_bytes(fields.content)
    p = resolve("poiseuille", SMALL).params
    v0 = p["body_force"] * p["length"] ** 2 / (8 * p["nu"])
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert list(ds.data_vars) == ["u"]
        t = float(ds.time[-1])
        assert t == pytest.approx(SMALL["t_end"])
        u = ds.u.sel(time=t).mean("x").values  # the flow is uniform along the periodic x
        error = np.abs(u - exact_u(ds.y.values, t, p["body_force"], p["nu"], p["length"])) / v0
    # On a 10-particle channel the grid rows next to the walls interpolate partly from wall
    # particles, so they get a looser bound than the interior.
    assert error.max() < 0.10, error
    assert error[1:-1].max() < 0.05, error


def test_cancelling_a_real_two_rank_job_leaves_no_rank_behind(start_server, real_solver):
    """A real `mpiexec -n 2` solver job (both ranks, mpiexec and its proxies) is gone within 5 s."""
    from fake_runs import processes_of
    from live_server import wrapper_pid

    server = start_server(WCSPH_SOLVER_COMMAND=real_solver)
    long = {**SMALL, "t_end": 60.0, "output_interval": 1.0}
    with server.client(timeout=60) as client:
        job_id = client.post("/jobs", json={"case": "poiseuille", "parameters": long,
                                            "ranks": 2}).json()["id"]
        job = wait_for(lambda: (j := client.get(f"/jobs/{job_id}").json())["state"] == "running"
                       and j["progress"] and j["progress"]["step"] > 0 and j, timeout=120)
        pids = processes_of(job_id) + [wrapper_pid(server.data_dir, job_id)]
        assert len(pids) >= 4  # the wrapper, mpiexec, its proxy, two ranks
        started = time.monotonic()
        assert client.post(f"/jobs/{job_id}/cancel").status_code == 200
        wait_for(lambda: client.get(f"/jobs/{job_id}").json()["state"] == "cancelled", timeout=5)
        assert time.monotonic() - started < 5
        assert not processes_of(job_id, pids)

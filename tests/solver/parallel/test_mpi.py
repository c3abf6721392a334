"""MPI strips (solver/parallel/strips.py): the same answer on any number of ranks, load balance, and a
run that ends cleanly when one rank fails.

Every test starts ``mpiexec -n N`` (the one next to this Python, from the mpich wheel) in a
subprocess with a timeout; one rank means a plain process without mpiexec (the single-process path,
PeriodicImages), which is the reference the others must match bit for bit. Runs with injected faults
or forced borders (the WCSPH_TEST_* variables) start ``tests/support/fault_injection.py`` instead of
the plain command line: the solver has no test hooks.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

pytestmark = pytest.mark.mpi

MPIEXEC = str(Path(sys.executable).parent / "mpiexec")
ROOT = Path(__file__).resolve().parents[3]  # the repository root: `python -m tests.solver...` runs here
CLI, FAULTS = "wcsph", "tests.support.fault_injection"  # python -m ENTRY run CASE ...
THRESHOLD = 0.10  # solver.parallel.partition.THRESHOLD (not imported: keep the test independent of it)
SHORT = ["max_steps=200", "t_end=1", "output_interval=1"]  # 200 steps, output at t = 0 and the end
PAPER = {"cavity": ["resolution=40"], "poiseuille": ["resolution=40", "periodic_particles=20"]}
RANKS = (1, 2, 3, 4)


def command(ranks, case, out, sets=(), entry=CLI):
    run = [sys.executable, "-m", entry, "run", case, "--out", str(out), "--quiet"]
    for s in sets:
        run += ["--set", s]
    return run if ranks == 1 else [MPIEXEC, "-n", str(ranks), *run]


def environment(**extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_TEST")}
    env.update({k: str(v) for k, v in extra.items()})
    return env


def solve(ranks, case, out, sets=(), timeout=300, **env):
    """Run to completion; returns (CompletedProcess, seconds). With WCSPH_TEST_* variables in
    ``env`` the run goes through the fault-injection entry."""
    start = time.monotonic()
    entry = FAULTS if any(k.startswith("WCSPH_TEST") for k in env) else CLI
    proc = subprocess.run(command(ranks, case, out, sets, entry), capture_output=True, text=True,
                          timeout=timeout, env=environment(**env), stdin=subprocess.DEVNULL, cwd=ROOT)
    return proc, time.monotonic() - start


def last_snapshot(out):
    with h5py.File(Path(out) / "particles.h5") as f:
        snaps = f["snapshots"]
        g = snaps[sorted(snaps)[-1]]
        return {k: g[k][:] for k in g}, {k: g.attrs[k] for k in g.attrs}


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


def assert_bitwise_equal(reference, other):
    a, a_attrs = last_snapshot(reference)
    b, b_attrs = last_snapshot(other)
    assert a_attrs == b_attrs  # same time and step
    assert np.array_equal(a["id"], b["id"])  # rows are sorted by id in both files
    assert set(a) == set(b)
    for key in a:
        assert a[key].dtype == b[key].dtype, key
        assert np.array_equal(a[key], b[key]), f"{key} differs from the 1-rank run in {other}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each paper case for 200 steps on 1, 2, 3 and 4 ranks, each run once: {(case, ranks): out}."""
    base = tmp_path_factory.mktemp("mpi")
    done = {}
    for case, sets in PAPER.items():
        for n in RANKS:
            out = base / f"{case}-{n}"
            proc, seconds = solve(n, case, out, [*sets, *SHORT])
            assert proc.returncode == 0, proc.stderr[-3000:]
            print(f"{case} on {n} rank(s): {seconds:.1f} s")
            done[case, n] = out
    return done


@pytest.mark.parametrize("case", list(PAPER))
@pytest.mark.parametrize("ranks", RANKS[1:])
def test_every_field_is_bitwise_the_same_on_any_rank_count(runs, case, ranks):
    assert_bitwise_equal(runs[case, 1], runs[case, ranks])
    s, ref = summary(runs[case, ranks]), summary(runs[case, 1])
    assert s["particles"] == ref["particles"] and s["fluid_particles"] == ref["fluid_particles"]
    assert s["density_range"] == ref["density_range"] and s["steps"] == ref["steps"] == 200
    assert s["ranks"] == ranks and s["decomposition"]["ranks"] == ranks
    assert s["decomposition"]["imbalance"] < THRESHOLD
    if case == "cavity":
        assert s["decomposition"]["migrated"] > 0  # particles did cross borders


@pytest.mark.parametrize("case", list(PAPER))
def test_only_rank_0_writes_and_the_files_match(runs, case):
    import xarray as xr

    for n in RANKS[1:]:
        out = runs[case, n]
        assert summary(out)["files"] == summary(runs[case, 1])["files"]
        progress = json.loads((out / "progress.json").read_text())
        assert progress["state"] == "succeeded" and progress["step"] == 200
        for name in ("fields.nc", "profiles.nc"):
            with xr.open_dataset(runs[case, 1] / name, engine="h5netcdf") as a, \
                    xr.open_dataset(out / name, engine="h5netcdf") as b:
                assert a.identical(b), name


def test_bad_borders_are_rebalanced_under_the_threshold(runs, tmp_path):
    """Strips piled to the left (10 % and 20 % of the width) on 3 ranks: after the rebalancing at
    a rebuild the largest strip holds less than (1 + threshold) x the mean, and the answer is still
    bitwise the 1-rank one."""
    out = tmp_path / "balance"
    proc, _ = solve(3, "cavity", out, [*PAPER["cavity"], *SHORT], WCSPH_TEST_BORDERS="0.1,0.2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    d = summary(out)["decomposition"]
    initial = np.array(d["initial_counts"])
    assert initial.max() / initial.mean() - 1 > 2 * THRESHOLD  # it did start badly
    assert d["rebalances"] >= 1
    counts = np.array(d["counts"])
    assert counts.sum() == initial.sum()
    assert counts.max() / counts.mean() - 1 < THRESHOLD
    assert_bitwise_equal(runs["cavity", 1], out)


def test_too_many_ranks_is_refused_with_how_many_it_can_use(tmp_path):
    # 8 particles along the period, 2.86 dx neighbour radius: at most 2 strips
    proc, seconds = solve(4, "poiseuille", tmp_path / "r", ["periodic_particles=8", "max_steps=5"],
                          timeout=60)
    assert proc.returncode == 2
    assert "wcsph: error:" in proc.stderr and "at most 2 rank(s)" in proc.stderr
    assert proc.stderr.count("wcsph: error:") == 1  # said once, by rank 0
    assert not (tmp_path / "r" / "particles.h5").exists()


@pytest.mark.parametrize("mode", ["raise", "unstable", "kill"])
def test_one_failing_rank_ends_the_run_quickly(tmp_path, mode):
    """Rank 1 fails after step 3: every rank ends, non-zero, with rank 1's message. The run would
    take hours to reach t_end, so ending at all (before the subprocess timeout) is the test; no
    wall time is asserted (the machines are shared)."""
    out = tmp_path / mode
    proc, seconds = solve(2, "cavity", out, ["max_steps=100000", "t_end=10"], timeout=300,
                          WCSPH_TEST_FAIL_RANK=1, WCSPH_TEST_FAIL_STEP=3, WCSPH_TEST_FAIL_MODE=mode)
    print(f"{mode}: exit {proc.returncode} after {seconds:.1f} s\n{proc.stderr[-600:]}")
    assert proc.returncode != 0
    if mode == "raise":
        assert "wcsph: error: rank 1: test failure injected on rank 1" in proc.stderr
    elif mode == "unstable":
        # agreed by every rank: a clean failure, the last good snapshot and a summary kept
        assert proc.returncode == 3
        assert "wcsph: error: unstable at step 3" in proc.stderr
        s = summary(out)
        assert s["state"] == "failed" and "unstable at step 3" in s["message"]
        assert json.loads((out / "progress.json").read_text())["state"] == "failed"
        with h5py.File(out / "particles.h5") as f:
            assert np.isfinite(f["snapshots/000000/density"][:]).all()
    else:
        assert "signal 9" in proc.stdout + proc.stderr or proc.returncode in (9, 137, -9)
    assert (out / "particles.h5").exists()  # the snapshot at t = 0 is kept


def test_sigterm_stops_every_rank_at_the_same_step(tmp_path):
    out = tmp_path / "term"
    proc = subprocess.Popen(command(2, "cavity", out, ["t_end=10", "output_interval=1"]),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=environment(), stdin=subprocess.DEVNULL, start_new_session=True,
                            cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if json.loads((out / "progress.json").read_text())["step"] > 0:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr[-2000:]
    s = summary(out)
    assert s["state"] == "interrupted" and s["steps"] > 0
    _, attrs = last_snapshot(out)
    assert attrs["step"] == s["steps"]


# --- the validations under 2 ranks ------------------------------------------------------------------
def _error_at(out, t):
    import xarray as xr

    prof = xr.open_dataset(Path(out) / "profiles.nc", engine="h5netcdf").load()
    i = int(np.argmin(np.abs(prof.time.values - t)))
    assert abs(prof.time.values[i] - t) < 1e-9
    return float(prof.max_error.values[i])


@pytest.mark.slow
def test_poiseuille_paper_validation_on_two_ranks(tmp_path):
    out = tmp_path / "poiseuille"
    proc, seconds = solve(2, "poiseuille", out, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    s = summary(out)
    print(f"poiseuille on 2 ranks: {seconds:.0f} s, error at t = 1 s "
          f"{s['figures']['max_relative_error']:.4%} of v0")
    assert s["state"] == "succeeded" and abs(s["time"] - 1.0) < 1e-9
    assert s["figures"]["max_relative_error"] < 0.005
    for t in (0.05, 0.1, 0.5):
        assert _error_at(out, t) <= 0.01, t
    low, high = s["density_range"]
    assert 0.995 <= low and high <= 1.005


@pytest.mark.slow
def test_cavity_paper_validation_on_two_ranks(tmp_path):
    out = tmp_path / "cavity"
    proc, seconds = solve(2, "cavity", out, timeout=3600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    s = summary(out)
    x, y = s["figures"]["vortex_centre"]
    print(f"cavity on 2 ranks: {seconds:.0f} s, vortex centre ({x:.4f}, {y:.4f})")
    assert s["state"] == "succeeded"
    assert abs(x - 0.50) <= 0.01 and abs(y - 0.765) <= 0.01
    low, high = s["density_range"]
    assert 0.97 <= low and high <= 1.03

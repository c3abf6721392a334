"""MPI strips on a doubly periodic domain (x and y periodic; strips along x): the same particles,
bit for bit, on 1, 2 and 3 ranks as on one process with PeriodicImages.

The case is tests/support/periodic_case.py (a Taylor-Green-like vortex array, 20 x 20 particles,
fluid only), run by that module under ``mpiexec -n N`` in a subprocess for a few hundred steps:
particles cross strip borders (migration), wrap around both periods, and every rank sends and
receives images along x, along y and at the corners, its own included. The same holds with the
numerics added for the Taylor-Green target on (density diffusion, the renormalised continuity and
its pre-pass with a halo refresh of L, the delta+ shift with either density correction, the ALE one
with its own pair pass and halo refresh): ``NUMERICS``.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.mpi

MPIEXEC = str(Path(sys.executable).parent / "mpiexec")
ROOT = Path(__file__).resolve().parents[3]
RUNNER = "tests.support.periodic_case"
STEPS = 300
RESOLUTION, LENGTH = 20, 1e-3  # periodic_case's defaults
FIELDS = ("id", "kind", "position", "velocity", "density", "pressure", "mass", "h", "time", "step")


def solve(ranks, out, *args, timeout=300):
    """Run the case on ``ranks`` ranks (1: a plain process unless ``--strips``); rank 0's npz."""
    cmd = [sys.executable, "-m", RUNNER, str(out), f"max_steps={STEPS}", *args]
    if ranks > 1 or "--strips" in args:
        cmd = [MPIEXEC, "-n", str(ranks), *cmd]
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_TEST")}
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT,
                          stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with np.load(out) as f:
        snap = {k: f[k] for k in FIELDS}
        return snap, json.loads(str(f["decomposition"])), int(f["max_ranks"])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return solve(1, tmp_path_factory.mktemp("periodic") / "one.npz")


def assert_bitwise_equal(a, b):
    assert np.array_equal(a["id"], b["id"])  # both sorted by id
    for key in FIELDS:
        assert a[key].dtype == b[key].dtype, key
        assert np.array_equal(a[key], b[key]), f"{key} differs from the one-process run"


def test_the_reference_run_moves_across_both_periods(reference):
    snap, decomposition, most = reference
    assert int(snap["step"]) == STEPS and decomposition == {"ranks": 1} and most >= 3
    x = snap["position"]
    assert np.all((x >= 0.0) & (x < LENGTH))  # wrapped into the period at the last rebuild
    dx = LENGTH / RESOLUTION
    i, j = np.meshgrid(np.arange(RESOLUTION), np.arange(RESOLUTION))
    start = np.column_stack([(i.ravel() + 0.5) * dx, (j.ravel() + 0.5) * dx])[snap["id"]]
    moved = np.abs(x - start)
    assert (moved[:, 0] > 0.5 * LENGTH).any() and (moved[:, 1] > 0.5 * LENGTH).any()  # wrapped
    assert np.minimum(moved, LENGTH - moved).max() > 3 * dx  # and moved across strips


@pytest.mark.parametrize("ranks,args", [(1, ("--strips",)), (2, ()), (3, ())],
                         ids=["1-strip", "2-ranks", "3-ranks"])
def test_doubly_periodic_particles_are_bitwise_the_same_on_any_rank_count(reference, tmp_path,
                                                                          ranks, args):
    snap, d, _ = solve(ranks, tmp_path / f"{ranks}.npz", *args)
    assert_bitwise_equal(reference[0], snap)
    assert d["ranks"] == ranks and d["rebuilds"] > 0
    if ranks > 1:
        assert d["migrated"] > 0


def test_bad_borders_are_rebalanced_and_the_answer_is_the_same(reference, tmp_path):
    snap, d, _ = solve(3, tmp_path / "borders.npz", "--borders=0.1,0.2")
    initial = np.array(d["initial_counts"])
    assert initial.max() / initial.mean() - 1 > 0.2 and d["rebalances"] >= 1
    assert np.array(d["counts"]).max() / np.mean(d["counts"]) - 1 < 0.10
    assert_bitwise_equal(reference[0], snap)


NUMERICS = {
    "antuono-renormalised-ale": ("density_diffusion=antuono", "continuity_form=renormalised",
                                 "shifting_form=delta_plus", "shifting=1.0", "shift_density=ale"),
    "molteni-gradient": ("density_diffusion=molteni", "delta=0.2", "shifting_form=delta_plus",
                         "shifting=2.0", "shift_density=gradient"),
    # the defaults run pec (its lagged rates migrate and sort with the rows); this, the other one
    "midpoint": ("integrator=midpoint",),
}


@pytest.fixture(scope="module", params=sorted(NUMERICS))
def numerics_reference(request, tmp_path_factory):
    args = NUMERICS[request.param]
    return args, solve(1, tmp_path_factory.mktemp("numerics") / "one.npz", *args)


@pytest.mark.parametrize("ranks,args", [(1, ("--strips",)), (2, ()), (3, ())],
                         ids=["1-strip", "2-ranks", "3-ranks"])
def test_new_numerics_are_bitwise_the_same_on_any_rank_count(numerics_reference, tmp_path, ranks,
                                                             args):
    options, (snap1, _, _) = numerics_reference
    snap, d, _ = solve(ranks, tmp_path / f"{ranks}.npz", *options, *args)
    assert_bitwise_equal(snap1, snap)
    assert d["ranks"] == ranks and d["rebuilds"] > 0
    # the options did act: the run differs from the plain one
    plain, _, _ = solve(1, tmp_path / "plain.npz") if ranks == 1 else (None, None, None)
    if plain is not None:
        assert not np.array_equal(plain["position"], snap["position"])

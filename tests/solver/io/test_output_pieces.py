"""The outputs without a gather (solver/parallel/pieces.py, solver/io/snapshots.py): rank 0 holds at most
one piece of the other ranks' rows, and the files of a 2- or 3-rank run are bitwise those of a
1-rank run, fields.nc and profiles.nc included (their sums run over the same pieces in id order)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

pytestmark = pytest.mark.mpi

ROOT = Path(__file__).resolve().parents[3]
MPIEXEC = str(Path(sys.executable).parent / "mpiexec")
PIECE = 16  # rows per piece in these runs: several pieces per snapshot


def wcsph(ranks, case, out, sets, piece=PIECE):
    cmd = [sys.executable, "-m", "wcsph", "run", case, "--out", str(out), "--quiet"]
    cmd += [f"--set={s}" for s in sets]
    if ranks > 1:
        cmd = [MPIEXEC, "-n", str(ranks), *cmd]
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_")}
    env["WCSPH_PIECE_ROWS"] = str(piece)
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ROOT, env=env,
                         stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stderr[-3000:]
    return Path(out)


def datasets(path):
    out = {}
    with h5py.File(path) as f:
        f.visititems(lambda name, o: out.__setitem__(name, o[...]) if isinstance(o, h5py.Dataset) else None)
        out["/attrs"] = {k: v for k, v in f.attrs.items()}
    return out


def assert_same_file(a, b, attrs=True):
    da, db = datasets(a), datasets(b)
    if not attrs:
        del da["/attrs"], db["/attrs"]
    assert set(da) == set(db), (a, b)
    for name, value in da.items():
        if name == "/attrs":
            assert json.dumps(value, default=str, sort_keys=True) == json.dumps(db[name], default=str,
                                                                                sort_keys=True)
        else:
            assert np.array_equal(value, db[name], equal_nan=value.dtype.kind == "f"), f"{b}: {name}"


def assert_same_outputs(a, b):
    names = sorted(p.name for p in (a / "particles").glob("*.h5"))
    assert names == sorted(p.name for p in (b / "particles").glob("*.h5")) and len(names) >= 3
    for name in names:
        assert_same_file(a / "particles" / name, b / "particles" / name)
    for name in ("fields.nc", "profiles.nc", "particles.vtkhdf"):
        assert_same_file(a / name, b / name)
    assert_same_file(a / "checkpoint.h5", b / "checkpoint.h5", attrs=False)  # its state: the ranks
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["figures"] == sb["figures"]


CASES = {"cavity": ["resolution=16", "t_end=0.1", "output_interval=0.05"],
         # periodic along x: the fields' sums include the periodic images of each piece
         "poiseuille": ["resolution=12", "periodic_particles=10", "t_end=0.1", "output_interval=0.05"]}


@pytest.fixture(scope="module")
def one_rank(tmp_path_factory):
    base = tmp_path_factory.mktemp("pieces")
    return {case: wcsph(1, case, base / f"{case}-1", sets) for case, sets in CASES.items()}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("ranks", [2, 3])
def test_the_files_of_two_and_three_ranks_are_bitwise_those_of_one(tmp_path, one_rank, case, ranks):
    out = wcsph(ranks, case, tmp_path / f"{case}-{ranks}", CASES[case])
    assert_same_outputs(one_rank[case], out)
    summary = json.loads((out / "summary.json").read_text())
    # the bound: rank 0 never held more than one piece of the other ranks' rows
    assert 0 < summary["output"]["largest_piece_received_rows"] <= PIECE
    assert summary["particles"] > 4 * PIECE


def test_a_resumed_run_rewrites_fields_and_profiles_bitwise(tmp_path, one_rank):
    """Resuming recomputes fields.nc and profiles.nc from the snapshot files, a piece at a time:
    the same sums in the same order as the 2-rank run that wrote them first."""
    out = wcsph(2, "cavity", tmp_path / "run", CASES["cavity"])
    for name in ("summary.json", "fields.nc", "profiles.nc"):
        (out / name).unlink()
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_")}
    env["WCSPH_PIECE_ROWS"] = str(PIECE)
    res = subprocess.run([sys.executable, "-m", "wcsph", "run", "--resume", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT, env=env,
                         stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stderr[-3000:]
    for name in ("fields.nc", "profiles.nc"):
        assert_same_file(one_rank["cavity"] / name, out / name)


STREAM = r"""
import sys
import numpy as np
from mpi4py import MPI
from solver.parallel.pieces import PieceStream, Rows

comm = MPI.COMM_WORLD
rank, size = comm.Get_rank(), comm.Get_size()
rng = np.random.default_rng(7)
ids = rng.permutation(1000)                      # every rank draws the same permutation
mine = ids[rank::size]                           # and owns an unsorted share of it
rows = Rows({"id": mine, "x": np.column_stack([mine * 0.5, -mine * 1.0]),
             "kind": (mine % 3).astype(np.int8)}, mine)
stream = PieceStream(rows, comm, piece_rows=37)
if rank == 0:
    seen = []
    stream.each(["x", "kind"], lambda piece: seen.append(piece))
    got = np.concatenate([p["id"] for p in seen])
    assert np.array_equal(got, np.arange(1000)), got[:20]
    assert all(len(p["id"]) <= 37 for p in seen)
    x = np.concatenate([p["x"] for p in seen])
    assert np.array_equal(x, np.column_stack([got * 0.5, -got * 1.0]))
    assert np.concatenate([p["kind"] for p in seen]).dtype == np.int8
    def fail(piece):
        raise OSError("disk full")
    try:
        stream.each(["x"], fail)
    except OSError as exc:
        print("raised", exc)
    stream.close()
    print("largest", stream.largest_received)
else:
    stream.serve()
"""


def test_rank_0_receives_bounded_pieces_in_id_order_and_a_failure_leaves_no_rank_waiting():
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_")}
    res = subprocess.run([MPIEXEC, "-n", "3", sys.executable, "-c", STREAM], capture_output=True,
                         text=True, timeout=120, cwd=ROOT, env=env, stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "raised disk full" in res.stdout
    largest = int(res.stdout.split("largest")[1])
    assert 0 < largest <= 37  # of the other ranks' rows: at most one piece

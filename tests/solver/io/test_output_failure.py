"""A run whose output cannot be written (a full disk) stops cleanly: state failed with a message
that says where and when, exit status 3 (not the bad-input 2), progress.json not left "running",
no temporary files, and every snapshot written before the failure still readable."""
import errno
import json
import subprocess
import sys
from pathlib import Path

import h5py

ROOT = Path(__file__).resolve().parents[3]

FULL_DISK = """
import errno, sys
import solver.io.particle_files as particle_files
from wcsph import main

real = particle_files.ParticleFiles.append
calls = []

def append(self, snap):
    calls.append(1)
    if len(calls) >= 3:  # the third snapshot finds the disk full
        raise OSError(errno.ENOSPC, "No space left on device")
    return real(self, snap)

particle_files.ParticleFiles.append = append
sys.exit(main(sys.argv[1:]))
"""


def test_a_full_disk_during_a_run_fails_it_cleanly_and_keeps_what_was_written(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-c", FULL_DISK, "run", "couette", "--out", str(out), "--quiet",
                          "--set", "resolution=8", "--set", "periodic_particles=4", "--set", "t_end=0.3"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert res.returncode == 3, res.stderr
    assert "could not write the output" in res.stderr and "No space left" in res.stderr
    assert "Traceback" not in res.stderr
    assert json.loads((out / "progress.json").read_text())["state"] == "failed"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["state"] == "failed" and "t = 0.05 s" in summary["message"]
    with h5py.File(out / "particles.h5") as f:
        assert list(f["snapshots"]) == ["000000", "000001"]
        assert f["snapshots/000001"].attrs["time"] == 0.05
    with h5py.File(out / "particles.vtkhdf") as f:  # the failed snapshot's step left out
        assert f["VTKHDF/Steps"].attrs["NSteps"] == 2
    with h5py.File(out / "fields.nc") as f:
        assert f["time"].shape == (2,)
    assert not list(out.rglob(".*.tmp"))

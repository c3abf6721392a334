"""Golden snapshots: short runs of every case and of option variants, bitwise against stored files.

Each set-up of tests/golden/golden_runs.py (every case with its defaults on 1 and 2 ranks, the
option variants on 1) runs with the current code in a temporary directory; every dataset of its
particles.h5, fields.nc and profiles.nc, and the summary's steps, time and figures, must equal the
stored ones bit for bit (NaN equal to NaN; dtype and shape too). The files are what proves that a
change of the code changes no result; tests/golden/README.md says how to remake them, which is
for a change of results that is intended, said and measured.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "golden"))
from golden_runs import SETUPS, collect, differences, golden_file, load, solve  # noqa: E402


CHECKS = [pytest.param(name, ranks, id=f"{name}-{ranks}", marks=[pytest.mark.mpi] * (ranks > 1))
          for name, setup in SETUPS.items() for ranks in setup.ranks]


@pytest.mark.parametrize("name, ranks", CHECKS)
def test_a_short_run_is_bitwise_its_golden_snapshot(tmp_path, name, ranks):
    out = tmp_path / name
    proc = solve(SETUPS[name], out, ranks, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    problems = differences(load(name), collect(out))
    where = golden_file(name).relative_to(Path(__file__).resolve().parents[2])
    assert not problems, (f"{name} on {ranks} rank(s) differs from {where} in "
                          f"{len(problems)} field(s):\n  " + "\n  ".join(problems))

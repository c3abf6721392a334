"""Remake the golden files from the current code: ``python tests/golden/refresh.py [NAME ...]``.

Runs each named set-up of golden_runs.SETUPS (all without names) on one rank in a temporary
directory and stores what tests/solver/test_golden.py compares, as tests/golden/NAME.npz. The
code run is this repository's, or the one PYTHONPATH names. Only where a change of results is
intended: the files are what proves that a refactor changes none.
"""
import argparse
import sys
import tempfile
from pathlib import Path

from golden_runs import SETUPS, code_path, collect, golden_file, save, solve


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help="set-ups to remake (default: all)")
    names = parser.parse_args(argv).names or list(SETUPS)
    unknown = [name for name in names if name not in SETUPS]
    if unknown:
        parser.error(f"no set-up {unknown[0]!r}; the set-ups: {', '.join(SETUPS)}")
    print(f"code: {code_path()}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            out = Path(tmp) / name
            proc = solve(SETUPS[name], out)
            if proc.returncode != 0:
                sys.exit(f"{name}: the run failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
            save(name, collect(out))
            print(f"{name}: {golden_file(name).stat().st_size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()

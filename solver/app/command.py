"""The solver's command line, built in one place: ``[mpiexec -n RANKS] wcsph run CASE --out DIR ...``,
and where the ``mpiexec`` and ``wcsph`` beside this Python are.

The job launchers (jobs/launchers), `wcsph validate` and the benchmarks start the solver through
these. Standard library only: the job service imports this module and never loads MPI or numba.
"""
from __future__ import annotations

import os
import shlex
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

MPIEXEC_VARIABLE = "WCSPH_MPIEXEC"  # the service's setting of the same name; `wcsph validate` reads it too


def beside_python(name: str) -> str:
    """The program ``name`` next to this Python (a virtual environment's scripts, the mpich wheel's
    mpiexec), else ``name`` itself, for PATH to find."""
    candidate = Path(sys.executable).parent / name
    return str(candidate) if candidate.exists() else name


def mpiexec_path() -> str:
    """The mpiexec command: $WCSPH_MPIEXEC where set (it may carry options), else the one beside this
    Python, else PATH's."""
    return os.environ.get(MPIEXEC_VARIABLE) or beside_python("mpiexec")


def solver_path() -> str:
    """The `wcsph` script beside this Python, else PATH's."""
    return beside_python("wcsph")


def this_python_solver() -> list[str]:
    """`wcsph` as this very Python runs it (what the validation runs and the benchmarks start)."""
    return [sys.executable, "-m", "wcsph"]


def under_mpiexec(command: Sequence[str], ranks: int, mpiexec: Sequence[str] | None = None) -> list[str]:
    """``mpiexec -n RANKS COMMAND``. ``mpiexec`` None: :func:`mpiexec_path`'s for several ranks, one rank
    as a plain process; a command: that one for any rank count; empty: none (one rank only, else
    ValueError)."""
    if mpiexec is None:
        mpiexec = shlex.split(mpiexec_path()) if ranks != 1 else []
    if mpiexec:
        return [*mpiexec, "-n", str(ranks), *command]
    if ranks != 1:
        raise ValueError(f"{ranks} ranks need mpiexec, and none is configured")
    return list(command)


def run_command(case: str, out: os.PathLike | str, ranks: int = 1, config: os.PathLike | str | None = None,
                sets: Mapping[str, Any] | None = None, flags: Sequence[str] = (),
                solver: Sequence[str] | None = None, mpiexec: Sequence[str] | None = None) -> list[str]:
    """``[mpiexec -n RANKS] SOLVER run CASE --out OUT [--config FILE] [--set KEY=VALUE ...] FLAGS``.

    ``flags``: e.g. ``--quiet``, ``--resumable``; ``solver``: the `wcsph` command (default: this
    Python's ``-m wcsph``); ``mpiexec``: as :func:`under_mpiexec` takes it."""
    command = [*(solver or this_python_solver()), "run", case, "--out", str(out)]
    if config is not None:
        command += ["--config", str(config)]
    command += [f"--set={key}={_text(value)}" for key, value in (sets or {}).items()]
    return under_mpiexec([*command, *flags], ranks, mpiexec)


def _text(value: Any) -> str:
    """A value as ``--set`` parses it back (a float's repr is exact)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)

"""The solver's command line is built in one place (solver/app/command.py) for every caller."""
import sys
from pathlib import Path

import pytest

from solver.cases.registry import get_case
from solver.app.command import mpiexec_path, run_command, under_mpiexec
from solver.contract.params import parse_assignments


def test_one_rank_runs_as_a_plain_process_and_several_under_the_mpiexec_beside_python(monkeypatch):
    monkeypatch.delenv("WCSPH_MPIEXEC", raising=False)
    assert run_command("cavity", "out/x") == [sys.executable, "-m", "wcsph", "run", "cavity", "--out", "out/x"]
    beside = Path(sys.executable).parent / "mpiexec"
    assert mpiexec_path() == (str(beside) if beside.exists() else "mpiexec")
    assert run_command("cavity", "o", 3, "c.toml", flags=["--quiet"], solver=["wcsph"]) == \
        [mpiexec_path(), "-n", "3", "wcsph", "run", "cavity", "--out", "o", "--config", "c.toml", "--quiet"]


def test_a_configured_mpiexec_runs_every_rank_count_and_none_allows_one_rank_only(monkeypatch):
    monkeypatch.setenv("WCSPH_MPIEXEC", "/opt/mpi/bin/mpiexec -bind-to core")
    assert under_mpiexec(["a"], 2) == ["/opt/mpi/bin/mpiexec", "-bind-to", "core", "-n", "2", "a"]
    assert under_mpiexec(["a"], 1, ["mpiexec"]) == ["mpiexec", "-n", "1", "a"]  # the launchers' way
    assert under_mpiexec(["a"], 1, []) == ["a"]
    with pytest.raises(ValueError, match="2 ranks need mpiexec"):
        under_mpiexec(["a"], 2, [])


def test_set_values_parse_back_to_the_same_values():
    sets = {"nu": 1e-8 / 3, "resolution": 50, "variable_h": True, "kernel": "wendland_c2", "t_end": "auto"}
    command = run_command("cavity", "o", sets=sets)
    assignments = [arg.removeprefix("--set=") for arg in command if arg.startswith("--set=")]
    assert parse_assignments(get_case("cavity"), assignments) == sets

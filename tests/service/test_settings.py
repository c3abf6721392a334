"""Settings come from WCSPH_* environment variables, with safe defaults."""
import sys
from pathlib import Path

from jobs.queue import default_max_concurrent
from service.settings import Settings


def test_defaults(monkeypatch):
    for name in [n for n in __import__("os").environ if n.startswith("WCSPH_")]:
        monkeypatch.delenv(name)
    settings = Settings()
    assert settings.data == Path("var") and settings.token() is None
    assert settings.max_ranks == 4 and settings.launcher == "local"
    assert settings.max_concurrent is None and default_max_concurrent() >= 1
    beside = Path(sys.executable).parent / "mpiexec"
    assert settings.mpiexec == (str(beside) if beside.exists() else "mpiexec")


def test_every_setting_is_read_from_its_wcsph_variable(monkeypatch, tmp_path):
    env = {"WCSPH_DATA": str(tmp_path), "WCSPH_API_TOKEN": "t", "WCSPH_MAX_CONCURRENT": "3",
           "WCSPH_MAX_RANKS": "8", "WCSPH_MAX_PARTICLES": "1000", "WCSPH_MAX_STEPS": "50",
           "WCSPH_MAX_REQUEST_BYTES": "2048", "WCSPH_MPIEXEC": "/opt/mpi/bin/mpiexec -bind-to core",
           "WCSPH_LAUNCHER": "local", "WCSPH_SOLVER_COMMAND": "python -m solver.app.cli"}
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    s = Settings()
    assert (s.data, s.token(), s.max_concurrent, s.max_ranks) == (tmp_path, "t", 3, 8)
    assert (s.max_particles, s.max_steps, s.max_request_bytes) == (1000, 50, 2048)
    assert s.mpiexec_argv() == ["/opt/mpi/bin/mpiexec", "-bind-to", "core"]
    assert s.solver_argv() == ["python", "-m", "solver.app.cli"]


def test_empty_variables_mean_unset(monkeypatch):
    monkeypatch.setenv("WCSPH_API_TOKEN", "")
    monkeypatch.setenv("WCSPH_MAX_CONCURRENT", "")
    s = Settings()
    assert s.token() is None and s.max_concurrent is None

"""Fixtures for the service tests: real services in subprocesses, stopped (and their jobs killed)
after each test."""
import pytest

from live_server import LiveServer, kill_job_processes


@pytest.fixture
def start_server(tmp_path):
    """``start_server(**WCSPH_env)`` -> a started LiveServer; a second call on the same data dir
    (``data_dir=...``) is how a restart is made."""
    servers = []

    def start(data_dir=None, **env):
        server = LiveServer(data_dir or tmp_path / "data", **env).start()
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.stop()
    for server in servers:
        kill_job_processes(server.data_dir)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """One service shared by a module's tests (each test uses its own jobs)."""
    server = LiveServer(tmp_path_factory.mktemp("shared") / "data").start()
    yield server
    server.stop()
    kill_job_processes(server.data_dir)


@pytest.fixture
def client(server):
    with server.client() as client:
        yield client

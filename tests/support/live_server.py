"""A real service in a subprocess: uvicorn on 127.0.0.1 and a free port, jobs run by the fake solver
(or the real one) under the real mpiexec."""
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

from fake_runs import FAKE_SOLVER, processes_of

REPO = Path(__file__).resolve().parents[2]


def free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class LiveServer:
    def __init__(self, data_dir, **env):
        self.data_dir = Path(data_dir)
        self.env = {"WCSPH_DATA": str(self.data_dir),
                    "WCSPH_SOLVER_COMMAND": f"{sys.executable} {FAKE_SOLVER}",
                    "WCSPH_POLL_INTERVAL": "0.05", "WCSPH_MAX_CONCURRENT": "2",
                    "WCSPH_CANCEL_GRACE": "2", **{k: str(v) for k, v in env.items()}}
        self.proc = None
        self.url = None

    def start(self, timeout=20):
        self.data_dir.mkdir(parents=True, exist_ok=True)
        port = free_port()
        self.url = f"http://127.0.0.1:{port}"
        # Only this server's own settings: none leak in from the environment running the tests.
        env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_")} | self.env
        self.log = open(self.data_dir / f"service-{port}.log", "ab")
        self.proc = subprocess.Popen([sys.executable, "-m", "service.main", "--port", str(port)],
                                     cwd=REPO, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"service exited with {self.proc.returncode}: {self.read_log()}")
            try:
                if httpx.get(self.url + "/health", timeout=1).status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.05)
        raise RuntimeError(f"service did not come up: {self.read_log()}")

    def client(self, **kwargs):
        return httpx.Client(base_url=self.url, **{"timeout": 10, **kwargs})

    def kill(self):
        """SIGKILL, as a crash would: no shutdown code runs."""
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)
        self.log.close()

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.log.close()

    def read_log(self):
        return b"".join(p.read_bytes() for p in self.data_dir.glob("service-*.log")).decode()[-4000:]


def wrapper_pid(data_dir, job_id):
    """The pid of a job's wrapper process, from the store (the API shows no pids)."""
    from jobs.store import Store

    store = Store(data_dir)
    try:
        return store.get(job_id).handle.pid
    finally:
        store.close()


def kill_job_processes(data_dir):
    """After a test: no job of it may outlive it, whatever happened."""
    jobs_root = Path(data_dir) / "jobs"
    for folder in jobs_root.iterdir() if jobs_root.exists() else ():
        for pid in processes_of(folder.name):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

"""Helpers for tests that run jobs: the fake solver under the real mpiexec, waiting, and /proc."""
import os
import signal
import sys
import time
from pathlib import Path

from jobs.launchers.local import LocalLauncher, default_mpiexec
from jobs.spec import JobSpec

FAKE_SOLVER = Path(__file__).with_name("fake_solver.py")
TEST_RANKS = 1  # the fake-solver tests count one process per job; the end-to-end test uses 2 ranks


def fake_launcher(grace=2.0):
    return LocalLauncher(mpiexec=[default_mpiexec()], solver=[sys.executable, str(FAKE_SOLVER)],
                         grace=grace)


def spec(t_end=0.1, **params):
    """A short poiseuille job on TEST_RANKS ranks."""
    return JobSpec.build("poiseuille", {"t_end": t_end, "output_interval": t_end, **params},
                         ranks=TEST_RANKS)


def state_of(queue, job_id):
    return queue.store.get(job_id).state


def run_to_end(queue, job_spec):
    """Submit the job, start the queue and wait for the job's end: the job as it ended."""
    job = queue.submit(job_spec)
    queue.start()
    wait_for(lambda: state_of(queue, job.id).terminal)
    return queue.store.get(job.id)


def wait_for(predicate, timeout=10.0, interval=0.02):
    """Poll ``predicate`` until it returns something truthy; fail the test after ``timeout``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"condition not met within {timeout} s")


def processes_of(job_id, pids=()):
    """Live (non-zombie) processes tagged with the job id, or among ``pids``, read straight from /proc."""
    alive = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            state = Path(f"/proc/{name}/stat").read_text().rsplit(")", 1)[1].split()[0]
            environ = Path(f"/proc/{name}/environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if state == "Z":
            continue
        if f"WCSPH_JOB_ID={job_id}".encode() in environ or int(name) in pids:
            alive.append(int(name))
    return alive


def kill_leftovers(store):
    for job in store.list():
        for pid in processes_of(job.id):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

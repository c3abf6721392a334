"""The local launcher runs the solver under mpiexec in its own session and leaves nothing behind."""
import os
import time

import pytest

from fake_runs import TEST_RANKS, fake_launcher, processes_of, wait_for
from jobs.job import Handle
from jobs.spec import JobSpec

pytestmark = pytest.mark.timeout(60)


def started(store, launcher, params):
    job = store.add(JobSpec.build("poiseuille", params, ranks=TEST_RANKS), launcher.name)
    store.claim(job.id)
    folder = store.folder(job.id)
    return job, folder, launcher.submit(store.get(job.id), folder)


def test_a_run_that_succeeds_reports_exit_code_zero_and_records_it(store):
    launcher = fake_launcher()
    job, folder, handle = started(store, launcher, {"t_end": 0.2, "output_interval": 0.1})
    assert handle.pid == handle.pgid and handle.start_time is not None
    ended = wait_for(lambda: launcher.poll(handle, folder))
    assert ended.exit_code == 0
    assert folder.recorded_exit_code() == 0
    assert '"state": "succeeded"' in folder.progress.read_text()
    assert "mpiexec" not in folder.log.read_text()  # the log holds the solver's output only
    assert not processes_of(job.id, [handle.pid])


def test_a_failing_run_reports_its_exit_code_and_leaves_its_error_in_the_log(store):
    launcher = fake_launcher()
    job, folder, handle = started(store, launcher, {"resolution": 13, "t_end": 0.2,
                                                    "output_interval": 0.1})
    ended = wait_for(lambda: launcher.poll(handle, folder))
    assert ended.exit_code == 1
    assert folder.log_tail_error() == "wcsph: error: fake failure requested (resolution = 13)"


def test_cancel_stops_every_process_of_the_run(store):
    launcher = fake_launcher()
    job, folder, handle = started(store, launcher, {"t_end": 30.0})
    wait_for(folder.progress.exists)
    pids = processes_of(job.id)
    assert len(pids) >= 3  # wrapper, mpiexec, proxy, rank(s)
    launcher.cancel(handle)
    t0 = time.monotonic()
    wait_for(lambda: launcher.poll(handle, folder), timeout=5)
    assert time.monotonic() - t0 < 5
    assert not processes_of(job.id, pids)
    assert '"state": "interrupted"' in folder.progress.read_text()


def test_a_run_that_ignores_sigterm_is_killed_after_the_grace_period(store, monkeypatch):
    monkeypatch.setenv("FAKE_SOLVER_IGNORE_TERM", "1")
    launcher = fake_launcher(grace=0.5)
    job, folder, handle = started(store, launcher, {"t_end": 30.0})
    wait_for(folder.progress.exists)
    pids = processes_of(job.id)
    launcher.cancel(handle)
    wait_for(lambda: launcher.poll(handle, folder), timeout=5)
    assert not processes_of(job.id, pids)


def test_a_new_launcher_reattaches_a_live_run_and_reads_its_exit_code_from_the_folder(store):
    job, folder, handle = started(store, fake_launcher(), {"t_end": 0.5, "output_interval": 0.1})
    later = fake_launcher()  # as after a service restart: no Popen object for this run
    assert later.reattach(handle)
    ended = wait_for(lambda: later.poll(handle, folder))
    assert ended.exit_code == 0


def test_reattach_refuses_a_pid_that_now_belongs_to_another_process(store):
    # This test process is alive, but it did not start at that time: the pid was reused.
    reused = Handle("f" * 32, pid=os.getpid(), pgid=os.getpgid(0), start_time=1)
    assert not fake_launcher().reattach(reused)


def test_the_run_does_not_inherit_the_services_api_token(store, monkeypatch):
    monkeypatch.setenv("WCSPH_API_TOKEN", "secret")
    launcher = fake_launcher()
    job, folder, handle = started(store, launcher, {"t_end": 30.0})
    wait_for(folder.progress.exists)
    for pid in processes_of(job.id):
        environ = open(f"/proc/{pid}/environ", "rb").read().split(b"\0")
        assert not any(item.startswith(b"WCSPH_API_TOKEN=") for item in environ)
    launcher.cancel(handle)
    wait_for(lambda: launcher.poll(handle, folder), timeout=5)

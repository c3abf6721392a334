"""The queue runs jobs in submission order, never more than max_concurrent at once, and after a
restart it neither loses a job nor runs one twice."""
import pytest

from fake_runs import fake_launcher, processes_of, run_to_end, spec, state_of, wait_for
from jobs.job import Handle, State
from jobs.launchers.local import LocalLauncher
from jobs.queue import DataDirBusy, JobQueue
from jobs.spec import JobSpec
from jobs.store import Store

pytestmark = pytest.mark.timeout(60)


def all_terminal(queue):
    return all(job.state.terminal for job in queue.store.list())


def max_overlap(intervals):
    events = sorted([(start, 1) for start, _ in intervals] + [(end, -1) for _, end in intervals],
                    key=lambda e: (e[0], e[1]))  # an end before a start at the same instant
    now = peak = 0
    for _, change in events:
        now += change
        peak = max(peak, now)
    return peak


def test_jobs_start_in_submission_order_and_at_most_max_concurrent_at_once(make_queue, tmp_path,
                                                                          monkeypatch):
    journal = tmp_path / "journal"
    monkeypatch.setenv("FAKE_SOLVER_JOURNAL", str(journal))
    queue = make_queue(max_concurrent=2)
    ids = [queue.submit(spec(0.2)).id for _ in range(6)]
    queue.start()
    wait_for(lambda: all_terminal(queue), timeout=30)
    jobs = queue.store.list()
    assert [j.state for j in jobs] == [State.SUCCEEDED] * 6
    assert sorted(ids, key=lambda i: queue.store.get(i).started_at) == ids
    assert max_overlap([(j.started_at, j.finished_at) for j in jobs]) <= 2
    starts, ends = {}, {}
    for line in journal.read_text().splitlines():  # the solver processes' own view
        event, pid, t = line.split()
        (starts if event == "start" else ends)[pid] = float(t)
    assert len(starts) == 6
    assert max_overlap([(starts[p], ends[p]) for p in starts]) <= 2


def test_a_queued_job_is_cancelled_at_once_and_never_started(make_queue):
    queue = make_queue(max_concurrent=1)
    first, second = queue.submit(spec(30)), queue.submit(spec(0.1))
    queue.start()
    wait_for(lambda: state_of(queue, first.id) is State.RUNNING)
    cancelled = queue.cancel(second.id)
    assert cancelled.state is State.CANCELLED and cancelled.started_at is None
    assert queue.cancel(second.id).state is State.CANCELLED  # idempotent


def test_a_running_job_is_cancelled_with_all_its_processes(make_queue):
    queue = make_queue()
    job = queue.submit(spec(30))
    queue.start()
    wait_for(lambda: queue.store.folder(job.id).progress.exists())
    handle = queue.store.get(job.id).handle
    queue.cancel(job.id)
    queue.cancel(job.id)
    wait_for(lambda: state_of(queue, job.id) is State.CANCELLED, timeout=5)
    assert queue.store.get(job.id).reason == "cancelled by request"
    assert not processes_of(job.id, [handle.pid])


def test_a_failed_job_keeps_the_solvers_error_as_its_reason(make_queue):
    queue = make_queue()
    failed = run_to_end(queue, spec(0.1, resolution=13))
    assert failed.state is State.FAILED and failed.exit_code == 1
    assert "fake failure requested" in failed.reason


def test_a_job_that_cannot_be_started_fails_with_the_reason_and_the_queue_goes_on(make_queue):
    broken = LocalLauncher(mpiexec=[], solver=["/nonexistent/wcsph"])
    queue = make_queue(launcher=broken)
    jobs = [queue.submit(spec()) for _ in range(2)]
    queue.start()
    wait_for(lambda: all_terminal(queue))
    for job in jobs:
        assert state_of(queue, job.id) is State.FAILED
        assert "127" in queue.store.get(job.id).reason  # sh: command not found


def test_after_a_restart_a_live_job_is_reattached_and_queued_jobs_still_run(make_queue, store):
    before = make_queue(max_concurrent=1)
    running, queued = before.submit(spec(1.0)), before.submit(spec(0.1))
    before.start()
    wait_for(lambda: state_of(before, running.id) is State.RUNNING)
    before.stop()  # as if the service went away: the run goes on
    assert processes_of(running.id)

    after = make_queue(max_concurrent=1, data_store=Store(store.data_dir))
    after.start()
    assert after.running_count() == 1
    wait_for(lambda: all_terminal(after), timeout=20)
    assert state_of(after, running.id) is State.SUCCEEDED
    assert state_of(after, queued.id) is State.SUCCEEDED
    assert after.store.get(queued.id).started_at >= after.store.get(running.id).finished_at


def test_after_a_restart_a_job_whose_processes_are_gone_is_failed_with_the_reason(make_queue, store):
    job = store.add(spec(), "local")
    store.claim(job.id)
    store.set_handle(job.id, Handle(job.id, pid=2**22 - 1, pgid=2**22 - 1, start_time=1))
    make_queue().start()
    failed = store.get(job.id)
    assert failed.state is State.FAILED
    assert "processes were gone when the service restarted" in failed.reason


def test_after_a_restart_a_job_that_finished_meanwhile_keeps_its_recorded_exit_code(make_queue, store):
    job = store.add(spec(), "local")
    store.claim(job.id)
    store.set_handle(job.id, Handle(job.id, pid=2**22 - 1, pgid=2**22 - 1, start_time=1))
    store.folder(job.id).exit_code_file.write_text("0\n")
    store.folder(job.id).summary.write_text('{"state": "succeeded", "stopped_by": "t_end"}')
    make_queue().start()
    assert store.get(job.id).state is State.SUCCEEDED


def test_after_a_restart_a_job_claimed_but_never_started_is_failed_not_run(make_queue, store):
    job = store.add(spec(), "local")
    store.claim(job.id)  # the service died before the launcher returned a handle
    make_queue().start()
    assert store.get(job.id).state is State.FAILED
    assert "not run" in store.get(job.id).reason


def test_a_second_queue_cannot_own_the_same_data_directory(make_queue, store):
    make_queue().start()
    with pytest.raises(DataDirBusy):
        JobQueue(Store(store.data_dir), fake_launcher()).start()


def test_without_mpiexec_a_multi_rank_job_fails_with_the_reason(make_queue):
    queue = make_queue(launcher=LocalLauncher(mpiexec=[], solver=["true"]))
    job = queue.submit(JobSpec.build("poiseuille", {"t_end": 0.1, "output_interval": 0.1}, ranks=2))
    queue.start()
    wait_for(lambda: state_of(queue, job.id).terminal)
    assert state_of(queue, job.id) is State.FAILED
    assert "2 ranks need mpiexec" in queue.store.get(job.id).reason

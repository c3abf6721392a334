"""The queue: starts queued jobs in submission order, at most ``max_concurrent`` at once, watches the
running ones to their end, and picks up where a previous service left off.

One thread (``run``'s loop) starts and finishes jobs; HTTP threads only add jobs and ask for cancels.
Both go through one lock and through the store's guarded transitions, so a job is never started
twice and a cancel never races a start.

Recovery (``recover``, before the loop starts): queued jobs simply stay queued; a job the store says
is running is re-attached when its processes still live, and otherwise finished from what its folder
records (exit code), with the reason, so nothing is silently lost.

Only one service may own a data directory at a time (an flock on ``service.lock``): two queues on
one store could both start the same job.
"""
from __future__ import annotations

import fcntl
import logging
import os
import threading

from jobs.job import Handle, Job, State
from jobs.launchers.base import Ended, Launcher
from jobs.spec import DEFAULT_RANKS, JobSpec
from jobs.store import Store

log = logging.getLogger("wcsph.jobs")


def default_max_concurrent(ranks: int = DEFAULT_RANKS) -> int:
    return max(1, (os.cpu_count() or 1) // ranks)


class DataDirBusy(RuntimeError):
    pass


class JobQueue:
    def __init__(self, store: Store, launcher: Launcher, max_concurrent: int | None = None,
                 poll_interval: float = 0.2):
        self.store = store
        self.launcher = launcher
        self.max_concurrent = max_concurrent or default_max_concurrent()
        self.poll_interval = poll_interval
        self._running: dict[str, Handle | None] = {}  # job id -> handle (None: being started)
        self._lock = threading.RLock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock_file = None

    # --- life cycle ----------------------------------------------------------------------------

    def start(self) -> None:
        self._own_data_dir()
        self.recover()
        self._thread = threading.Thread(target=self._loop, name="wcsph-queue", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop watching. Running jobs keep running; the next service re-attaches them."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self._lock_file is not None:
            self._lock_file.close()
            self._lock_file = None

    def recover(self) -> None:
        for job in self.store.list([State.RUNNING]):
            self._recover_running(job)

    # --- requests (any thread) -----------------------------------------------------------------

    def submit(self, spec: JobSpec) -> Job:
        job = self.store.add(spec, self.launcher.name)
        self._wake.set()
        return job

    def cancel(self, job_id: str) -> Job:
        """Idempotent: a queued job is cancelled at once, a running one is asked to stop (its state
        becomes cancelled when its processes are gone), a finished one is left as it is."""
        with self._lock:
            job = self.store.get(job_id)
            if job.state is State.QUEUED and self.store.cancel_queued(job_id):
                return self.store.get(job_id)
            if job.state is State.RUNNING or job_id in self._running:
                self.store.request_cancel(job_id)
                handle = self._running.get(job_id)
                if handle is not None:
                    self.launcher.cancel(handle)
            return self.store.get(job_id)

    def running_count(self) -> int:
        with self._lock:
            return len(self._running)

    # --- the loop ------------------------------------------------------------------------------

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                self.tick()
            except Exception:  # one bad tick must not stop the service's only job runner
                log.exception("queue tick failed")
            self._wake.wait(self.poll_interval)
            self._wake.clear()

    def tick(self) -> None:
        with self._lock:
            self._reap()
            self._start_queued()

    def _reap(self) -> None:
        for job_id, handle in list(self._running.items()):
            ended = self.launcher.poll(handle, self.store.folder(job_id))
            if ended is not None:
                self._finish(self.store.get(job_id), ended)

    def _start_queued(self) -> None:
        free = self.max_concurrent - len(self._running)
        if free <= 0:
            return
        for job in self.store.list([State.QUEUED])[:free]:
            if self.store.claim(job.id):
                self._launch(self.store.get(job.id))

    def _launch(self, job: Job) -> None:
        folder = self.store.folder(job.id)
        self._running[job.id] = None
        try:
            handle = self.launcher.submit(job, folder)
        except Exception as exc:  # mpiexec missing, folder gone, ...: the job fails, the queue goes on
            del self._running[job.id]
            self.store.finish(job.id, State.FAILED, None, f"could not start: {exc}")
            return
        self._running[job.id] = handle
        self.store.set_handle(job.id, handle)
        log.info("started job %s (%s, %d ranks)", job.id, job.spec.case, job.spec.ranks)

    def _finish(self, job: Job, ended: Ended) -> None:
        del self._running[job.id]
        state, reason = outcome(job, ended, self.store.folder(job.id).log_tail_error())
        self.store.finish(job.id, state, ended.exit_code, reason)
        log.info("job %s %s: %s", job.id, state.value, reason)

    def _recover_running(self, job: Job) -> None:
        if job.handle is None:
            # The previous service stopped between claiming the job and starting it.
            self.store.finish(job.id, State.FAILED, None,
                              "the service stopped while starting this job; it was not run")
            return
        if self.launcher.reattach(job.handle):
            self._running[job.id] = job.handle
            if job.cancel_requested:
                self.launcher.cancel(job.handle)
            log.info("re-attached running job %s", job.id)
            return
        ended = self.launcher.poll(job.handle, self.store.folder(job.id))
        ended = ended or Ended(None)
        state, reason = outcome(job, ended, self.store.folder(job.id).log_tail_error())
        if state is State.FAILED and ended.exit_code is None:
            reason = "its processes were gone when the service restarted: " + reason
        self.store.finish(job.id, state, ended.exit_code, reason)

    def _own_data_dir(self) -> None:
        path = self.store.data_dir / "service.lock"
        self._lock_file = open(path, "a")
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock_file.close()
            self._lock_file = None
            raise DataDirBusy(f"another wcsph service is using {self.store.data_dir}") from None


def outcome(job: Job, ended: Ended, solver_error: str | None) -> tuple[State, str]:
    """The terminal state and its human-readable reason."""
    if job.cancel_requested:
        return State.CANCELLED, "cancelled by request"
    if ended.state is not None:
        return ended.state, ended.reason or ended.state.value
    if ended.exit_code == 0:
        return State.SUCCEEDED, "the solver finished"
    what = ended.detail or (f"exit code {ended.exit_code}" if ended.exit_code is not None
                            else "no exit code")
    return State.FAILED, f"{solver_error or 'the solver failed'} ({what})"

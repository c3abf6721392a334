"""One pass over a snapshot's pieces for every consumer of it (the particle file, the VTKHDF step,
the fields' Shepard sums, the case's profiles).

Each consumer is ordinary code that reads a Snapshot by itself (``snap.each``, ``sum``,
``interpolate_fluid``, ...), some of them more than once (a case's profiles). Gathering the pieces
once per ``each`` of each consumer streamed a million-particle snapshot four or more times from every
rank; here the consumers share the stream. Each runs in its own thread on a :class:`_View` of the
snapshot whose ``each`` only registers its piece function and waits. Once every consumer still
running waits in an ``each`` (or has returned), the driver streams the pieces once, with the union of
the columns asked for, and hands every piece to each waiting consumer's function in turn, in the
order the consumers were given. A consumer that reads the snapshot again waits for the next round,
which streams the pieces again for the consumers that asked (and for them only).

Nothing runs concurrently: the consumers and the driver hold one lock in turn (a consumer releases
it only while it waits in ``each``), so each consumer sees the same pieces in the same order as if it
had read the snapshot alone and its sums are bitwise the same; threads are only a way to suspend
ordinary code in the middle of its ``each``. Rank 0 holds one piece at a time, as before, and the
other ranks' ``serve`` answers each round as it answered each ``each``.

An exception in a consumer's piece function stops that consumer's pieces (the others still get
theirs) and is raised from its ``each``; :func:`one_pass` raises the first consumer's error, in the
order given, after every consumer has ended.
"""
import threading
import time

from solver.snapshots import Snapshot


class _ViewStream:
    """The stream of a :class:`_View`: ``each`` waits for the driver's next round."""

    def __init__(self, driver, slot):
        self.driver, self.slot = driver, slot
        self.largest_received = 0

    def each(self, names, fn):
        self.driver.wait_for_round(self.slot, names, fn)

    def ended(self, name):
        return self.driver.wait_until_ended(self.slot, name)

    def serve(self):
        raise RuntimeError("a consumer's view of a snapshot serves nothing (rank 0 only)")

    def close(self):
        """The driver closes the real stream, not a consumer."""


class _View(Snapshot):
    """The snapshot as one consumer sees it: same time, step, count; ``each`` shared."""

    def __init__(self, snap, stream):
        super().__init__(snap.time, snap.step, stream, snap.count)
        self.original = snap

    def __getitem__(self, key):
        return self.original[key]

    def ended(self, name):
        """Wait until the consumer ``name`` has returned; its exception, or None. (For a consumer
        that must not commit what another failed to write; ``name`` must read no more pieces.)"""
        return self.stream.ended(name)

    def __contains__(self, key):
        return key in self.original


class _Driver:
    def __init__(self, snap, names):
        self.snap, self.names = snap, list(names)
        self.lock = threading.Condition()
        self.waiting = {}  # slot -> (column names, piece function) of the consumers in an each
        self.answers = {}  # slot -> the error of its piece function (None) once its round is done
        self.running = len(self.names)
        self.results, self.errors = [None] * self.running, [None] * self.running
        self.seconds = [0.0] * self.running  # each consumer's own code and piece functions
        self.rounds = 0
        self.done = [False] * self.running
        self.awaiting = {}  # slot -> the consumer whose end it waits for, in ended()
        self._resumed = [None] * self.running

    # -- in a consumer's thread (holding the lock) -----------------------------------------------
    def consume(self, slot, consumer):
        with self.lock:
            self._resumed[slot] = time.perf_counter()
            try:
                self.results[slot] = consumer(_View(self.snap, _ViewStream(self, slot)))
            except BaseException as exc:  # noqa: BLE001 - raised by one_pass, in order
                self.errors[slot] = exc
            finally:
                self.seconds[slot] += time.perf_counter() - self._resumed[slot]
                self.running -= 1
                self.done[slot] = True
                self.lock.notify_all()

    def wait_for_round(self, slot, names, fn):
        self.seconds[slot] += time.perf_counter() - self._resumed[slot]
        self.waiting[slot] = (names, fn)
        self.lock.notify_all()
        self.lock.wait_for(lambda: slot in self.answers)
        self._resumed[slot] = time.perf_counter()
        error = self.answers.pop(slot)
        if error is not None:
            raise error

    def wait_until_ended(self, slot, name):
        other = self.names.index(name)
        self.seconds[slot] += time.perf_counter() - self._resumed[slot]
        self.awaiting[slot] = other
        self.lock.notify_all()
        self.lock.wait_for(lambda: self.done[other])
        del self.awaiting[slot]
        self._resumed[slot] = time.perf_counter()
        return self.errors[other]

    # -- in the driver's thread ------------------------------------------------------------------
    def run(self, consumers):
        threads = [threading.Thread(target=self.consume, args=(slot, c), daemon=True,
                                    name=f"snapshot-{self.names[slot]}")
                   for slot, c in enumerate(consumers)]
        with self.lock:
            for t in threads:
                t.start()
            while True:
                self.lock.wait_for(self._all_blocked)
                if self.running == 0:
                    break
                if not self.waiting:  # every one waits for another to end: a consumer's bug
                    raise RuntimeError("snapshot consumers wait for each other's end")
                self._round()
        for t in threads:
            t.join()

    def _all_blocked(self):
        """Every running consumer waits for a round, or for the end of one that has not ended."""
        stuck = sum(1 for other in self.awaiting.values() if not self.done[other])
        return len(self.waiting) + stuck == self.running

    def _round(self):
        batch = sorted(self.waiting.items())
        self.waiting = {}
        errors = {slot: None for slot, _ in batch}
        names = [name for _, (cols, _) in batch for name in cols]

        def fan_out(piece):
            for slot, (_, fn) in batch:
                if errors[slot] is None:
                    start = time.perf_counter()
                    try:
                        fn(piece)
                    except BaseException as exc:  # noqa: BLE001 - this consumer's pieces stop
                        errors[slot] = exc
                    self.seconds[slot] += time.perf_counter() - start

        self.rounds += 1
        try:
            self.snap.stream.each(names, fan_out)
        except BaseException as exc:  # noqa: BLE001 - a failed stream (a FileSnapshot's disk)
            errors = {slot: error or exc for slot, error in errors.items()}  # fails each waiting
        self.answers.update(errors)
        self.lock.notify_all()


def one_pass(snap, consumers):
    """Run ``consumers`` (name -> fn(snapshot)), each on a view of ``snap`` (a Snapshot on rank 0)
    whose pieces are streamed once for all of them (see the module docstring).

    Returns (results: name -> what fn returned, seconds: name -> its own time (its code and its
    piece functions), rounds: how many times the pieces were streamed). Raises the first
    consumer's exception, in the order of ``consumers``, once all of them have ended."""
    names = list(consumers)
    driver = _Driver(snap, names)
    driver.run([consumers[name] for name in names])
    for error in driver.errors:
        if error is not None:
            raise error
    return dict(zip(names, driver.results)), dict(zip(names, driver.seconds)), driver.rounds

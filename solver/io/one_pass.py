"""One pass over a snapshot's pieces for every consumer of it (the particle file, the VTKHDF step,
the fields' Shepard sums, the case's profiles), without threads.

Gathering the pieces once per consumer streamed a million-particle snapshot four or more times from
every rank; here the consumers share the stream. A consumer is called with the snapshot and is one
of two kinds:

- a generator (a writer): it asks for the pieces by yielding a request and gets the answer back
  from its ``yield``: a fold (solver/io/snapshot_folds.py: ``Each``, ``Sum``, ``Select``,
  ``Interpolation``, ...), whose ``result()`` it receives; a tuple of folds, for one round, whose
  results it receives as a tuple; or :class:`Ended` (the error of another consumer once that one
  has returned, or None), for a consumer that must not commit what another failed to write. What
  it returns is its result.
- ordinary code (a case's profiles, which reads the snapshot with ``each``, ``sum``,
  ``interpolate_fluid``, ... as it would read it alone): each of its reads is a round of the pass,
  in which the pending requests of the generators are served too.

A round streams the pieces once, with the union of the columns asked for, and hands every piece to
each fold in turn, in the order the consumers were given; then every generator served gets its
answer and goes on to its next request. The generators are started first, then the ordinary
consumers run in order; rounds go on until every consumer has ended. Each fold sees the same pieces
in the same order as if it read the snapshot alone, so its sums are bitwise the same. Rank 0 holds
one piece at a time; the other ranks' ``serve`` answers each round as it answered each ``each``.

An exception in a fold stops that consumer's pieces (the others still get theirs) and is raised in
the consumer at its ``yield`` (or from its ``each``); :func:`one_pass` raises the first consumer's
error, in the order given, after every consumer has ended.
"""
import inspect
import time

from solver.io.snapshot_folds import Each
from solver.io.snapshots import Snapshot


class Ended:
    """A request: wait until the consumer ``name`` has returned; the answer is its exception, or
    None (also when no consumer has that name)."""

    def __init__(self, name):
        self.name = name


class _Slot:
    """One consumer: its generator, what it waits for, its result, error and seconds."""

    def __init__(self, name):
        self.name, self.gen, self.request = name, None, None
        self.result, self.error, self.done, self.seconds = None, None, False, 0.0


class _Round:
    """One stream of the pieces: the folds of the consumers served, in the consumers' order."""

    def __init__(self, served):
        self.served = served  # [(slot, folds, one: the request was a single fold)]
        self.errors = {id(slot): None for slot, _, _ in served}

    def names(self):
        return [name for _, folds, _ in self.served for fold in folds for name in fold.names]

    def fan_out(self, piece):
        for slot, folds, _ in self.served:
            if self.errors[id(slot)] is None:
                start = time.perf_counter()
                try:
                    for fold in folds:
                        fold.add(piece)
                except BaseException as exc:  # noqa: BLE001 - this consumer's pieces stop
                    self.errors[id(slot)] = exc
                slot.seconds += time.perf_counter() - start


class _ViewStream:
    """The stream of a consumer's view: each ``each`` is a round of the pass."""

    def __init__(self, driver, slot):
        self.driver, self.slot = driver, slot
        self.largest_received = 0

    def each(self, names, fn):
        self.driver.read(self.slot, names, fn)

    def serve(self):
        raise RuntimeError("a consumer's view of a snapshot serves nothing (rank 0 only)")

    def close(self):
        """The driver closes the real stream, not a consumer."""


class _View(Snapshot):
    """The snapshot as one consumer sees it: same time, step, count; its reads are rounds."""

    def __init__(self, snap, stream):
        super().__init__(snap.time, snap.step, stream, snap.count)
        self.original = snap

    def __getitem__(self, key):
        return self.original[key]

    def __contains__(self, key):
        return key in self.original


class _Driver:
    def __init__(self, snap, names):
        self.snap, self.slots = snap, [_Slot(name) for name in names]
        self.by_name = {slot.name: slot for slot in self.slots}
        self.rounds = 0

    def run(self, consumers):
        ordinary = []
        for slot, consumer in zip(self.slots, consumers):
            if inspect.isgeneratorfunction(consumer):
                slot.gen = consumer(_View(self.snap, _ViewStream(self, slot)))
                self._advance(slot, None, None)
            else:
                ordinary.append((slot, consumer))
        for slot, consumer in ordinary:
            self._call(slot, consumer)
        while self._pending():
            self._round()
        stuck = [slot.name for slot in self.slots if not slot.done]
        if stuck:  # every one left waits for another's end: a consumer's bug
            raise RuntimeError(f"snapshot consumers {stuck} wait for each other's end")

    # -- the generators --------------------------------------------------------------------------
    def _advance(self, slot, answer, error):
        """Send ``answer`` (or throw ``error``) into the generator; keep its next request."""
        start = time.perf_counter()
        try:
            while True:
                request = slot.gen.throw(error) if error is not None else slot.gen.send(answer)
                error = None
                if not isinstance(request, Ended):
                    break
                other = self.by_name.get(request.name)
                if other is not None and not other.done:
                    break  # answered when ``other`` ends
                answer = None if other is None else other.error
        except StopIteration as stop:
            self._end(slot, stop.value, None, start)
            return
        except BaseException as exc:  # noqa: BLE001 - raised by one_pass, in order
            self._end(slot, None, exc, start)
            return
        slot.request = request
        slot.seconds += time.perf_counter() - start

    def _end(self, slot, result, error, start):
        slot.seconds += time.perf_counter() - start
        slot.result, slot.error, slot.request = result, error, None
        self._release(slot)

    def _release(self, slot):
        """``slot`` has ended: answer the consumers that wait for its end."""
        slot.done = True
        for other in self.slots:
            if isinstance(other.request, Ended) and other.request.name == slot.name:
                other.request = None
                self._advance(other, slot.error, None)

    def _pending(self):
        return any(slot.request is not None and not isinstance(slot.request, Ended)
                   for slot in self.slots)

    def _round(self, reader=None, fold=None):
        """Stream the pieces once to every pending fold request (and ``fold``, the read of the
        consumer ``reader`` in its ``each``); then answer the generators served. Returns the
        round's errors (id(slot) -> exception or None)."""
        served, answered = [], []
        for slot in self.slots:
            request = slot.request
            if slot is reader:
                served.append((slot, (fold,), True))
            elif request is not None and not isinstance(request, Ended):
                one = not isinstance(request, tuple)
                served.append((slot, (request,) if one else request, one))
                answered.append(served[-1])
                slot.request = None  # taken: a read nested in an answer below is a round of its own
        current = _Round(served)
        self.rounds += 1
        try:
            self.snap.stream.each(current.names(), current.fan_out)
        except BaseException as exc:  # noqa: BLE001 - a failed stream (a FileSnapshot's disk)
            current.errors = {key: error or exc for key, error in current.errors.items()}
        for slot, folds, one in answered:
            error, answer = current.errors[id(slot)], None
            if error is None:
                try:
                    results = tuple(f.result() for f in folds)
                    answer = results[0] if one else results
                except BaseException as exc:  # noqa: BLE001 - thrown into its consumer
                    error = exc
            self._advance(slot, answer, error)
        return current.errors

    # -- the ordinary consumers --------------------------------------------------------------------
    def _call(self, slot, consumer):
        start, others = time.perf_counter(), self._others(slot)
        try:
            slot.result = consumer(_View(self.snap, _ViewStream(self, slot)))
        except BaseException as exc:  # noqa: BLE001 - raised by one_pass, in order
            slot.error = exc
        slot.seconds += time.perf_counter() - start - (self._others(slot) - others)
        self._release(slot)

    def _others(self, slot):
        return sum(s.seconds for s in self.slots if s is not slot)

    def read(self, slot, names, fn):
        """A consumer's ``each``: one round, with every pending request."""
        before = slot.seconds
        error = self._round(slot, Each(names, fn))[id(slot)]
        if slot.gen is None:
            slot.seconds = before  # an ordinary consumer's pieces are inside its call's time
        if error is not None:
            raise error


def one_pass(snap, consumers):
    """Run ``consumers`` (name -> fn(snapshot): a generator function or ordinary code), each on a
    view of ``snap`` (a Snapshot on rank 0) whose pieces are streamed once for all of them (see the
    module docstring).

    Returns (results: name -> what fn returned, seconds: name -> its own time (its code and its
    folds), rounds: how many times the pieces were streamed). Raises the first consumer's
    exception, in the order of ``consumers``, once all of them have ended."""
    names = list(consumers)
    driver = _Driver(snap, names)
    driver.run([consumers[name] for name in names])
    for slot in driver.slots:
        if slot.error is not None:
            raise slot.error
    return ({slot.name: slot.result for slot in driver.slots},
            {slot.name: slot.seconds for slot in driver.slots}, driver.rounds)

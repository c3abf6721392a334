"""One pass over a snapshot's pieces feeds every consumer (solver/io/one_pass.py): the pieces are
streamed once for all (generators yielding folds, and ordinary code whose reads are rounds), each
consumer's results are bitwise what it computes reading the snapshot alone, a consumer that reads
again gets another round, and errors stay with their consumer."""
import numpy as np
import pytest

from solver.io.one_pass import Ended, one_pass
from solver.io.snapshot_folds import Each, Interpolation, Max, Select, Sum
from solver.io.snapshots import of_columns


def _snapshot(n=1000, piece_rows=64, seed=3):
    rng = np.random.default_rng(seed)
    columns = {"id": rng.permutation(n), "kind": np.zeros(n, dtype=np.int8),
               "position": rng.random((n, 2)), "velocity": rng.standard_normal((n, 2)),
               "density": 1000 + rng.random(n), "pressure": rng.standard_normal(n),
               "mass": np.full(n, 1e-4)}
    snap = of_columns(columns, time=0.5, step=7)
    snap.stream.piece_rows = piece_rows
    snap.stream.pieces = -(-n // piece_rows)
    calls = []
    real = snap.stream.each
    snap.stream.each = lambda names, fn: (calls.append(tuple(names)), real(names, fn))[1]
    return snap, calls


GRID = np.linspace(0.05, 0.95, 7)


def _ids(s):
    return (yield Select(lambda p: p["id"] % 7 == 0, ["velocity"]))


def _momentum(s):
    return (yield Sum(lambda p: (p["mass"][:, None] * p["velocity"]).sum(axis=0), ["mass", "velocity"]))


def _fields(s):
    return (yield Interpolation(None, 1, 0.05, axes=(GRID, GRID)))


def _twice(s):
    peak = yield Max(lambda p: p["pressure"].max(), ["pressure"])
    return peak, (yield Sum(lambda p: p["density"].sum(), ["density"]))


def _together(s):
    return (yield (Max(lambda p: p["density"].max(), ["density"]), Sum(lambda p: p["mass"].sum(), ["mass"])))


def _ordinary(s):  # ordinary code: its read is a round of the pass
    return s.sum(lambda p: p["position"].sum(axis=0), ["position"])


def _consumers():
    return {"ids": _ids, "momentum": _momentum, "fields": _fields, "twice": _twice,
            "together": _together, "ordinary": _ordinary}


def _alone():
    """Each consumer's result, reading a snapshot alone."""
    grid = GRID
    return {
        "ids": lambda s: s.select(lambda p: p["id"] % 7 == 0, ["velocity"]),
        "momentum": lambda s: s.sum(lambda p: (p["mass"][:, None] * p["velocity"]).sum(axis=0),
                                    ["mass", "velocity"]),
        "fields": lambda s: s.interpolate_fluid(None, 1, 0.05, axes=(grid, grid)),
        "twice": lambda s: (s.max(lambda p: p["pressure"].max(), ["pressure"]),
                            s.sum(lambda p: p["density"].sum(), ["density"])),
        "together": lambda s: (s.max(lambda p: p["density"].max(), ["density"]),
                               s.sum(lambda p: p["mass"].sum(), ["mass"])),
        "ordinary": lambda s: s.sum(lambda p: p["position"].sum(axis=0), ["position"]),
    }


def test_every_consumer_gets_the_pieces_of_one_stream_and_the_results_of_reading_alone():
    snap, calls = _snapshot()
    results, seconds, rounds = one_pass(snap, _consumers())
    assert rounds == 2 and len(calls) == 2  # "twice" reads again; the others once, together
    assert set(calls[0]) >= {"id", "velocity", "mass", "pressure", "position", "kind"}
    assert set(seconds) == set(_consumers()) and all(s >= 0 for s in seconds.values())
    for name, consumer in _alone().items():
        alone, _ = _snapshot()
        expected = consumer(alone)
        got = results[name]
        if isinstance(expected, dict):
            for key in expected:
                np.testing.assert_array_equal(got[key], expected[key])  # bitwise
        else:
            for a, b in zip(np.atleast_1d(got), np.atleast_1d(expected)):
                np.testing.assert_array_equal(a, b)


def test_an_error_stays_with_its_consumer_and_the_first_is_raised_after_all_ended():
    snap, _ = _snapshot()
    seen, caught = [], []

    def fails(s):
        yield Each(["id"], lambda piece: 1 / 0 if piece["id"][0] >= 128 else None)

    def counts(s):
        yield Each(["id"], lambda piece: seen.append(len(piece["id"])))
        return sum(seen)

    def waits(s):
        caught.append((yield Ended("fails")))

    with pytest.raises(ZeroDivisionError):
        one_pass(snap, {"fails": fails, "counts": counts, "waits": waits})
    assert sum(seen) == 1000  # the other consumer still got every piece
    assert isinstance(caught[0], ZeroDivisionError)  # and the one waiting saw the error


def test_an_error_is_raised_at_the_consumers_yield():
    snap, _ = _snapshot()

    def recovers(s):
        try:
            yield Each(["id"], lambda piece: 1 / 0)
        except ZeroDivisionError:
            return "recovered"

    results, _, _ = one_pass(snap, {"recovers": recovers})
    assert results["recovers"] == "recovered"


def test_a_consumer_may_wait_for_another_to_end():
    snap, _ = _snapshot()
    order = []

    def first(s):
        yield Each(["id"], lambda piece: None)
        order.append("first")

    def second(s):
        yield Each(["id"], lambda piece: None)
        error = yield Ended("first")
        order.append("second")
        return error

    results, _, rounds = one_pass(snap, {"second": second, "first": first})
    assert order == ["first", "second"] and results["second"] is None and rounds == 1


def test_consumers_that_wait_for_each_other_are_refused():
    snap, _ = _snapshot()

    def a(s):
        yield Ended("b")

    def b(s):
        yield Ended("a")

    with pytest.raises(RuntimeError, match="wait for each other"):
        one_pass(snap, {"a": a, "b": b})

"""One pass over a snapshot's pieces feeds every consumer (solver/one_pass.py): the pieces are
streamed once for all, each consumer's results are bitwise what it computes reading the snapshot
alone, a consumer that reads again gets another round, and errors stay with their consumer."""
import numpy as np
import pytest

from solver.one_pass import one_pass
from solver.snapshots import of_columns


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


def _consumers():
    grid = np.linspace(0.05, 0.95, 7)
    return {
        "ids": lambda s: s.select(lambda p: p["id"] % 7 == 0, ["velocity"]),
        "momentum": lambda s: s.sum(lambda p: (p["mass"][:, None] * p["velocity"]).sum(axis=0),
                                    ["mass", "velocity"]),
        "fields": lambda s: s.interpolate_fluid(None, 1, 0.05, axes=(grid, grid)),
        "twice": lambda s: (s.max(lambda p: p["pressure"].max(), ["pressure"]),
                            s.sum(lambda p: p["density"].sum(), ["density"])),
    }


def test_every_consumer_gets_the_pieces_of_one_stream_and_the_results_of_reading_alone():
    snap, calls = _snapshot()
    results, seconds, rounds = one_pass(snap, _consumers())
    assert rounds == 2 and len(calls) == 2  # "twice" reads again; the others once, together
    assert set(calls[0]) >= {"id", "velocity", "mass", "pressure", "position", "kind"}
    assert set(seconds) == set(_consumers()) and all(s >= 0 for s in seconds.values())
    for name, consumer in _consumers().items():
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
    seen = []

    def fails(s):
        s.each(["id"], lambda piece: 1 / 0 if piece["id"][0] >= 128 else None)

    def counts(s):
        s.each(["id"], lambda piece: seen.append(len(piece["id"])))
        return sum(seen)

    def waits(s):
        return s.ended("fails")

    with pytest.raises(ZeroDivisionError):
        one_pass(snap, {"fails": fails, "counts": counts, "waits": waits})
    assert sum(seen) == 1000  # the other consumer still got every piece


def test_a_consumer_may_wait_for_another_to_end():
    snap, _ = _snapshot()
    order = []

    def first(s):
        s.each(["id"], lambda piece: None)
        order.append("first")

    def second(s):
        s.each(["id"], lambda piece: None)
        error = s.ended("first")
        order.append("second")
        return error

    results, _, rounds = one_pass(snap, {"second": second, "first": first})
    assert order == ["first", "second"] and results["second"] is None and rounds == 1

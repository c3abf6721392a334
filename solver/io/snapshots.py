"""A snapshot as the outputs and the cases read it: its rows come in bounded pieces, in id order.

No process holds a whole snapshot. :meth:`Snapshot.each` hands the consumer the rows piece by
piece (solver/parallel/pieces.py: at most ``PIECE_ROWS`` rows, merged from every rank on rank 0),
and what the outputs and the cases need is built on it:

- ``interpolate_fluid(points, kernel_id, h, domain, names)``: the Shepard interpolation of the
  fluid (solver/io/fields.py) at the points, its sums accumulated piece by piece
  (solver/numerics/interpolation.py ``ShepardSums``);
- ``sum(fn, names)``: the sum over the pieces of ``fn(piece)`` (an array), added in piece order;
- ``max(fn, names)``: the same with the elementwise maximum;
- ``select(fn, names)``: the rows where ``fn(piece)`` is True, for small subsets (e.g. the wall
  particles of a cylinder and the fluid next to them).

Every piece is the same whatever the rank count, and so is every such result: bitwise the same on
1, 2 or 3 ranks and when computed again from the snapshot's file (:class:`FileSnapshot`, used for
the summary's figures and on resume). The results are on rank 0 only: the outputs and the case's
``profiles`` run there, while the other ranks :meth:`serve` the pieces until rank 0 ``close``\\ s.

A dict of whole columns (the tests' snapshots) is wrapped by :func:`as_snapshot` and gives the same
pieces; ``snap["time"]`` and ``snap["step"]`` work on every kind.
"""
import h5py
import numpy as np

from solver.parallel.pieces import PieceStream, Rows
from solver.io.particle_files import COLUMNS
from solver.io.snapshot_folds import Interpolation, Max, Select, Sum

# (snapshot key) of every column, in the order of solver/io/particle_files.py COLUMNS
COLUMN_KEYS = ("id", "kind", "position", "velocity", "density", "pressure", "mass", "h")


class Snapshot:
    """One output time: ``time``, ``step``, ``count`` (rows on every rank) and its pieces."""

    def __init__(self, time, step, stream, count):
        self.time, self.step, self.stream, self.count = float(time), int(step), stream, int(count)

    def __getitem__(self, key):
        if key == "time":
            return self.time
        if key == "step":
            return self.step
        raise KeyError(f"{key!r}: a snapshot's columns come in pieces (each, sum, select, "
                       "interpolate_fluid); see solver/io/snapshots.py")

    def each(self, names, fn):
        """fn(piece) for every piece, in id order (rank 0); ``piece``: key -> rows, 'id' included."""
        self.stream.each(names, fn)

    def serve(self):
        """On the ranks other than 0: send the pieces rank 0 asks for until it closes."""
        self.stream.serve()

    def close(self):
        self.stream.close()

    # -- built on each (solver/io/snapshot_folds.py) -----------------------------------------------
    def fold(self, fold):
        """Run one fold over the pieces (a snapshot pass yields its folds instead); its result."""
        self.each(fold.names, fold.add)
        return fold.result()

    def sum(self, fn, names):
        """sum over the pieces of np.asarray(fn(piece)), in piece order."""
        return self.fold(Sum(fn, names))

    def max(self, fn, names):
        """Elementwise maximum over the pieces of fn(piece)."""
        return self.fold(Max(fn, names))

    def select(self, fn, names):
        """The rows (key -> array, sorted by id) where fn(piece) is True."""
        return self.fold(Select(fn, names))

    def interpolate_fluid(self, points, kernel_id, h, domain=None, names=("u", "v", "p", "rho"),
                          axes=None):
        """Fields ``names`` (of u, v, p, rho) of the fluid particles at ``points`` (M, 2), Shepard-
        normalised (solver/io/fields.py): dict name -> (M,); NaN where no fluid particle is in reach.
        ``axes`` (xs, ys): the points are np.meshgrid(xs, ys), raveled (a faster sum, the same)."""
        return self.fold(Interpolation(points, kernel_id, h, domain, names, axes))


class DictSnapshot(Snapshot):
    """A snapshot dict of whole columns sorted by id (one process); its columns stay readable."""

    def __init__(self, snap):
        self.arrays = snap
        columns = {key: np.asarray(snap[key]) for key in COLUMN_KEYS if key in snap}
        if not columns:
            raise ValueError("snapshot has no columns")
        n = len(next(iter(columns.values())))
        if "id" not in columns:  # a partial snapshot (a test's): its rows in order
            columns["id"] = np.arange(n)
        ids = columns["id"]
        if any(len(a) != n for a in columns.values()) or (n > 1 and not np.all(np.diff(ids) > 0)):
            raise ValueError("snapshot columns must have one row per particle, sorted by id")
        super().__init__(snap["time"], snap.get("step", 0), PieceStream(Rows(columns, ids)), n)

    def __getitem__(self, key):
        return self.arrays[key]

    def __contains__(self, key):
        return key in self.arrays


def as_snapshot(snap):
    """A Snapshot as it is, a dict of whole columns wrapped (:class:`DictSnapshot`)."""
    return snap if isinstance(snap, Snapshot) else DictSnapshot(snap)


def of_columns(columns, time=0.0, step=0):
    """A Snapshot of a dict of whole columns (one process; 'id' among them, any order)."""
    columns = {key: np.asarray(a) for key, a in columns.items()}
    return Snapshot(time, step, PieceStream(Rows(columns, columns["id"])), len(columns["id"]))


def of_model(model, time, step, piece_rows=None):
    """The model's particles at this moment, on every rank (collective; no rows copied): rank 0
    consumes the pieces, the other ranks ``serve`` them."""
    n, p = model.n_own, model.p
    columns = {"id": p.id[:n], "kind": p.kind[:n], "position": p.x[:n], "velocity": p.v[:n],
               "density": p.rho[:n], "pressure": p.p[:n], "mass": p.m[:n], "h": p.h[:n]}
    return of_rows(columns, model.halo, time, step, piece_rows)


def of_rows(columns, halo, time, step, piece_rows=None):
    """A Snapshot of the named owned columns of every rank (``halo``: its comm under MPI)."""
    comm = halo.comm if halo.size > 1 else None
    stream = PieceStream(Rows(columns, columns["id"]), comm, piece_rows)
    return Snapshot(time, step, stream, halo.sum(len(columns["id"])))


class FileSnapshot(Snapshot):
    """A snapshot read from its file (particles/NNNNNN.h5) a piece at a time."""

    def __init__(self, path):
        self.path = path
        self.datasets = {key: name for key, name, *_ in COLUMNS}
        with h5py.File(path, "r") as f:
            time, step = float(f.attrs["time"]), int(f.attrs["step"])
            ids = f["id"][...]
        super().__init__(time, step, _FileStream(path, self.datasets, ids), len(ids))


class _FileStream(PieceStream):
    """The pieces of a snapshot file: row slices, since its rows are sorted by id. (It holds no
    reference to its snapshot: a cycle would keep each file's ids alive until a garbage
    collection, 24 MB a snapshot at a million particles, and a summary window reads dozens.)"""

    def __init__(self, path, datasets, ids):
        super().__init__(Rows({"id": ids}, ids))
        self.path, self.datasets = path, datasets

    def each(self, names, fn):
        names = tuple(dict.fromkeys(("id", *names)))
        ids = self.rows.ids
        with h5py.File(self.path, "r") as f:
            for k in range(self.pieces):
                a, b = np.searchsorted(ids, [k * self.piece_rows, (k + 1) * self.piece_rows])
                fn({key: f[self.datasets[key]][a:b] for key in names})

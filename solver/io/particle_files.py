"""particles.h5: one small HDF5 file per snapshot, joined by an index file.

Each snapshot is written once, to ``particles/<n>.h5`` (n zero-padded to six digits), under a
temporary name first and then renamed: a snapshot file is complete or absent, and writing snapshot n
costs the same whatever came before. ``particles.h5`` is the index: the run's attributes and one
HDF5 external link ``snapshots/<n>`` -> ``particles/<n>.h5:/`` per snapshot, so that
``h5py.File("particles.h5")["snapshots/000012/position"]`` reads the snapshot as if it were inside
(HDF5 resolves the links relative to the index file's folder; keep ``particles/`` beside it). The
index holds a few hundred bytes per snapshot and is rewritten atomically after each one, so a
reader that opens it at any moment sees every completed snapshot and nothing half-written, and an
interrupted run leaves readable files.

Why not one growing file: appending in place to one HDF5 file is not crash-safe (a kill during the
write can leave its metadata unreadable, and every snapshot with it), SWMR forbids adding groups
and leaves a consistency flag that ordinary readers refuse after a crash, and republishing a whole
file per snapshot costs O(S^2) bytes over S snapshots.
"""
from pathlib import Path

import h5py
import numpy as np

from solver.io.snapshot_folds import Each
from solver.io.writers.atomic import atomic_steps, atomic_write

INDEX, FOLDER = "particles.h5", "particles"
FORMAT_VERSION = 2
# (snapshot key, dataset name, dtype, trailing shape, units), in the order written.
COLUMNS = (
    ("id", "id", np.int64, (), "1"),
    ("kind", "kind", np.int8, (), "1"),
    ("position", "position", np.float64, (2,), "m"),
    ("velocity", "velocity", np.float64, (2,), "m/s"),
    ("density", "density", np.float64, (), "kg/m^3"),
    ("pressure", "pressure", np.float64, (), "Pa"),
    ("mass", "mass", np.float64, (), "kg"),
    ("h", "smoothing_length", np.float64, (), "m"),
)


def snapshot_name(index):
    return f"{index:06d}"


class ParticleFiles:
    """The per-snapshot files and the index of one output folder."""

    def __init__(self, directory, attrs):
        self.dir = Path(directory)
        self.folder = self.dir / FOLDER
        self.attrs = dict(attrs)
        self.count = 0

    def start(self, keep=0):
        """Begin (``keep`` = 0: remove any earlier run's snapshots) or continue after the first
        ``keep`` snapshots (a resumed run: later ones are removed)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        for path in self.folder.glob("*.h5"):
            if not path.stem.isdigit() or int(path.stem) >= keep:
                path.unlink()
        for stale in self.folder.glob(".*.tmp"):
            stale.unlink()
        missing = [k for k in range(keep) if not self.path(k).exists()]
        if missing:
            raise ValueError(f"snapshot {snapshot_name(missing[0])} of the run to resume is missing "
                             f"from {self.folder}")
        self.count = keep
        self._write_index()

    def path(self, index):
        return self.folder / f"{snapshot_name(index)}.h5"

    def append(self, snap):
        """Write the next snapshot file (``snap``: solver.io.snapshots.Snapshot), then republish the
        index; returns the snapshot's number. A generator of a snapshot pass (solver/io/one_pass.py):
        it yields the fold that takes the rows."""
        index = self.count
        yield from atomic_steps(self.path(index), lambda tmp: self._write_snapshot(tmp, snap))
        self.count += 1
        try:
            self._write_index()
        except BaseException:
            self.count -= 1
            self.path(index).unlink(missing_ok=True)
            raise
        return index

    def _write_snapshot(self, tmp, snap):
        """The snapshot file, filled piece by piece (solver/io/snapshots.py): each piece is the next
        rows of every dataset, so no process holds more than a piece of the other ranks' rows."""
        with h5py.File(tmp, "w") as f:
            f.attrs["time"] = np.float64(snap["time"])
            f.attrs["step"] = np.int64(snap["step"])
            sink = PieceWriter(f, snap.count)
            yield Each([key for key, *_ in COLUMNS], sink.write)
            sink.check_complete()

    def _write_index(self):
        def write(tmp):
            with h5py.File(tmp, "w") as f:
                for key, value in self.attrs.items():
                    f.attrs[key] = value
                f.attrs["format_version"] = FORMAT_VERSION
                group = f.create_group("snapshots")
                for k in range(self.count):
                    group[snapshot_name(k)] = h5py.ExternalLink(f"{FOLDER}/{snapshot_name(k)}.h5", "/")

        atomic_write(self.dir / INDEX, write)


def write_rows(dataset, key, start, piece):
    """Rows start.. of one snapshot dataset from the column ``key`` of a piece."""
    data = np.asarray(piece[key], dtype=dataset.dtype)
    dataset[start:start + len(data)] = data


class PieceWriter:
    """The datasets of one snapshot file, created at their full size and filled a piece at a time
    (contiguous layout, as one write would leave them); checks the rows come sorted by id."""

    def __init__(self, f, count):
        self.datasets = {}
        for key, name, dtype, shape, units in COLUMNS:
            self.datasets[key] = f.create_dataset(name, shape=(count, *shape), dtype=dtype)
            self.datasets[key].attrs["units"] = units
        self.count, self.rows, self.last = count, 0, None

    def write(self, piece):
        ids = np.asarray(piece["id"])
        n = len(ids)
        if n == 0:
            return
        if (self.last is not None and ids[0] <= self.last) or (n > 1 and not np.all(np.diff(ids) > 0)):
            raise ValueError("snapshot rows must be sorted by id, without repeats")
        if self.rows + n > self.count:
            raise ValueError(f"snapshot has more rows than its count {self.count}")
        for key, ds in self.datasets.items():
            write_rows(ds, key, self.rows, piece)
        self.rows, self.last = self.rows + n, ids[-1]

    def check_complete(self):
        if self.rows != self.count:
            raise ValueError(f"snapshot gave {self.rows} rows, not its count {self.count}")


def read_snapshot(path):
    """A snapshot dict (the keys of ``COLUMNS``, plus time and step) from a snapshot file."""
    with h5py.File(path, "r") as f:
        snap = {"time": float(f.attrs["time"]), "step": int(f.attrs["step"])}
        for key, name, *_ in COLUMNS:
            snap[key] = f[name][...]
    return snap


def read_snapshot_time(path):
    with h5py.File(path, "r") as f:
        return float(f.attrs["time"])


def snapshot_files(directory):
    """The snapshot files of an output folder, in order."""
    folder = Path(directory) / FOLDER
    return sorted((p for p in folder.glob("*.h5") if p.stem.isdigit()), key=lambda p: int(p.stem))

"""particles.vtkhdf: the particles as a time series of points for ParaView (VTKHDF 2.0, PolyData).

VTKHDF is VTK's HDF5 layout (https://docs.vtk.org/en/latest/vtk_file_formats/vtkhdf_file_format/);
ParaView 5.12 or newer opens it as points with every field, time as animation steps (its reader,
vtkHDFReader, read temporal PolyData from VTK 9.3 on; tested with the vtk 9.7 wheel). One part per
step; points are (x, y, 0); point data ``id``, ``kind``, ``velocity`` (3 components, w = 0),
``density``, ``pressure``, ``mass``, ``smoothing_length``. Each vertex is a cell (``Vertices``);
their topology is written once and every step points at it through ``Steps/CellOffsets`` = 0.

Appending a step writes that step's rows only (the datasets are chunked and grow along their first
axis). The file is opened, appended to and closed at each snapshot; a kill in the middle of an
append can damage this file (never particles.h5, whose snapshots are separate files): a resumed run
rewrites it from particles.h5.
"""
import h5py
import numpy as np

from solver.io.snapshot_folds import Each

TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")
POINT_DATA = (("id", "id", np.int64, 1), ("kind", "kind", np.int8, 1),
              ("velocity", "velocity", np.float64, 3), ("density", "density", np.float64, 1),
              ("pressure", "pressure", np.float64, 1), ("mass", "mass", np.float64, 1),
              ("h", "smoothing_length", np.float64, 1))
NAME = "particles.vtkhdf"
CHUNK_CACHE = 4 * 2**20  # bytes per dataset: the two chunks a piece straddles (1.5 MiB each at most)


def _grow(dataset, values):
    values = np.asarray(values, dtype=dataset.dtype)
    n = dataset.shape[0]
    dataset.resize(n + values.shape[0], axis=0)
    dataset[n:] = values


def _series(group, name, width, dtype, rows=256):
    """A dataset that grows along its first axis, in chunks of ``rows`` rows (HDF5 allocates whole
    chunks: one snapshot's rows for the point arrays, a few hundred steps for the per-step ones)."""
    shape = (width,) if width > 1 else ()
    return group.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape), dtype=dtype,
                                chunks=(max(1, int(rows)), *shape))


def create(path, n_points, attrs=None):
    """An empty temporal PolyData file for ``n_points`` particles."""
    with h5py.File(path, "w") as f:
        for key, value in (attrs or {}).items():
            f.attrs[key] = value  # outside /VTKHDF: ignored by VTK, kept for people
        g = f.create_group("VTKHDF")
        g.attrs["Version"] = np.array([2, 0], dtype=np.int64)
        kind = b"PolyData"
        g.attrs.create("Type", kind, dtype=h5py.string_dtype("ascii", len(kind)))
        _series(g, "NumberOfPoints", 1, np.int64)
        rows = min(max(n_points, 1), 65536)
        _series(g, "Points", 3, np.float64, rows)
        for topology in TOPOLOGIES:
            t = g.create_group(topology)
            for name in ("NumberOfConnectivityIds", "NumberOfCells"):
                _series(t, name, 1, np.int64)
            for name in ("Offsets", "Connectivity"):
                _series(t, name, 1, np.int64, rows if topology == "Vertices" else 1)
        _grow(g["Vertices/Offsets"], np.arange(n_points + 1))
        _grow(g["Vertices/Connectivity"], np.arange(n_points))
        for topology in TOPOLOGIES[1:]:
            _grow(g[f"{topology}/Offsets"], [0])
        data = g.create_group("PointData")
        steps = g.create_group("Steps")
        steps.attrs["NSteps"] = np.int64(0)
        offsets = steps.create_group("PointDataOffsets")
        for _, name, dtype, width in POINT_DATA:
            _series(data, name, width, dtype, rows)
            _series(offsets, name, 1, np.int64)
        _series(steps, "Values", 1, np.float64)
        for name in ("PartOffsets", "NumberOfParts", "PointOffsets"):
            _series(steps, name, 1, np.int64)
        for name in ("CellOffsets", "ConnectivityIdOffsets"):
            _series(steps, name, 4, np.int64)


def append(path, snap, after=None):
    """Add one step (``snap``: solver.io.snapshots.Snapshot) at the snapshot's time, its rows written
    a piece at a time; the step's entries in ``Steps`` come last, so a step that failed half-way
    is not one VTK reads. A generator of a snapshot pass (solver/io/one_pass.py): it yields the fold
    that takes the rows, then ``after`` (a one_pass.Ended request, or None): when the consumer
    it names failed, the step is left out (OSError)."""
    n = snap.count
    with h5py.File(path, "a", rdcc_nbytes=CHUNK_CACHE) as f:
        g = f["VTKHDF"]
        steps = g["Steps"]
        k = int(steps.attrs["NSteps"])
        first_point = g["Points"].shape[0]
        data_offsets = {name: g[f"PointData/{name}"].shape[0] for _, name, *_ in POINT_DATA}
        targets = [(g["Points"], "position", 3)] + [(g[f"PointData/{name}"], key, width)
                                                  for key, name, _, width in POINT_DATA]
        starts = [ds.shape[0] for ds, *_ in targets]
        for ds, _, _ in targets:
            ds.resize(ds.shape[0] + n, axis=0)
        done = [0]

        def write(piece):
            m = len(piece["id"])
            for (ds, key, width), start in zip(targets, starts):
                values = np.asarray(piece[key], dtype=ds.dtype)
                if width == 3:
                    values = np.column_stack([values, np.zeros(m)])
                ds[start + done[0]:start + done[0] + m] = values
            done[0] += m

        yield Each([key for _, key, _ in targets], write)
        if done[0] != n:
            raise ValueError(f"snapshot gave {done[0]} rows, not its count {n}")
        if after is not None and (yield after) is not None:
            raise OSError(f"the snapshot's {after.name} file was not written; its VTKHDF step is left out")
        _grow(g["NumberOfPoints"], [n])
        for topology in TOPOLOGIES:
            cells = n if topology == "Vertices" else 0
            _grow(g[f"{topology}/NumberOfCells"], [cells])
            _grow(g[f"{topology}/NumberOfConnectivityIds"], [cells])
        for _, name, _, _ in POINT_DATA:
            _grow(steps[f"PointDataOffsets/{name}"], [data_offsets[name]])
        _grow(steps["Values"], [float(snap["time"])])
        _grow(steps["PartOffsets"], [k])
        _grow(steps["NumberOfParts"], [1])
        _grow(steps["PointOffsets"], [first_point])
        _grow(steps["CellOffsets"], [[0, 0, 0, 0]])
        _grow(steps["ConnectivityIdOffsets"], [[0, 0, 0, 0]])
        steps.attrs["NSteps"] = np.int64(k + 1)

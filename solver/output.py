"""The run's output files: one writer, :class:`Outputs`, and the contract it keeps (format version 2).

Every file below lies in the output directory DIR. SI units throughout unless a name says otherwise.
Appending a snapshot writes that snapshot only: the bytes written per snapshot do not grow with the
number of snapshots before it. The writer receives the rows in bounded pieces in id order
(solver/snapshots.py), never a whole snapshot.

``particles.h5`` (HDF5, h5py) - every particle at every output time (``solver/particle_files.py``).
    Root attributes: ``parameters`` (JSON string of every resolved parameter), ``version`` (solver
    version string), ``format_version`` (2), ``case`` (the case's name), ``smoothing_length`` (h0, m)
    and ``particle_spacing`` (dx, m).
    One group ``snapshots/<n>`` per output time, n = 0, 1, 2, ... zero-padded to six digits
    (``snapshots/000000``), so lexical order is time order: an HDF5 external link to the snapshot's
    own file ``particles/<n>.h5`` (keep the folder beside particles.h5; h5py follows the links).
    Group attributes: ``time`` (s, float64) and ``step`` (int64). Datasets, one row per particle,
    rows sorted by ``id``: ``id`` (N,) int64; ``kind`` (N,) int8, 0 fluid, 1 wall; ``position``
    (N, 2) m; ``velocity`` (N, 2) m/s; ``density`` (N,) kg/m^3; ``pressure`` (N,) Pa; ``mass`` (N,)
    kg per unit depth; ``smoothing_length`` (N,) m; all float64 except id and kind. Each dataset
    carries a ``units`` attribute. The first snapshot is at t = 0 and the last at the end of the run.

``particles.vtkhdf`` (VTKHDF 2.0 temporal PolyData, ``solver/vtkhdf.py``) - the same snapshots as
    points for ParaView 5.12+ (File > Open; time steps are the output times).

``fields.nc`` (NetCDF4/HDF5, open with ``xarray.open_dataset(path, engine="h5netcdf")``) - the fluid
    on a regular grid. Dims (time, y, x), ``time`` unlimited; variables ``u``, ``v`` (m/s), ``p``
    (Pa), ``rho`` (kg/m^3), each with ``units`` and ``long_name``; coordinates ``time`` (s), ``y``,
    ``x`` (m). Values are SPH interpolations (Shepard-normalised, volumes m/rho, the run's kernel and
    h0) of the FLUID particles only, summed particle by particle in id order (bitwise the same on
    any rank count). Grid: ``fields_resolution`` points across ``length`` (0: the
    particle ``resolution``), cell-centred over the case's fluid region (one period along a periodic
    axis, periodic images included; see ``solver/fields.py``). A grid point with no fluid particle
    within 2h holds NaN. Global attributes: ``parameters`` (JSON), ``case``, ``version``,
    ``kernel_id`` (0 cubic spline, 1 Wendland C2), ``smoothing_length`` (h0, m), ``particle_spacing``
    (dx, m).

``profiles.nc`` (NetCDF4, same engine, ``time`` unlimited) - the case's diagnostics with their
    reference beside them: the variables and attributes that the case module documents (``wcsph
    cases`` lists the cases; e.g. ``solver/cases/poiseuille.py``: layer-mean u(y), the exact
    solution, the max error at every output time). Global attributes as in fields.nc.

``summary.json`` - the run's summary as the solver builds it (steps, simulated time, wall seconds,
    particle count, particle steps per second, density range, the case's figures of merit), plus
    ``files``: the names of every file written in DIR.

``checkpoint.h5`` - what `wcsph run --resume DIR` continues from (``solver/checkpoint.py``).

PNG figures (written by ``finish``): the case's (``Case.plots``), e.g. ``cavity_centrelines.png``.

Atomicity: a snapshot file, the particles.h5 index, the first write of each NetCDF file, the PNGs,
the checkpoint and summary.json are first written under a hidden temporary name in their folder
(``.<name>.tmp``) and then moved onto the final name with ``os.replace``, so a final name never holds
a half-written file. The NetCDF and VTKHDF files grow in place (opened, appended, closed at each
snapshot): a reader sees every completed snapshot while the run goes on; a kill in the middle of an
append can damage them, and `--resume` rewrites them from the particle snapshots.
"""
import json
import math
import os
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from solver import vtkhdf
from solver.fields import fields_dataset, grid_fields
from solver.particle_files import COLUMNS, INDEX as PARTICLES, ParticleFiles
from solver.timeseries import TimeSeriesFile

FIELDS, PROFILES, SUMMARY, VTKHDF = "fields.nc", "profiles.nc", "summary.json", vtkhdf.NAME
FORMAT_VERSION = 2


def _temporary(final):
    final = Path(final)
    return final.with_name(f".{final.name}.tmp")


def _fsync(path):
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def atomic_write(final, write):
    """Call ``write(tmp_path)`` and move the result onto ``final``; on failure remove the temporary."""
    final = Path(final)
    tmp = _temporary(final)
    try:
        write(tmp)
        _fsync(tmp)  # the bytes are on disk before the name points at them
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return final


def _plain(obj):
    """``obj`` with numpy values as Python ones and non-finite floats as None (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def check_snapshot(snap):
    """Raise ValueError unless ``snap`` has every column with consistent shapes and sorted ids."""
    missing = [key for key, *_ in COLUMNS if key not in snap] + \
        [key for key in ("time", "step") if key not in snap]
    if missing:
        raise ValueError(f"snapshot lacks {', '.join(missing)}")
    n = len(snap["id"])
    for key, _, _, shape, _ in COLUMNS:
        if np.shape(snap[key]) != (n, *shape):
            raise ValueError(f"snapshot column {key!r} has shape {np.shape(snap[key])}, "
                             f"expected {(n, *shape)}")
    if n > 1 and not np.all(np.diff(np.asarray(snap["id"])) > 0):
        raise ValueError("snapshot rows must be sorted by id, without repeats")


class Outputs:
    """Appends each snapshot to particles.h5, particles.vtkhdf, fields.nc and profiles.nc, and
    writes summary.json and the figures at the end (see the module docstring for the contents)."""

    def __init__(self, out_dir, run, version, keep=0):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.run = run  # solver.config.RunConfig
        self.case, self.params, self.version = run.case_name, dict(run.params), str(version)
        self.kernel_id, self.h, self.dx = int(run.kernel_id), float(run.h0), float(run.dx)
        self.params_json = json.dumps(_plain(self.params), sort_keys=True)
        self.attrs = {"case": self.case, "version": self.version, "kernel_id": self.kernel_id,
                      "smoothing_length": self.h, "particle_spacing": self.dx,
                      "format_version": FORMAT_VERSION}
        self.particles = ParticleFiles(self.dir, {"parameters": self.params_json, **self.attrs})
        self.fields = TimeSeriesFile(self.dir / FIELDS)
        self.profiles = TimeSeriesFile(self.dir / PROFILES)
        self._written = []
        self._finished = False
        self.phase_seconds = []
        self._start(keep)

    @property
    def count(self):
        return self.particles.count

    def _start(self, keep):
        """A fresh output folder, or the first ``keep`` snapshots of a run being resumed: the
        derived files are rewritten from those snapshots (bitwise what the first run wrote)."""
        # An earlier run's summary says nothing of this one (a job's state is read from it).
        stale = (FIELDS, PROFILES, VTKHDF, SUMMARY) + (() if keep else ("checkpoint.h5",))
        for name in stale:
            (self.dir / name).unlink(missing_ok=True)
        self.particles.start(keep)
        self._note(self.dir / PARTICLES)
        from solver.snapshots import FileSnapshot

        for k in range(keep):
            self._derived(FileSnapshot(self.particles.path(k)))

    # -- per snapshot -------------------------------------------------------------------------------
    def snapshot(self, snap):
        """Append one output time to every data file; returns the snapshot's own file. ``snap``: a
        solver.snapshots.Snapshot (its rows come in pieces) or a dict of whole columns. The wall
        seconds of each part go to ``phase_seconds`` (one dict per snapshot)."""
        from solver.snapshots import as_snapshot

        if self._finished:
            raise RuntimeError("snapshot() after finish()")
        if isinstance(snap, dict):
            check_snapshot(snap)
        snap = as_snapshot(snap)
        self.phase_seconds.append({})
        index = self._derived(snap, self.particles.append)
        return self.particles.path(index)

    def _derived(self, snap, particles=None):
        """Every file's share of one snapshot from ONE pass over its pieces (solver/one_pass.py):
        the particle file (``particles``: ParticleFiles.append, or None on resume, where the
        snapshot is that file), the VTKHDF step, the fields' and the profiles' sums; then the
        NetCDF appends. Returns what ``particles`` returned. Each consumer's own seconds go to
        ``phase_seconds`` and the whole pass (the pieces' gather included) as ``pass``."""
        from solver.one_pass import one_pass

        consumers = {} if particles is None else {"particles": particles}
        after = None if particles is None else "particles"
        consumers.update(vtkhdf=lambda s: self._vtkhdf_step(s, after),
                         fields=lambda s: grid_fields(s, self.run),
                         profiles=lambda s: self.run.case.profiles(s, self.run))
        with self._phase("pass"):
            results, seconds, rounds = one_pass(snap, consumers)
        if self.phase_seconds:
            self.phase_seconds[-1].update(seconds, rounds=rounds)
        times = np.asarray([float(snap["time"])])
        with self._phase("netcdf"):
            self.fields.append(fields_dataset(times, [results["fields"]], self.params_json, self.attrs))
            profiles = self.run.case.profiles_dataset(times, [results["profiles"]], self.run)
            profiles.attrs.update({"case": self.case, "parameters": self.params_json, **self.attrs})
            self.profiles.append(profiles)
        for name in (VTKHDF, FIELDS, PROFILES):
            self._note(self.dir / name)
        return results.get("particles")

    def _vtkhdf_step(self, snap, after):
        """The snapshot's VTKHDF step, published only once the consumer ``after`` (the particle
        file; None: none) has returned without an error."""
        if self.fields.count == 0:
            vtkhdf.create(self.dir / VTKHDF, snap.count, {"parameters": self.params_json, **self.attrs})

        def commit():
            if after is not None and snap.ended(after) is not None:
                raise OSError("the snapshot's particle file was not written; its VTKHDF step is left out")

        vtkhdf.append(self.dir / VTKHDF, snap, commit)

    @contextmanager
    def _phase(self, name):
        start = time.perf_counter()
        try:
            yield
        finally:
            if self.phase_seconds:
                self.phase_seconds[-1][name] = time.perf_counter() - start

    def fields_dataset(self):
        """fields.nc as an xarray Dataset (every snapshot so far)."""
        import xarray as xr

        return xr.open_dataset(self.dir / FIELDS, engine="h5netcdf").load()

    def profiles_dataset(self):
        """profiles.nc as an xarray Dataset (every snapshot so far)."""
        import xarray as xr

        return xr.open_dataset(self.dir / PROFILES, engine="h5netcdf").load()

    # -- at the end ---------------------------------------------------------------------------------
    def finish(self, summary):
        """Write the figures and summary.json (``summary`` plus ``files``); return every path written."""
        if self._finished:
            raise RuntimeError("finish() called twice")
        if self.count:
            from solver.plots import make_figures, save_png

            import xarray as xr

            # opened lazily: a plot reads the times it draws, not all of fields.nc (GBs at scale)
            with xr.open_dataset(self.dir / FIELDS, engine="h5netcdf") as fields, \
                    xr.open_dataset(self.dir / PROFILES, engine="h5netcdf") as profiles:
                for name, fig in make_figures(self.run, fields, profiles).items():
                    self._publish(name, lambda tmp, fig=fig: save_png(fig, tmp))
        names = [p.name for p in self._written] + [SUMMARY]
        self._publish(SUMMARY, lambda tmp: self._dump_json(tmp, {**summary, "files": names}))
        self._finished = True
        return [str(p) for p in self._written]

    @staticmethod
    def write_json_atomic(path, obj):
        """Write ``obj`` as strict JSON (numpy values converted, NaN/inf as null) to ``path``
        atomically; return the path."""
        return atomic_write(path, lambda tmp: Outputs._dump_json(tmp, obj))

    # -- helpers --------------------------------------------------------------------------------------
    @staticmethod
    def _dump_json(tmp, obj):
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(_plain(obj), fh, indent=2, allow_nan=False)
            fh.write("\n")

    def _note(self, final):
        if final not in self._written:
            self._written.append(final)

    def _publish(self, name, write):
        self._note(atomic_write(self.dir / name, write))

"""The run's output files: one writer, :class:`Outputs`, and the contract it keeps.

Every file below lies in the output directory DIR. SI units throughout unless a name says otherwise.

``particles.h5`` (HDF5, h5py) - every particle at every output time.
    Root attributes: ``parameters`` (JSON string of every resolved parameter), ``version`` (solver
    version string), ``case`` (``cavity`` | ``poiseuille``), ``smoothing_length`` (h0, m) and
    ``particle_spacing`` (dx, m).
    One group ``snapshots/<n>`` per output time, n = 0, 1, 2, ... zero-padded to six digits
    (``snapshots/000000``), so lexical order is time order. Group attributes: ``time`` (s, float64)
    and ``step`` (int64). Datasets, one row per particle, rows sorted by ``id``:
    ``id`` (N,) int64; ``kind`` (N,) int8, 0 fluid, 1 wall; ``position`` (N, 2) m;
    ``velocity`` (N, 2) m/s; ``density`` (N,) kg/m^3; ``pressure`` (N,) Pa; ``mass`` (N,) kg per unit
    depth; all float64 except id and kind. Each dataset carries a ``units`` attribute.
    The first snapshot is at t = 0 and the last at the end of the run.

``fields.nc`` (NetCDF4/HDF5, open with ``xarray.open_dataset(path, engine="h5netcdf")``) - the fluid
    on a regular grid. Dims (time, y, x); variables ``u``, ``v`` (m/s), ``p`` (Pa), ``rho`` (kg/m^3),
    each with ``units`` and ``long_name``; coordinates ``time`` (s), ``y``, ``x`` (m). Values are SPH
    interpolations (Shepard-normalised, volumes m/rho, the run's kernel and h0) of the FLUID particles
    only. Grid: ``fields_resolution`` points across ``length`` (0: the particle ``resolution``),
    cell-centred, x_i = (i + 0.5) l/n: cavity over [0, l]^2; Poiseuille y over [0, l] and x over one
    period [0, P), P = periodic_particles * dx (periodic images included). A grid point with no fluid
    particle within 2h holds NaN. Global attributes: ``parameters`` (JSON), ``case``, ``version``,
    ``kernel_id`` (0 cubic spline, 1 Wendland C2), ``smoothing_length`` (h0, m), ``particle_spacing``
    (dx, m).

``profiles.nc`` (NetCDF4, same engine) - the benchmark's profiles with their reference beside them.
    Cavity (lengths in units of l, velocities in units of the lid velocity U):
        ``u`` (time, y_line): u/U on the vertical centre line x = l/2 at heights ``y_line`` = y/l;
        ``v`` (time, x_line): v/U on the horizontal centre line y = l/2 at ``x_line`` = x/l
        (at least 100 cell-centred points inside the cavity);
        ``vortex_x``, ``vortex_y`` (time): the primary vortex centre, the minimum of the stream
        function of u interpolated on a 101 x 101 cell-centred grid (NaN while there is no
        clockwise vortex, e.g. at t = 0);
        attributes ``reynolds`` (U l / nu), ``reference_vortex_centres_re1`` (JSON: source -> [x, y])
        and one ``re1_vortex_centre_<source>`` [x, y] attribute per Re = 1 reference source.
        When Re is within 2 % of a Re tabulated by Ghia, Ghia & Shin (1982) (100, 400, 1000, 3200,
        5000, 7500, 10000): ``ghia_u`` (ghia_y) and ``ghia_v`` (ghia_x), the published centre-line
        profiles, attribute ``ghia_re`` and, for Re 100 and 1000, ``ghia_vortex_centre`` [x, y].
    Poiseuille (SI units):
        ``u`` (time, y): the mean u of the fluid particles in each layer (bins of height dx), with
        coordinate ``y`` the nominal layer centre (j + 0.5) dx; ``y_mean`` (time, y) the layer's mean
        particle height; ``u_exact`` (time, y) the exact transient solution at ``y_mean``;
        ``max_error`` (time): max over layers of |u - u_exact| / v0; attributes ``peak_velocity_v0``
        (F l^2 / 8 nu, m/s) and ``reynolds`` (v0 l / nu).
    Global attributes as in fields.nc.

``summary.json`` - the run's summary as the solver builds it (steps, simulated time, wall seconds,
    particle count, particle steps per second, density range, the case's figures of merit), plus
    ``files``: the names of every file written in DIR.

PNG figures (written by ``finish``): cavity ``cavity_centrelines.png`` (u on x = l/2 and v on y = l/2
    at the last output time, with Ghia's profiles when Re matches and the reference vortex centres
    listed) and ``cavity_velocity.png`` (speed colour map and streamlines at the last output time, the
    computed and reference vortex centres marked); Poiseuille ``poiseuille_profiles.png`` (layer-mean
    u(y) as points against the exact solution as lines, at the output times nearest the paper's
    0.05, 0.1, 0.5 and 1 s and the last one, or at every time when there are at most 8) and
    ``poiseuille_error.png`` (|u - u_exact| / v0 across the channel at the same times).

Atomicity: every file is first written under a hidden temporary name in DIR (``.<name>.tmp``) and
then moved onto its final name with ``os.replace``, so a final name never holds a half-written file.
After each snapshot, particles.h5, fields.nc and profiles.nc hold every snapshot so far: a run that
stops at any moment leaves the last completed snapshot readable. particles.h5 is published from a
working copy ``.particles.h5.part`` that each snapshot is appended to; ``finish`` removes it.
"""
import json
import math
import os
import shutil
from pathlib import Path

import h5py
import numpy as np

from solver.fields import fields_dataset, grid_fields
from solver.profiles import profiles_dataset, snapshot_profiles

PARTICLES, FIELDS, PROFILES, SUMMARY = "particles.h5", "fields.nc", "profiles.nc", "summary.json"
# (snapshot key, dtype, trailing shape, units): the particles.h5 datasets in the order written.
COLUMNS = (
    ("id", np.int64, (), "1"),
    ("kind", np.int8, (), "1"),
    ("position", np.float64, (2,), "m"),
    ("velocity", np.float64, (2,), "m/s"),
    ("density", np.float64, (), "kg/m^3"),
    ("pressure", np.float64, (), "Pa"),
    ("mass", np.float64, (), "kg"),
)
CASES = ("cavity", "poiseuille")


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
    for key, _, shape, _ in COLUMNS:
        if np.shape(snap[key]) != (n, *shape):
            raise ValueError(f"snapshot column {key!r} has shape {np.shape(snap[key])}, "
                             f"expected {(n, *shape)}")
    if n > 1 and not np.all(np.diff(np.asarray(snap["id"])) > 0):
        raise ValueError("snapshot rows must be sorted by id, without repeats")


class Outputs:
    """Writes particles.h5, fields.nc and profiles.nc at each snapshot, and summary.json and the
    figures at the end (see the module docstring for the files' contents)."""

    def __init__(self, out_dir, case_name, params, version, kernel_id, h, dx):
        if case_name not in CASES:
            raise ValueError(f"unknown case {case_name!r}; expected one of {', '.join(CASES)}")
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.case, self.params, self.version = case_name, dict(params), str(version)
        self.kernel_id, self.h, self.dx = int(kernel_id), float(h), float(dx)
        self.params_json = json.dumps(_plain(self.params), sort_keys=True)
        self.attrs = {"case": self.case, "version": self.version, "kernel_id": self.kernel_id,
                      "smoothing_length": self.h, "particle_spacing": self.dx}
        self._part = self.dir / f".{PARTICLES}.part"
        self._times, self._fields, self._profiles = [], [], []
        self._written = []
        self._finished = False
        self._start_particles()

    # -- per snapshot -------------------------------------------------------------------------------
    def snapshot(self, snap):
        """Append one output time to every data file and republish them."""
        if self._finished:
            raise RuntimeError("snapshot() after finish()")
        check_snapshot(snap)
        # Compute first: a failure here leaves every file as it was after the previous snapshot.
        fields = grid_fields(snap, self.params, self.kernel_id, self.h, self.dx, self.case)
        profile = snapshot_profiles(self.case, snap, self.params, self.kernel_id, self.h, self.dx)
        self._append_particles(snap, len(self._times))
        self._publish(PARTICLES, lambda tmp: shutil.copyfile(self._part, tmp))
        self._times.append(float(snap["time"]))
        self._fields.append(fields)
        self._profiles.append(profile)
        self._publish(FIELDS, lambda tmp: self.fields_dataset().to_netcdf(tmp, engine="h5netcdf"))
        self._publish(PROFILES, lambda tmp: self.profiles_dataset().to_netcdf(tmp, engine="h5netcdf"))

    def fields_dataset(self):
        """fields.nc as an xarray Dataset (every snapshot so far)."""
        return fields_dataset(self._times, self._fields, self.params_json, self.attrs)

    def profiles_dataset(self):
        """profiles.nc as an xarray Dataset (every snapshot so far)."""
        return profiles_dataset(self.case, self._times, self._profiles, self.params, self.params_json,
                                self.attrs)

    # -- at the end ---------------------------------------------------------------------------------
    def finish(self, summary):
        """Write the figures and summary.json (``summary`` plus ``files``); return every path written."""
        if self._finished:
            raise RuntimeError("finish() called twice")
        if self._times:
            from solver.plots import make_figures

            for name, fig in make_figures(self.case, self.fields_dataset(), self.profiles_dataset(),
                                          self.params).items():
                self._publish(name, lambda tmp, fig=fig: _save_png(fig, tmp))
        names = [p.name for p in self._written] + [SUMMARY]
        self._publish(SUMMARY, lambda tmp: self._dump_json(tmp, {**summary, "files": names}))
        self._part.unlink(missing_ok=True)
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

    def _publish(self, name, write):
        final = atomic_write(self.dir / name, write)
        if final not in self._written:
            self._written.append(final)

    def _start_particles(self):
        """A fresh working file (a stale one from an earlier run in DIR is replaced)."""
        for stale in (self._part, _temporary(self.dir / PARTICLES)):
            stale.unlink(missing_ok=True)
        with h5py.File(self._part, "w") as f:
            f.attrs["parameters"] = self.params_json
            f.attrs["version"] = self.version
            f.attrs["case"] = self.case
            f.attrs["smoothing_length"] = self.h
            f.attrs["particle_spacing"] = self.dx
            f.create_group("snapshots")

    def _append_particles(self, snap, index):
        name = f"snapshots/{index:06d}"
        with h5py.File(self._part, "a") as f:
            try:
                group = f.create_group(name)
                group.attrs["time"] = np.float64(snap["time"])
                group.attrs["step"] = np.int64(snap["step"])
                for key, dtype, _, units in COLUMNS:
                    write_column(group, key, np.asarray(snap[key], dtype=dtype), units)
            except BaseException:
                # Leave the working file as it was, so later snapshots still number correctly.
                if name in f:
                    del f[name]
                raise


def write_column(group, key, data, units):
    """One particles.h5 dataset with its ``units`` attribute."""
    dataset = group.create_dataset(key, data=data)
    dataset.attrs["units"] = units


def _save_png(fig, tmp):
    import matplotlib.pyplot as plt

    try:
        fig.savefig(tmp, format="png", dpi=120)
    finally:
        plt.close(fig)

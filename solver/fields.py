"""Particle fields on a regular grid (the contents of ``fields.nc``).

The fluid particles' u, v, p and rho are interpolated with Shepard-normalised SPH sums
(:class:`solver.interpolation.ShepardSums`, volumes m/rho, the run's kernel and h0, the particles
added in id order a piece of the snapshot at a time: solver/snapshots.py) onto a cell-centred
grid over the case's fluid region (``Domain.fluid_lower`` to ``fluid_upper``; one period along a
periodic axis):

- ``n = fields_resolution`` points across ``length`` (0: the particle ``resolution``); along an axis
  of extent E, round(E n / l) points (at least 1) of spacing E / that, x_i = lower + (i + 0.5) E/n_x.

Only fluid particles enter the sums: the wall particles' velocities are boundary data, not flow.
Along a periodic axis the particles are wrapped into the period and their images within the kernel
support of either end (and of the corners, doubly periodic) are added, so the sums are complete at
the ends. Grid points with no fluid particle in reach (inside a wall or an obstacle) hold NaN.
"""
import numpy as np

from solver.kernel_ids import SUPPORT
from solver.particles import FLUID

FIELD_NAMES = ("u", "v", "p", "rho")
FIELD_ATTRS = {
    "u": {"units": "m/s", "long_name": "velocity along x"},
    "v": {"units": "m/s", "long_name": "velocity along y"},
    "p": {"units": "Pa", "long_name": "pressure"},
    "rho": {"units": "kg/m^3", "long_name": "density"},
}


def grid_points_per_length(params):
    """Grid points across ``length``: fields_resolution, or the particle resolution when it is 0."""
    n = int(params.get("fields_resolution", 0) or 0)
    return n if n > 0 else int(params["resolution"])


def grid_axes(params, domain):
    """The cell-centred grid coordinates (xs, ys) in m, as described in the module docstring."""
    length = float(params["length"])
    n = grid_points_per_length(params)
    axes = []
    for d in range(2):
        lo, hi = float(domain.fluid_lower[d]), float(domain.fluid_upper[d])
        count = max(1, int(round((hi - lo) * n / length)))
        axes.append(lo + (np.arange(count) + 0.5) * (hi - lo) / count)
    return axes[0], axes[1]


def fluid_particles(snap, h, domain=None):
    """Positions, volumes m/rho and rows of the fluid particles, with their periodic images along
    the periodic axes of ``domain`` (rows then repeat, so index the snapshot's arrays with them)."""
    x, vol, rows, originals = fluid_sources(snap, h, domain)
    if originals == 0:
        raise ValueError("snapshot holds no fluid particles to interpolate")
    return x, vol, rows


def fluid_sources(piece, h, domain=None):
    """:func:`fluid_particles` of some rows (a piece of a snapshot), and how many fluid rows they
    hold; none is no error here."""
    rows = np.flatnonzero(np.asarray(piece["kind"]) == FLUID)
    originals = rows.size
    x = np.asarray(piece["position"], dtype=np.float64)[rows].copy()
    for d in range(x.shape[1]):
        period = None if domain is None else domain.period(d)
        if period is None:
            continue
        lo = float(domain.fluid_lower[d])
        x[:, d] = lo + np.mod(x[:, d] - lo, period)
        reach = SUPPORT * h
        low = x[:, d] < lo + reach
        high = x[:, d] >= lo + period - reach
        shift = np.zeros(x.shape[1])
        shift[d] = period
        x = np.concatenate([x, x[low] + shift, x[high] - shift])
        rows = np.concatenate([rows, rows[low], rows[high]])
    vol = np.asarray(piece["mass"], dtype=np.float64)[rows] / np.asarray(piece["density"])[rows]
    return x, vol, rows, originals


def interpolate_fluid(snap, points, kernel_id, h, domain=None, names=FIELD_NAMES, axes=None):
    """Fields ``names`` (from u, v, p, rho) of the fluid particles at ``points`` (M, 2): dict of (M,).

    ``snap``: a solver.snapshots.Snapshot (or a dict of whole columns); the sums run over its
    pieces in id order, so the result is the same on any rank count (solver/snapshots.py)."""
    from solver.snapshots import as_snapshot

    return as_snapshot(snap).interpolate_fluid(points, kernel_id, h, domain, names, axes)


def grid_fields(snap, run):
    """u, v, p, rho of the fluid on the grid of :func:`grid_axes` (``run``: solver.config.RunConfig).

    Returns dict(x=(nx,), y=(ny,), u=, v=, p=, rho= (ny, nx) arrays indexed [y, x]), SI units.
    """
    xs, ys = grid_axes(run.params, run.domain)
    values = interpolate_fluid(snap, None, run.kernel_id, run.h0, run.domain, axes=(xs, ys))
    out = {"x": xs, "y": ys}
    out.update({name: values[name].reshape(len(ys), len(xs)) for name in FIELD_NAMES})
    return out


def fields_dataset(times, frames, params_json, attrs=None):
    """The ``fields.nc`` Dataset from the per-snapshot ``grid_fields`` dicts ``frames`` at ``times``."""
    import xarray as xr

    first = frames[0]
    data = {name: (("time", "y", "x"), np.stack([f[name] for f in frames]), FIELD_ATTRS[name])
            for name in FIELD_NAMES}
    coords = {
        "time": ("time", np.asarray(times, dtype=np.float64), {"units": "s", "long_name": "time"}),
        "y": ("y", first["y"], {"units": "m", "long_name": "y (cell centres)"}),
        "x": ("x", first["x"], {"units": "m", "long_name": "x (cell centres)"}),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"parameters": params_json, **(attrs or {})})
    return ds

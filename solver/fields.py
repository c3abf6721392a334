"""Particle fields on a regular grid (the contents of ``fields.nc``).

The fluid particles' u, v, p and rho are interpolated with Shepard-normalised SPH sums
(:func:`solver.interpolation.interpolate`, volumes m/rho, the run's kernel and h0) onto a cell-centred
grid over the fluid region:

- ``n = fields_resolution`` points across ``length`` (0: the particle ``resolution``), spacing l/n;
- cavity: x_i = (i + 0.5) l/n and y_j = (j + 0.5) l/n, i, j < n, covering [0, l]^2;
- poiseuille: y_j as above over [0, l]; x over one period [0, P) with P = periodic_particles * dx,
  round(P n / l) points of spacing P/nx (l/n whenever P is a whole number of grid cells).

Only fluid particles enter the sums: the wall particles' velocities are boundary data, not flow.
Along the periodic x direction of Poiseuille flow the particles are wrapped into [0, P) and their
images within the kernel support of either end are added, so the sums are complete at x = 0 and P.
"""
import numpy as np

from solver.interpolation import interpolate
from solver.kernels import SUPPORT
from solver.particles import FLUID

FIELD_NAMES = ("u", "v", "p", "rho")
FIELD_ATTRS = {
    "u": {"units": "m/s", "long_name": "velocity along x"},
    "v": {"units": "m/s", "long_name": "velocity along y"},
    "p": {"units": "Pa", "long_name": "pressure"},
    "rho": {"units": "kg/m^3", "long_name": "density"},
}


def is_periodic(params, case=None):
    """True for the periodic channel (Poiseuille): the case name, or its periodic_particles key."""
    if case is not None:
        return case == "poiseuille"
    return "periodic_particles" in params


def grid_points_per_length(params):
    """Grid points across ``length``: fields_resolution, or the particle resolution when it is 0."""
    n = int(params.get("fields_resolution", 0) or 0)
    return n if n > 0 else int(params["resolution"])


def grid_axes(params, dx, case=None):
    """The cell-centred grid coordinates (xs, ys) in m, as described in the module docstring."""
    length = float(params["length"])
    n = grid_points_per_length(params)
    ys = (np.arange(n) + 0.5) * length / n
    if not is_periodic(params, case):
        return ys.copy(), ys
    period = params["periodic_particles"] * dx
    nx = max(1, int(round(period * n / length)))
    xs = (np.arange(nx) + 0.5) * period / nx
    return xs, ys


def fluid_particles(snap, h, period=None):
    """Positions, volumes m/rho and rows of the fluid particles (with periodic images when
    ``period`` is given: rows then repeat, so index the snapshot's arrays with them)."""
    rows = np.flatnonzero(np.asarray(snap["kind"]) == FLUID)
    if rows.size == 0:
        raise ValueError("snapshot holds no fluid particles to interpolate")
    x = np.asarray(snap["position"], dtype=np.float64)[rows].copy()
    if period is not None:
        x[:, 0] = np.mod(x[:, 0], period)
        reach = SUPPORT * h
        low = x[:, 0] < reach
        high = x[:, 0] >= period - reach
        images = [x[low] + [period, 0.0], x[high] - [period, 0.0]]
        x = np.concatenate([x, *images])
        rows = np.concatenate([rows, rows[low], rows[high]])
    vol = np.asarray(snap["mass"], dtype=np.float64)[rows] / np.asarray(snap["density"])[rows]
    return x, vol, rows


def interpolate_fluid(snap, points, kernel_id, h, period=None, names=FIELD_NAMES):
    """Fields ``names`` (from u, v, p, rho) of the fluid particles at ``points`` (M, 2): dict of (M,)."""
    x, vol, rows = fluid_particles(snap, h, period)
    velocity = np.asarray(snap["velocity"], dtype=np.float64)
    columns = {"u": velocity[:, 0], "v": velocity[:, 1],
               "p": np.asarray(snap["pressure"], dtype=np.float64),
               "rho": np.asarray(snap["density"], dtype=np.float64)}
    values = np.column_stack([columns[name][rows] for name in names])
    out = interpolate(points, x, vol, values, h, kernel_id)
    return {name: out[:, k] for k, name in enumerate(names)}


def period_of(params, dx, case=None):
    """The periodic length P along x (None for the closed cavity)."""
    return params["periodic_particles"] * dx if is_periodic(params, case) else None


def grid_fields(snap, params, kernel_id, h, dx, case=None):
    """u, v, p, rho of the fluid on the grid of :func:`grid_axes`.

    Returns dict(x=(nx,), y=(ny,), u=, v=, p=, rho= (ny, nx) arrays indexed [y, x]), SI units.
    """
    xs, ys = grid_axes(params, dx, case)
    gx, gy = np.meshgrid(xs, ys)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    values = interpolate_fluid(snap, points, kernel_id, h, period_of(params, dx, case))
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

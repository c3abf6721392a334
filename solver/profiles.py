"""The benchmarks' profiles and figures of merit (the contents of ``profiles.nc``).

Cavity (coordinates in units of l, velocities in units of the lid velocity U):
- ``cavity_centrelines``: u/U along the vertical centre line x = l/2 at heights y/l, and v/U along
  the horizontal centre line y = l/2 at x/l, both at cell-centred points inside the cavity;
- ``cavity_vortex_centre``: the primary vortex centre, the minimum of the stream function
  psi(x, y) = int_0^y u dy' of u interpolated on a 101 x 101 cell-centred grid (refined by a quadratic
  fit, ``cavity.vortex_centre``); NaN when psi has no negative minimum (no clockwise vortex yet).
Poiseuille (SI units):
- ``poiseuille_profile``: the mean u of each particle layer (bins of height dx, fluid particles,
  ``poiseuille.layer_profile``) at the layer's mean height, with the exact transient solution there;
- ``poiseuille_error``: max over layers of |u - u_exact| / v0 (``poiseuille.max_error``).
All are plain functions of one snapshot dict (see ``solver.output``); ``profiles_dataset`` stacks
them over the output times into the ``profiles.nc`` Dataset.
"""
import json
import math
import re as _re

import numpy as np

from solver.cases import cavity, poiseuille
from solver.fields import grid_points_per_length, interpolate_fluid
from solver.particles import FLUID

VORTEX_GRID = 101          # points across the cavity for the stream function
RE_MATCH_TOLERANCE = 0.02  # relative distance of Re to a tabulated Ghia Re that counts as "the same"


def cell_centres(n):
    """(i + 0.5) / n, i < n: points strictly inside [0, 1]."""
    return (np.arange(n) + 0.5) / n


def line_points(params):
    """Points along each centre line: at least 100, and no fewer than the fields grid."""
    return max(100, grid_points_per_length(params))


def cavity_centrelines(snap, params, h, kernel_id):
    """dict(y_line=y/l, u=u/U on x = l/2, x_line=x/l, v=v/U on y = l/2), 1D arrays."""
    length, lid = params["length"], params["lid_velocity"]
    s = cell_centres(line_points(params))
    half = np.full_like(s, 0.5)
    vertical = np.column_stack([half, s]) * length
    horizontal = np.column_stack([s, half]) * length
    u = interpolate_fluid(snap, vertical, kernel_id, h, names=("u",))["u"]
    v = interpolate_fluid(snap, horizontal, kernel_id, h, names=("v",))["v"]
    return {"y_line": s, "u": u / lid, "x_line": s.copy(), "v": v / lid}


def cavity_stream_function(snap, params, h, kernel_id):
    """(s, psi): cell-centred coordinates s (units of l) and psi = int_0^y u dy' on that grid."""
    length = params["length"]
    s = cell_centres(VORTEX_GRID)
    gx, gy = np.meshgrid(s * length, s * length)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    u = interpolate_fluid(snap, points, kernel_id, h, names=("u",))["u"].reshape(gy.shape)
    # Walls have u = 0 outside the fluid; NaN (no particle in reach) contributes nothing either.
    u = np.nan_to_num(u)
    dy = length / VORTEX_GRID
    # stream_function starts at the first row (y = dy/2); add the trapezoid from the wall (u = 0).
    return s, cavity.stream_function(u, dy) + 0.25 * u[0] * dy


def vortex_centre_of(s, psi):
    """(x/l, y/l) of psi's minimum, or NaN without a clockwise vortex (e.g. fluid at rest)."""
    if not np.any(psi < 0.0):
        return math.nan, math.nan
    x_c, y_c, _ = cavity.vortex_centre(s, s, psi)
    return x_c, y_c


def cavity_vortex_centre(snap, params, h, kernel_id):
    """Primary vortex centre (x/l, y/l) from the velocity field of ``snap``."""
    return vortex_centre_of(*cavity_stream_function(snap, params, h, kernel_id))


def cavity_mean_vortex_centre(snaps, params, h, kernel_id):
    """Vortex centre (x/l, y/l) of the stream function averaged over ``snaps`` (a steady flow's
    centre without the particle noise of a single snapshot, about +-0.01 l at 40 x 40)."""
    fields = [cavity_stream_function(snap, params, h, kernel_id) for snap in snaps]
    return vortex_centre_of(fields[0][0], np.mean([psi for _, psi in fields], axis=0))


def cavity_profiles(snap, params, h, kernel_id):
    """Centre lines and the vortex centre of one snapshot: one dict."""
    out = cavity_centrelines(snap, params, h, kernel_id)
    out["vortex_x"], out["vortex_y"] = cavity_vortex_centre(snap, params, h, kernel_id)
    return out


def matching_ghia_re(params):
    """The Ghia et al. (1982) Re that the run's Re matches (within 2 %), or None."""
    re = cavity.reynolds(params)
    tables = cavity.ghia_tables()
    if tables is None:
        return None
    for tabulated in sorted(tables["u"][1]):
        if abs(re - tabulated) <= RE_MATCH_TOLERANCE * tabulated:
            return tabulated
    return None


def is_re1(params):
    """True when Re matches 1, the Reynolds number of the Re = 1 reference vortex centres."""
    return abs(cavity.reynolds(params) - 1.0) <= RE_MATCH_TOLERANCE


def _fluid_columns(snap):
    fluid = np.asarray(snap["kind"]) == FLUID
    position = np.asarray(snap["position"], dtype=np.float64)[fluid]
    velocity = np.asarray(snap["velocity"], dtype=np.float64)[fluid]
    return position[:, 1], velocity[:, 0]


def poiseuille_error(snap, params, dx):
    """max over particle layers of |layer-mean u - exact u| / v0 at the snapshot's time."""
    y, u = _fluid_columns(snap)
    return poiseuille.max_error(y, u, float(snap["time"]), params, dx)


def poiseuille_profile(snap, params, dx):
    """dict(y_layer=(n,) nominal layer centres (j + 0.5) dx, y_mean, u, u_exact (n,), max_error).

    ``y_mean`` is the layer's mean particle height, ``u`` its mean velocity along x and ``u_exact``
    the exact solution at ``y_mean``; a layer with no particle holds NaN. n = round(l / dx).
    """
    length = params["length"]
    n = int(round(length / dx))
    y, u = _fluid_columns(snap)
    y_mean, u_mean = poiseuille.layer_profile(y, u, dx, length)
    # layer_profile drops empty layers; put each mean back in its layer (it lies inside it).
    layer = np.clip(np.floor(y_mean / dx).astype(np.int64), 0, n - 1)
    full_y, full_u = np.full(n, np.nan), np.full(n, np.nan)
    full_y[layer], full_u[layer] = y_mean, u_mean
    t = float(snap["time"])
    exact = np.full(n, np.nan)
    exact[layer] = poiseuille.exact_u(y_mean, t, params["body_force"], params["nu"], length)
    return {"y_layer": (np.arange(n) + 0.5) * dx, "y_mean": full_y, "u": full_u, "u_exact": exact,
            "max_error": poiseuille.max_error(y, u, t, params, dx)}


def _slug(name):
    return _re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def _cavity_dataset(times, frames, params):
    import xarray as xr

    stack = lambda key: np.stack([f[key] for f in frames])  # noqa: E731
    ds = xr.Dataset(
        {"u": (("time", "y_line"), stack("u"),
               {"units": "1", "long_name": "u / U along the vertical centre line x = l/2"}),
         "v": (("time", "x_line"), stack("v"),
               {"units": "1", "long_name": "v / U along the horizontal centre line y = l/2"}),
         "vortex_x": ("time", stack("vortex_x"), {"units": "1", "long_name": "vortex centre x / l"}),
         "vortex_y": ("time", stack("vortex_y"), {"units": "1", "long_name": "vortex centre y / l"})},
        coords={"time": ("time", times, {"units": "s", "long_name": "time"}),
                "y_line": ("y_line", frames[0]["y_line"], {"units": "1", "long_name": "y / l"}),
                "x_line": ("x_line", frames[0]["x_line"], {"units": "1", "long_name": "x / l"})})
    ds.attrs["reynolds"] = float(cavity.reynolds(params))
    ds.attrs["reference_vortex_centres_re1"] = json.dumps(cavity.VORTEX_CENTRE_RE1)
    for name, centre in cavity.VORTEX_CENTRE_RE1.items():
        ds.attrs["re1_vortex_centre_" + _slug(name)] = np.asarray(centre, dtype=np.float64)
    ghia = matching_ghia_re(params)
    if ghia is not None:
        _add_ghia(ds, ghia)
    return ds


def _add_ghia(ds, re):
    """Ghia et al.'s centre-line profiles (and vortex centre, where tabulated) at Re = ``re``."""
    tables = cavity.ghia_tables()
    yg, ug = tables["u"][0], tables["u"][1][re]
    xg, vg = tables["v"][0], tables["v"][1][re]
    iy, ix = np.argsort(yg), np.argsort(xg)
    ds.coords["ghia_y"] = ("ghia_y", yg[iy], {"units": "1", "long_name": "y / l (Ghia et al.)"})
    ds.coords["ghia_x"] = ("ghia_x", xg[ix], {"units": "1", "long_name": "x / l (Ghia et al.)"})
    ds["ghia_u"] = ("ghia_y", ug[iy], {"units": "1", "long_name": f"Ghia et al. (1982) u / U, Re={re}"})
    ds["ghia_v"] = ("ghia_x", vg[ix], {"units": "1", "long_name": f"Ghia et al. (1982) v / U, Re={re}"})
    ds.attrs["ghia_re"] = int(re)
    if re in cavity.VORTEX_CENTRE_GHIA:
        ds.attrs["ghia_vortex_centre"] = np.asarray(cavity.VORTEX_CENTRE_GHIA[re], dtype=np.float64)


def _poiseuille_dataset(times, frames, params):
    import xarray as xr

    stack = lambda key: np.stack([f[key] for f in frames])  # noqa: E731
    ds = xr.Dataset(
        {"u": (("time", "y"), stack("u"), {"units": "m/s", "long_name": "layer-mean velocity along x"}),
         "u_exact": (("time", "y"), stack("u_exact"),
                     {"units": "m/s", "long_name": "exact solution at the layer-mean height"}),
         "y_mean": (("time", "y"), stack("y_mean"), {"units": "m", "long_name": "layer-mean height"}),
         "max_error": ("time", stack("max_error"),
                       {"units": "1", "long_name": "max over layers of |u - u_exact| / v0"})},
        coords={"time": ("time", times, {"units": "s", "long_name": "time"}),
                "y": ("y", frames[0]["y_layer"], {"units": "m", "long_name": "layer centre height"})})
    ds.attrs["peak_velocity_v0"] = float(poiseuille.peak_velocity(params))
    ds.attrs["reynolds"] = float(poiseuille.peak_velocity(params) * params["length"] / params["nu"])
    return ds


def profiles_dataset(case, times, frames, params, params_json, attrs=None):
    """The ``profiles.nc`` Dataset of the per-snapshot profile dicts ``frames`` at ``times``."""
    times = np.asarray(times, dtype=np.float64)
    build = {"cavity": _cavity_dataset, "poiseuille": _poiseuille_dataset}[case]
    ds = build(times, frames, params)
    ds.attrs.update({"case": case, "parameters": params_json, **(attrs or {})})
    return ds


def snapshot_profiles(case, snap, params, kernel_id, h, dx):
    """The profile dict of one snapshot for ``case`` (what ``profiles_dataset`` stacks)."""
    if case == "cavity":
        return cavity_profiles(snap, params, h, kernel_id)
    if case == "poiseuille":
        return poiseuille_profile(snap, params, dx)
    raise ValueError(f"no profiles defined for case {case!r}")

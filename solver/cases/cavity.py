"""Lid-driven cavity (paper section 7): a square of fluid whose lid slides along +x.

Square of side l, lid (top wall) sliding at U along +x, other walls at rest; Re = U l / nu. The lid's
particles carry U but stay in place; the corners belong to the lid. Reference: primary vortex centre
at Re = 1 (Schreiber & Keller 1983; Marques & Doricio 2006); Ghia, Ghia & Shin (1982) centre-line
tables (package data) and vortex centres for Re >= 100.

Diagnostics (lengths in units of l, velocities in units of U), in ``profiles.nc``:
- ``u`` (time, y_line): u/U on the vertical centre line x = l/2 at heights ``y_line`` = y/l;
  ``v`` (time, x_line): v/U on the horizontal centre line y = l/2 at ``x_line`` = x/l (at least 100
  cell-centred points inside the cavity, and no fewer than the fields grid);
- ``vortex_x``, ``vortex_y`` (time): the primary vortex centre, the minimum of the stream function
  psi(x, y) = int_0^y u dy' of u interpolated on a 101 x 101 cell-centred grid, refined by a quadratic
  fit (``vortex_centre``); NaN while there is no clockwise vortex (at t = 0);
- attributes ``reynolds``, ``reference_vortex_centres_re1`` (JSON: source -> [x, y]) and one
  ``re1_vortex_centre_<source>`` per source; when Re is within 2 % of one of Ghia's: ``ghia_u``
  (ghia_y), ``ghia_v`` (ghia_x), ``ghia_re`` and, where tabulated, ``ghia_vortex_centre``, and
  ``ghia_u_error``, ``ghia_v_error`` (time): max |u - u_Ghia| and |v - v_Ghia| / U over Ghia's
  interior centre-line points (the two wall rows left out).
Headline figures (``summary.json``): ``vortex_centre`` of the stream function averaged over the last
FIGURE_WINDOW viscous times, ``vortex_centre_last`` of the last snapshot, ``vortex_centre_window``;
when Re is one of Ghia's, ``ghia_error_last`` and ``ghia_error_mean`` (the centre lines averaged over
the last l/U), each [u, v].
"""
import json
import math
import re

import numpy as np

from solver.cases import reference
from solver.domain import Domain
from solver.fields import grid_points_per_length, interpolate_fluid
from solver.params import Param
from solver.particles import FLUID, WALL, Particles, grid_points

NAME = "cavity"
PARAMS = (
    Param("length", float, 1e-3, "m", "side l of the square cavity", 0.0, None, True),
    Param("lid_velocity", float, 1e-3, "m/s", "velocity U of the lid along +x"),
)
# Particle shifting is on here: near the lid particles travel about one cavity length per viscous
# time and lose their lattice order; without shifting the vortex centre drifts to (0.43, 0.78) by
# t = 0.6 s (40 x 40). Measured at t = 2 s: A = 50 (0.493, 0.785), 200 (0.478, 0.774), 1000 within
# 0.01 of (0.50, 0.765) at every output time.
DEFAULTS = {"t_end": 2.0, "output_interval": 0.1, "resolution": 40, "shifting": 1000.0}

VORTEX_CENTRE_RE1 = {
    "Schreiber & Keller (1983)": (0.50, 0.76667),
    "Marques & Doricio (2006)": (0.4906, 0.7624),
    "paper SPH 40x40": (0.491, 0.765),
}
VORTEX_CENTRE_GHIA = {100: (0.6172, 0.7344), 400: (0.5547, 0.6055), 1000: (0.5313, 0.5625)}
GHIA_FILES = {"u": "ghia1982_u_vertical_centerline.csv", "v": "ghia1982_v_horizontal_centerline.csv"}
VORTEX_GRID = 101          # points across the cavity for the stream function
RE_MATCH_TOLERANCE = 0.02  # relative distance of Re to a tabulated Re that counts as "the same"
FIGURE_WINDOW = 0.5        # viscous times l^2/nu over which the summary averages the vortex centre


def scales(params):
    return params["lid_velocity"], params["length"], 0.0


# Next to a sliding lid's corners the viscous pressure is about K rho nu U / dx (the velocity is
# singular there). We measured K ~ 3.5 on the cavity at Re = 1, 40 x 40 (c0 = 63 U gave a density
# range 0.967-1.035 rho0, c0 = 100 U 0.989-1.019), so the sound-speed rule takes K = VISCOUS_K = 2.5
# over L_v = dx: c0 = 100 U at 40 x 40, growing as sqrt(resolution), as the corner pressure does.
# (With L_v = l, the textbook reading, c0 = 10 U, and the prototype of method.md saw particles escape
# through the lid's corners.)
VISCOUS_K = 2.5


def viscous_pressure_scale(params, dx):
    return VISCOUS_K, dx


def reynolds(params):
    return params["lid_velocity"] * params["length"] / params["nu"]


def _layers(geom):
    return 1 if geom.repulsive else geom.layers


def domain(params, geom):
    length = params["length"]
    margin = (_layers(geom) + 1) * geom.dx
    return Domain(lower=(-margin, -margin), upper=(length + margin, length + margin),
                  fluid_lower=(0.0, 0.0), fluid_upper=(length, length))


def estimate(params, geom):
    """Fluid n^2 and walls on three sides plus the lid fill an (n + 2 layers)^2 square."""
    return (params["resolution"] + 2 * _layers(geom)) ** 2


def layout(params, geom):
    """Fluid lattice in the square, side and bottom walls, and the lid (corners belong to the lid)."""
    dx, layers, repulsive = geom.dx, geom.layers, geom.repulsive
    n, length, lid = params["resolution"], params["length"], params["lid_velocity"]
    fluid = grid_points(n, n, dx, 0.0, 0.0)
    if repulsive:
        s = np.arange(n) + 0.5
        side = np.arange(-1, n) + 0.5
        lower = np.concatenate([
            np.column_stack([np.full(n + 1, -0.5 * dx), side * dx]),          # left, with corner
            np.column_stack([np.full(n + 1, length + 0.5 * dx), side * dx]),  # right, with corner
            np.column_stack([s * dx, np.full(n, -0.5 * dx)]),                  # bottom
        ])
        top = np.column_stack([(np.arange(-1, n + 1) + 0.5) * dx, np.full(n + 2, length + 0.5 * dx)])
    else:
        lower = np.concatenate([
            grid_points(layers, n + layers, dx, -layers * dx, -layers * dx),   # left + corner
            grid_points(layers, n + layers, dx, length, -layers * dx),         # right + corner
            grid_points(n, layers, dx, 0.0, -layers * dx),                     # bottom
        ])
        top = grid_points(n + 2 * layers, layers, dx, -layers * dx, length)    # lid + top corners
    x = np.concatenate([fluid, lower, top])
    kind = np.r_[np.full(len(fluid), FLUID), np.full(len(lower) + len(top), WALL)]
    wall_v = np.zeros_like(x)
    wall_v[len(fluid) + len(lower):, 0] = lid
    return Particles.lattice(x, kind, wall_v, geom.rho0, geom.mass, geom.h0)


# --- reference data ---------------------------------------------------------------------------------
def ghia_tables():
    """Ghia et al. (1982) centre-line tables: {'u': (y, {Re: u}), 'v': (x, {Re: v})}."""
    out = {}
    for key, name in GHIA_FILES.items():
        header, data = reference.table(name)
        out[key] = (data[:, 0], {int(h[2:]): data[:, i + 1] for i, h in enumerate(header[1:])})
    return out


def matching_ghia_re(params):
    """The Ghia et al. (1982) Re that the run's Re matches (within 2 %), or None."""
    re_run = reynolds(params)
    for tabulated in sorted(ghia_tables()["u"][1]):
        if abs(re_run - tabulated) <= RE_MATCH_TOLERANCE * tabulated:
            return tabulated
    return None


def is_re1(params):
    """True when Re matches 1, the Reynolds number of the Re = 1 reference vortex centres."""
    return abs(reynolds(params) - 1.0) <= RE_MATCH_TOLERANCE


# --- the stream function and the vortex centre ------------------------------------------------------
def stream_function(u_grid, dy):
    """psi(x, y) = int_0^y u dy' (trapezoid) on a grid u[y, x] whose first row lies on the bottom."""
    psi = np.zeros_like(u_grid)
    psi[1:] = np.cumsum(0.5 * (u_grid[1:] + u_grid[:-1]) * dy, axis=0)
    return psi


def vortex_centre(xs, ys, psi, fit_cells=6):
    """Location of the minimum of psi (the clockwise primary vortex) and psi there.

    A quadratic surface is fitted by least squares to psi within ``fit_cells`` grid spacings of the
    grid minimum, and its stationary point is returned: a particle velocity field carries noise of
    a fraction of a percent, which moves a three-point vertex by more than the fit over ~100 points.
    """
    j, i = np.unravel_index(np.nanargmin(psi), psi.shape)
    step = xs[1] - xs[0]
    gx, gy = np.meshgrid(xs, ys)
    near = ((gx - xs[i]) ** 2 + (gy - ys[j]) ** 2 <= (fit_cells * step) ** 2) & np.isfinite(psi)
    px, py, f = (gx[near] - xs[i]) / step, (gy[near] - ys[j]) / step, psi[near]
    design = np.column_stack([np.ones_like(px), px, py, px * px, px * py, py * py])
    a, b, c, d, e, g = np.linalg.lstsq(design, f, rcond=None)[0]
    hessian = np.array([[2 * d, e], [e, 2 * g]])
    if np.linalg.det(hessian) <= 0 or d <= 0:
        return float(xs[i]), float(ys[j]), float(psi[j, i])  # not a clean minimum: the grid point
    ox, oy = np.linalg.solve(hessian, [-b, -c])
    if abs(ox) > fit_cells or abs(oy) > fit_cells:
        return float(xs[i]), float(ys[j]), float(psi[j, i])
    return float(xs[i] + ox * step), float(ys[j] + oy * step), float(psi[j, i])


def cell_centres(n):
    """(i + 0.5) / n, i < n: points strictly inside [0, 1]."""
    return (np.arange(n) + 0.5) / n


def interpolate_sets(snap, run, sets):
    """u and v of the fluid at several sets of points (name -> (M, 2) in m) in ONE pass over the
    snapshot's pieces: name -> (u, v). Each point's Shepard sums are its own (solver/interpolation.py
    ShepardSums), so the values are bitwise those of one interpolation per set."""
    points = np.concatenate(list(sets.values()))
    out = interpolate_fluid(snap, points, run.kernel_id, run.h0, names=("u", "v"))
    ends = np.cumsum([0] + [len(p) for p in sets.values()])
    return {name: (out["u"][a:b], out["v"][a:b]) for name, a, b in zip(sets, ends[:-1], ends[1:])}


def centreline_points(run):
    """(s, points on x = l/2 at y = s l, points on y = l/2 at x = s l)."""
    params = run.params
    length = params["length"]
    s = cell_centres(max(100, grid_points_per_length(params)))
    half = np.full_like(s, 0.5)
    return s, np.column_stack([half, s]) * length, np.column_stack([s, half]) * length


def centrelines_of(s, u, v, run):
    """The centre-line dict of u on the vertical line and v on the horizontal one (m/s)."""
    lid = run.params["lid_velocity"]
    return {"y_line": s, "u": u / lid, "x_line": s.copy(), "v": v / lid}


def centrelines(snap, run):
    """dict(y_line=y/l, u=u/U on x = l/2, x_line=x/l, v=v/U on y = l/2), 1D arrays."""
    s, vertical, horizontal = centreline_points(run)
    at = interpolate_sets(snap, run, {"vertical": vertical, "horizontal": horizontal})
    return centrelines_of(s, at["vertical"][0], at["horizontal"][1], run)


def vortex_points(run):
    """The (VORTEX_GRID, VORTEX_GRID) cell-centred grid of the stream function, raveled (m)."""
    length = run.params["length"]
    s = cell_centres(VORTEX_GRID)
    gx, gy = np.meshgrid(s * length, s * length)
    return np.column_stack([gx.ravel(), gy.ravel()])


def snapshot_stream_function(snap, run):
    """(s, psi): cell-centred coordinates s (units of l) and psi = int_0^y u dy' on that grid."""
    u = interpolate_fluid(snap, vortex_points(run), run.kernel_id, run.h0, names=("u",))["u"]
    return stream_function_of(u, run)


def stream_function_of(u, run):
    """(s, psi) of u (m/s) at :func:`vortex_points`."""
    length = run.params["length"]
    s = cell_centres(VORTEX_GRID)
    u = u.reshape(VORTEX_GRID, VORTEX_GRID)
    # Walls have u = 0 outside the fluid; NaN (no particle in reach) contributes nothing either.
    u = np.nan_to_num(u)
    dy = length / VORTEX_GRID
    # stream_function starts at the first row (y = dy/2); add the trapezoid from the wall (u = 0).
    return s, stream_function(u, dy) + 0.25 * u[0] * dy


def vortex_centre_of(s, psi):
    """(x/l, y/l) of psi's minimum, or NaN without a clockwise vortex (e.g. fluid at rest)."""
    if not np.any(psi < 0.0):
        return math.nan, math.nan
    x_c, y_c, _ = vortex_centre(s, s, psi)
    return x_c, y_c


def snapshot_vortex_centre(snap, run):
    """Primary vortex centre (x/l, y/l) from the velocity field of ``snap``."""
    return vortex_centre_of(*snapshot_stream_function(snap, run))


def mean_vortex_centre(snaps, run):
    """Vortex centre (x/l, y/l) of the stream function averaged over ``snaps`` (a steady flow's
    centre without the particle noise of a single snapshot, about +-0.01 l at 40 x 40)."""
    fields = [snapshot_stream_function(snap, run) for snap in snaps]
    return vortex_centre_of(fields[0][0], np.mean([psi for _, psi in fields], axis=0))


# --- the case's diagnostics -------------------------------------------------------------------------
def ghia_points(re_ghia):
    """Ghia et al.'s interior centre-line points at Re = ``re_ghia``: (y, u) on x = l/2 and (x, v)
    on y = l/2, the wall points (0 and 1, boundary values, not results) left out."""
    tables = ghia_tables()
    (yg, us), (xg, vs) = tables["u"], tables["v"]
    iy = (yg > 0.0) & (yg < 1.0)
    ix = (xg > 0.0) & (xg < 1.0)
    return yg[iy], us[re_ghia][iy], xg[ix], vs[re_ghia][ix]


def ghia_line_points(run, re_ghia):
    """Ghia's interior points on x = l/2 and on y = l/2 (m)."""
    length = run.params["length"]
    yg, _, xg, _ = ghia_points(re_ghia)
    return (np.column_stack([np.full_like(yg, 0.5), yg]) * length,
            np.column_stack([xg, np.full_like(xg, 0.5)]) * length)


def ghia_profiles(snap, run, re_ghia):
    """u/U and v/U of the snapshot at Ghia's interior centre-line points."""
    vertical, horizontal = ghia_line_points(run, re_ghia)
    at = interpolate_sets(snap, run, {"vertical": vertical, "horizontal": horizontal})
    lid = run.params["lid_velocity"]
    return at["vertical"][0] / lid, at["horizontal"][1] / lid


def ghia_errors(u, v, re_ghia):
    """(max |u - u_Ghia|, max |v - v_Ghia|) over Ghia's interior points, in units of U."""
    _, ug, _, vg = ghia_points(re_ghia)
    return float(np.max(np.abs(u - ug))), float(np.max(np.abs(v - vg)))


def profiles(snap, run):
    """Centre lines and the vortex centre of one snapshot (and Ghia's errors when Re is one of
    theirs): one dict."""
    ghia = matching_ghia_re(run.params)
    s, vertical, horizontal = centreline_points(run)
    sets = {"vertical": vertical, "horizontal": horizontal, "vortex": vortex_points(run)}
    if ghia is not None:
        sets["ghia_vertical"], sets["ghia_horizontal"] = ghia_line_points(run, ghia)
    at = interpolate_sets(snap, run, sets)  # one pass over the pieces for every point
    out = centrelines_of(s, at["vertical"][0], at["horizontal"][1], run)
    out["vortex_x"], out["vortex_y"] = vortex_centre_of(*stream_function_of(at["vortex"][0], run))
    if ghia is not None:
        lid = run.params["lid_velocity"]
        u, v = at["ghia_vertical"][0] / lid, at["ghia_horizontal"][1] / lid
        out["ghia_u_error"], out["ghia_v_error"] = ghia_errors(u, v, ghia)
    return out


def _slug(name):
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def profiles_dataset(times, frames, run):
    import xarray as xr

    params = run.params

    def stack(key):
        return np.stack([f[key] for f in frames])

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
    ds.attrs["reynolds"] = float(reynolds(params))
    ds.attrs["reference_vortex_centres_re1"] = json.dumps(VORTEX_CENTRE_RE1)
    for name, centre in VORTEX_CENTRE_RE1.items():
        ds.attrs["re1_vortex_centre_" + _slug(name)] = np.asarray(centre, dtype=np.float64)
    ghia = matching_ghia_re(params)
    if ghia is not None:
        _add_ghia(ds, ghia)
        for key in ("u", "v"):
            ds[f"ghia_{key}_error"] = ("time", stack(f"ghia_{key}_error"), {
                "units": "1", "long_name": f"max |{key} - {key}_Ghia| / U over Ghia's interior points"})
    return ds


def _add_ghia(ds, re_ghia):
    """Ghia et al.'s centre-line profiles (and vortex centre, where tabulated) at Re = ``re_ghia``."""
    tables = ghia_tables()
    yg, ug = tables["u"][0], tables["u"][1][re_ghia]
    xg, vg = tables["v"][0], tables["v"][1][re_ghia]
    iy, ix = np.argsort(yg), np.argsort(xg)
    ds.coords["ghia_y"] = ("ghia_y", yg[iy], {"units": "1", "long_name": "y / l (Ghia et al.)"})
    ds.coords["ghia_x"] = ("ghia_x", xg[ix], {"units": "1", "long_name": "x / l (Ghia et al.)"})
    ds["ghia_u"] = ("ghia_y", ug[iy], {"units": "1", "long_name": f"Ghia et al. (1982) u / U, Re={re_ghia}"})
    ds["ghia_v"] = ("ghia_x", vg[ix], {"units": "1", "long_name": f"Ghia et al. (1982) v / U, Re={re_ghia}"})
    ds.attrs["ghia_re"] = int(re_ghia)
    if re_ghia in VORTEX_CENTRE_GHIA:
        ds.attrs["ghia_vortex_centre"] = np.asarray(VORTEX_CENTRE_GHIA[re_ghia], dtype=np.float64)


def summary_window(params):
    return FIGURE_WINDOW * params["length"] ** 2 / params["nu"]


def figures(snaps, run):
    """``vortex_centre`` of the stream function averaged over the snapshots of the last
    FIGURE_WINDOW viscous times (``vortex_centre_window``: their first and last time), and
    ``vortex_centre_last`` of the last snapshot alone. When Re is one of Ghia's: ``ghia_error_last``
    [max |u - u_Ghia|, max |v - v_Ghia|] / U of the last snapshot, and ``ghia_error_mean`` of the
    centre lines averaged over the snapshots of the last l/U (``ghia_error_window``)."""
    mean = mean_vortex_centre(snaps, run)
    last = snapshot_vortex_centre(snaps[-1], run)
    out = {"vortex_centre": list(mean), "vortex_centre_last": list(last),
           "vortex_centre_window": [snaps[0]["time"], snaps[-1]["time"]]}
    ghia = matching_ghia_re(run.params)
    if ghia is not None:
        t_last = float(snaps[-1]["time"])
        crossing = run.params["length"] / abs(run.params["lid_velocity"])
        window = [snap for snap in snaps if snap["time"] >= t_last - crossing]
        lines = [ghia_profiles(snap, run, ghia) for snap in window]
        out["ghia_error_last"] = list(ghia_errors(*lines[-1], ghia))
        out["ghia_error_mean"] = list(ghia_errors(np.mean([u for u, _ in lines], axis=0),
                                                  np.mean([v for _, v in lines], axis=0), ghia))
        out["ghia_error_window"] = [float(window[0]["time"]), t_last]
    return out


def plots(fields, profiles, run):
    """``cavity_centrelines.png`` and ``cavity_velocity.png`` (solver/cases/cavity_plots.py)."""
    from solver.cases import cavity_plots

    return {"cavity_centrelines.png": cavity_plots.centrelines(profiles, run.params),
            "cavity_velocity.png": cavity_plots.velocity(fields, profiles, run.params)}


# --- validation checks (`wcsph validate`; solver/validation/checks.py) ------------------------------
from solver.validation.checks import Target, declare  # noqa: E402  (the block stays at the end)

GHIA = "Ghia, Ghia & Shin (1982)"
RE1 = "Schreiber & Keller (1983); the paper (0.50, 0.765)"
_PLOTS = ("cavity_centrelines.png", "cavity_velocity.png")
# Re = U l / nu with U = 1 mm/s and l = 1 mm (l/U = 1 s): Re = 100, 400, 1000 are nu = 1e-8, 2.5e-9,
# 1e-9 m^2/s. t_end in l/U until the case's own t_end follows Re: 10 at Re = 100 (issue 9's runs),
# 20 at 400, 30 at 1000; the output interval keeps five or more snapshots in the last l/U.
GHIA_SETUPS = {100: {"nu": 1e-8, "t_end": 10.0}, 400: {"nu": 2.5e-9, "t_end": 20.0, "output_interval": 0.2},
               1000: {"nu": 1e-9, "t_end": 30.0, "output_interval": 0.2}}


def centres_after(t0):
    """The vortex centre (x/l, y/l) of every snapshot at t >= t0 (profiles.nc)."""
    def figure(run):
        prof = run.profiles()
        later = prof.time.values >= t0
        return [(float(x), float(y)) for x, y in zip(prof.vortex_x.values[later], prof.vortex_y.values[later])]
    return figure


def centre_last_crossing(run):
    """Mean of the snapshots' vortex centres over the last l/U (the summary's ``vortex_centre``
    averages over half a viscous time, which at Re = 1000 is longer than the run)."""
    prof = run.profiles()
    p = run.summary["parameters"]
    later = prof.time.values >= prof.time.values[-1] - p["length"] / abs(p["lid_velocity"]) - 1e-9
    return float(prof.vortex_x.values[later].mean()), float(prof.vortex_y.values[later].mean())


def _density(name, setup, quick=False):
    return declare(name, lambda run: run.summary["density_range"], "fluid density range / rho0 (the run "
                 "succeeding: no fluid particle left)", (0.97, 1.03), "issue 9", Target("range"),
                 setup=setup, quick=quick)


def _ghia_checks(re, n, target):
    setup = {**GHIA_SETUPS[re], "resolution": n}
    tag = f"re{re}_{n}"
    return (
        declare(f"{tag}_ghia_mean", lambda run: run.figures["ghia_error_mean"],
              "max |u - Ghia|, |v - Ghia| / U, centre lines averaged over the last l/U", 0.0, GHIA,
              Target("max", target), setup=setup, plots=_PLOTS),
        declare(f"{tag}_ghia_last", lambda run: run.figures["ghia_error_last"],
              "max |u - Ghia|, |v - Ghia| / U, last snapshot (1.5 x the mean's target)", 0.0, GHIA,
              Target("max", 1.5 * target), setup=setup),
        _density(f"{tag}_density", setup),
    )


VALIDATION = (
    declare("re1_40", lambda run: run.figures["vortex_centre"],
          "vortex centre (x/l, y/l), stream function averaged over the last half viscous time",
          (0.50, 0.765), RE1, Target("abs", 0.01), quick=True, plots=_PLOTS),
    _density("re1_40_density", {}, quick=True),
    declare("re1_40_every", centres_after(1.0), "vortex centre (x/l, y/l) of each snapshot at t >= 1 s",
          (0.50, 0.765), RE1, Target("abs", 0.01, every=True)),
    declare("re1_80_every", centres_after(1.0), "vortex centre (x/l, y/l) of each snapshot at t >= 1 s",
          (0.50, 0.765), RE1, Target("abs", 0.005, every=True), setup={"resolution": 80}, plots=_PLOTS),
    *_ghia_checks(100, 50, 0.010),
    *_ghia_checks(100, 100, 0.006),
    *_ghia_checks(400, 100, 0.015),
    *_ghia_checks(1000, 100, 0.025),
    declare("re1000_200_vortex", centre_last_crossing,
          "primary vortex centre (x/l, y/l), snapshots' centres averaged over the last l/U",
          VORTEX_CENTRE_GHIA[1000], GHIA, Target("abs", 0.01),
          setup={**GHIA_SETUPS[1000], "resolution": 200, "output_interval": 0.25}, plots=_PLOTS),
    _density("re1000_200_density", {**GHIA_SETUPS[1000], "resolution": 200, "output_interval": 0.25}),
)

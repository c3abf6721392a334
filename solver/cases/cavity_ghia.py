"""Ghia, Ghia & Shin (1982)'s lid-driven cavity tables (package data, solver/cases/data/) and what the
cavity case compares with them: the centre-line points, the errors, the profiles for profiles.nc.
J. Comput. Phys. 48:387-411; tables I (u on x = l/2) and II (v on y = l/2), primary vortex centres
from their table V."""
import numpy as np

from solver.cases import reference

VORTEX_CENTRE_GHIA = {100: (0.6172, 0.7344), 400: (0.5547, 0.6055), 1000: (0.5313, 0.5625)}
GHIA_FILES = {"u": "ghia1982_u_vertical_centerline.csv", "v": "ghia1982_v_horizontal_centerline.csv"}


def ghia_tables():
    """Ghia et al. (1982) centre-line tables: {'u': (y, {Re: u}), 'v': (x, {Re: v})}."""
    out = {}
    for key, name in GHIA_FILES.items():
        header, data = reference.table(name)
        out[key] = (data[:, 0], {int(h[2:]): data[:, i + 1] for i, h in enumerate(header[1:])})
    return out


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


def ghia_errors(u, v, re_ghia):
    """(max |u - u_Ghia|, max |v - v_Ghia|) over Ghia's interior points, in units of U."""
    _, ug, _, vg = ghia_points(re_ghia)
    return float(np.max(np.abs(u - ug))), float(np.max(np.abs(v - vg)))


def add_ghia(ds, re_ghia):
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

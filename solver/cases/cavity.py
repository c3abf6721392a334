"""Lid-driven cavity (paper section 7).

Square of side l, lid (top wall) sliding at U along +x, other walls at rest; Re = U l / nu. The lid's
particles carry U but stay in place. Reference: primary vortex centre at Re = 1 (Schreiber & Keller
1983; Marques & Doricio 2006); Ghia, Ghia & Shin (1982) centre-line tables for Re >= 100.
"""
from pathlib import Path

import numpy as np

from solver.domain import Domain
from solver.particles import FLUID, WALL, Particles, grid_points

NAME = "cavity"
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
VORTEX_CENTRE_GHIA = {100: (0.6172, 0.7344), 1000: (0.5313, 0.5625)}


def scales(params):
    return params["lid_velocity"], params["length"], 0.0


def reynolds(params):
    return params["lid_velocity"] * params["length"] / params["nu"]


def layout(params, dx, layers, mass, h, repulsive=False):
    """Fluid lattice in the square, side and bottom walls, and the lid (corners belong to the lid)."""
    n, length, lid = params["resolution"], params["length"], params["lid_velocity"]
    fluid = grid_points(n, n, dx, 0.0, 0.0)
    if repulsive:
        layers_used = 1
        s = np.arange(n) + 0.5
        side = np.arange(-1, n) + 0.5
        lower = np.concatenate([
            np.column_stack([np.full(n + 1, -0.5 * dx), side * dx]),          # left, with corner
            np.column_stack([np.full(n + 1, length + 0.5 * dx), side * dx]),  # right, with corner
            np.column_stack([s * dx, np.full(n, -0.5 * dx)]),                  # bottom
        ])
        top = np.column_stack([(np.arange(-1, n + 1) + 0.5) * dx, np.full(n + 2, length + 0.5 * dx)])
    else:
        layers_used = layers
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
    particles = Particles.lattice(x, kind, wall_v, params["rho0"], mass, h)
    margin = (layers_used + 1) * dx
    domain = Domain(lower=(-margin, -margin), upper=(length + margin, length + margin),
                    fluid_lower=(0.0, 0.0), fluid_upper=(length, length))
    return particles, domain


def reference_dir():
    """../shared/reference next to the repository, where the Ghia tables live (None if absent)."""
    for base in Path(__file__).resolve().parents:
        candidate = base.parent / "shared" / "reference"
        if candidate.is_dir():
            return candidate
    return None


def ghia_tables():
    """Ghia et al. (1982) centre-line tables: {'u': (y, {Re: u}), 'v': (x, {Re: v})}, or None."""
    ref = reference_dir()
    if ref is None:
        return None
    out = {}
    for key, name in (("u", "ghia1982_u_vertical_centerline.csv"),
                      ("v", "ghia1982_v_horizontal_centerline.csv")):
        path = ref / name
        header = path.read_text().splitlines()[1].split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=2)
        out[key] = (data[:, 0], {int(h[2:]): data[:, i + 1] for i, h in enumerate(header[1:])})
    return out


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

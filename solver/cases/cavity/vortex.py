"""The cavity's primary vortex: the stream function psi = int_0^y u dy' on a cell-centred grid of
the fluid's velocity (Shepard sums, solver/io/fields.py), and the centre of the clockwise vortex at
its minimum, fitted by a quadratic surface (solver/cases/cavity/__init__.py's diagnostics)."""
import math

import numpy as np

from solver.io.fields import interpolate_fluid

VORTEX_GRID = 101          # points across the cavity for the stream function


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

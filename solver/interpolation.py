"""SPH interpolation of particle fields onto arbitrary points (paper eq. 2), Shepard-normalised:

    f(r) = sum_b (m_b/rho_b) f_b W(r - r_b, h) / sum_b (m_b/rho_b) W(r - r_b, h)

The normalisation removes the kernel deficiency next to walls and free boundaries. Points with no
particle within the support get NaN.
"""
import numpy as np
from numba import njit

from solver.kernels import SUPPORT, norm, w
from solver.neighbours import Grid, cell_of, sort_into_cells


@njit(cache=True)
def _interpolate(points, x, vol, values, h, kernel, dim, origin, cell, ncx, ncy, order, start, out):
    s = norm(kernel, dim)
    nq = points.shape[0]
    nv = values.shape[1]
    acc = np.zeros(nv)
    for q in range(nq):
        cx = int(np.floor((points[q, 0] - origin[0]) / cell))
        cy = int(np.floor((points[q, 1] - origin[1]) / cell))
        acc[:] = 0.0
        sw = 0.0
        for oy in range(-1, 2):
            yy = cy + oy
            if yy < 0 or yy >= ncy:
                continue
            for ox in range(-1, 2):
                xx = cx + ox
                if xx < 0 or xx >= ncx:
                    continue
                c = yy * ncx + xx
                for a in range(start[c], start[c + 1]):
                    j = order[a]
                    dx = points[q, 0] - x[j, 0]
                    dy = points[q, 1] - x[j, 1]
                    r = (dx * dx + dy * dy) ** 0.5
                    if r >= SUPPORT * h:
                        continue
                    wv = vol[j] * w(kernel, r, h, s, dim)
                    sw += wv
                    for k in range(nv):
                        acc[k] += wv * values[j, k]
        for k in range(nv):
            out[q, k] = acc[k] / sw if sw > 0.0 else np.nan


def interpolate(points, x, vol, values, h, kernel_id):
    """Values (N, k) carried by particles at x (N, 2) with volumes m/rho, at points (M, 2)."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    x = np.ascontiguousarray(x, dtype=np.float64)
    values = np.ascontiguousarray(np.atleast_2d(values.T).T, dtype=np.float64)
    lower = np.minimum(points.min(axis=0), x.min(axis=0)) - SUPPORT * h
    upper = np.maximum(points.max(axis=0), x.max(axis=0)) + SUPPORT * h
    grid = Grid(lower, upper, SUPPORT * h)
    n = x.shape[0]
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    cell_of(x, n, grid.origin, grid.cell, grid.shape[0], grid.shape[1], cx, cy)
    order, start = sort_into_cells(cx, cy, np.arange(n, dtype=np.int64), *grid.shape)
    out = np.empty((points.shape[0], values.shape[1]))
    _interpolate(points, x, np.ascontiguousarray(vol, dtype=np.float64), values, float(h), kernel_id,
                 2, grid.origin, grid.cell, grid.shape[0], grid.shape[1], order, start, out)
    return out


# --- the same sums, particle by particle (pieces of a snapshot in id order) ------------------------
@njit(cache=True)
def _scatter(points, porder, pstart, origin, cell, ncx, ncy, x, vol, values, h, kernel, dim, acc, sw):
    """Add every particle's V_b f_b W and V_b W to the points within its support, particle after
    particle: each point's sums run in the particles' order, whatever batches they come in."""
    s = norm(kernel, dim)
    nv = values.shape[1]
    for j in range(x.shape[0]):
        cx = int(np.floor((x[j, 0] - origin[0]) / cell))
        cy = int(np.floor((x[j, 1] - origin[1]) / cell))
        for oy in range(-1, 2):
            yy = cy + oy
            if yy < 0 or yy >= ncy:
                continue
            for ox in range(-1, 2):
                xx = cx + ox
                if xx < 0 or xx >= ncx:
                    continue
                c = yy * ncx + xx
                for a in range(pstart[c], pstart[c + 1]):
                    q = porder[a]
                    dx = points[q, 0] - x[j, 0]
                    dy = points[q, 1] - x[j, 1]
                    r = (dx * dx + dy * dy) ** 0.5
                    if r >= SUPPORT * h:
                        continue
                    wv = vol[j] * w(kernel, r, h, s, dim)
                    sw[q] += wv
                    for k in range(nv):
                        acc[q, k] += wv * values[j, k]


@njit(cache=True)
def _scatter_grid(xs, ys, x, vol, values, h, kernel, dim, acc, sw):
    """:func:`_scatter` onto the points of a regular grid (xs along x, ys along y, point iy * nx +
    ix): a particle's points in reach are an index box, no cell lists; the same sums, bitwise."""
    s = norm(kernel, dim)
    nv = values.shape[1]
    nx, ny = xs.shape[0], ys.shape[0]
    reach = SUPPORT * h
    sx = (xs[-1] - xs[0]) / (nx - 1) if nx > 1 else 1.0
    sy = (ys[-1] - ys[0]) / (ny - 1) if ny > 1 else 1.0
    for j in range(x.shape[0]):
        # one index of margin each side: the exact distance test below decides
        ix0 = max(0, int(np.floor((x[j, 0] - reach - xs[0]) / sx)) - 1)
        ix1 = min(nx - 1, int(np.ceil((x[j, 0] + reach - xs[0]) / sx)) + 1)
        iy0 = max(0, int(np.floor((x[j, 1] - reach - ys[0]) / sy)) - 1)
        iy1 = min(ny - 1, int(np.ceil((x[j, 1] + reach - ys[0]) / sy)) + 1)
        for iy in range(iy0, iy1 + 1):
            dy = ys[iy] - x[j, 1]
            for ix in range(ix0, ix1 + 1):
                dx = xs[ix] - x[j, 0]
                r = (dx * dx + dy * dy) ** 0.5
                if r >= reach:
                    continue
                q = iy * nx + ix
                wv = vol[j] * w(kernel, r, h, s, dim)
                sw[q] += wv
                for k in range(nv):
                    acc[q, k] += wv * values[j, k]


class ShepardSums:
    """The numerator and denominator of the Shepard interpolation at fixed points, accumulated
    from batches of particles (``add``) in the order given; ``values()`` is then the interpolation,
    NaN where no particle was within the support. Fed the particles in one batch, or in id order in
    any batches, the result is the same bitwise (each point's sums are sequential)."""

    def __init__(self, points, columns, h, kernel_id, axes=None):
        """``axes`` (xs, ys): the points are the regular grid np.meshgrid(xs, ys) (raveled), summed
        without cell lists (``points`` may then be None)."""
        self.h, self.kernel_id = float(h), int(kernel_id)
        self.axes = None if axes is None else tuple(np.ascontiguousarray(a, dtype=np.float64) for a in axes)
        if self.axes is not None:
            m = len(self.axes[0]) * len(self.axes[1])
            self.acc, self.sw = np.zeros((m, columns)), np.zeros(m)
            return
        self.points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        m = self.points.shape[0]
        self.acc = np.zeros((m, columns))
        self.sw = np.zeros(m)
        reach = SUPPORT * self.h
        if m:
            lower, upper = self.points.min(axis=0) - reach, self.points.max(axis=0) + reach
        else:
            lower, upper = np.zeros(2), np.ones(2) * reach
        self.grid = Grid(lower, upper, reach)
        cx = np.empty(m, dtype=np.int64)
        cy = np.empty(m, dtype=np.int64)
        cell_of(self.points, m, self.grid.origin, self.grid.cell, *self.grid.shape, cx, cy)
        self.order, self.start = sort_into_cells(cx, cy, np.arange(m, dtype=np.int64), *self.grid.shape)

    def add(self, x, vol, values):
        if len(x) == 0:
            return
        values = np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(len(x), -1))
        if self.axes is not None:
            _scatter_grid(*self.axes, np.ascontiguousarray(x, dtype=np.float64),
                          np.ascontiguousarray(vol, dtype=np.float64), values, self.h, self.kernel_id, 2,
                          self.acc, self.sw)
            return
        g = self.grid
        _scatter(self.points, self.order, self.start, g.origin, g.cell, g.shape[0], g.shape[1],
                 np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(vol, dtype=np.float64),
                 values, self.h, self.kernel_id, 2, self.acc, self.sw)

    def values(self):
        out = np.full(self.acc.shape, np.nan)
        np.divide(self.acc, self.sw[:, None], out=out, where=self.sw[:, None] > 0.0)
        return out

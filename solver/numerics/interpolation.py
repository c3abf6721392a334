"""SPH interpolation of particle fields onto arbitrary points (paper eq. 2), Shepard-normalised:

    f(r) = sum_b (m_b/rho_b) f_b W(r - r_b, h) / sum_b (m_b/rho_b) W(r - r_b, h)

The normalisation removes the kernel deficiency next to walls and free boundaries. Points with no
particle within the support get NaN.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.numerics.kernels import SUPPORT, norm, w
from solver.numerics.neighbours import Grid, neighbourhood_room, within


class Carriers(NamedTuple):
    """The particles that carry the values, as the compiled sums read them."""

    x: np.ndarray       # positions (N, 2)
    vol: np.ndarray     # volumes m/rho (N,)
    values: np.ndarray  # the values (N, k)


class Smoothing(NamedTuple):
    """The kernel of the sums."""

    h: float     # smoothing length
    kernel: int  # kernel id (solver.numerics.kernels)
    dim: int     # dimension


def carriers(x, vol, values):
    """:class:`Carriers` of contiguous float64 arrays; ``values`` (N,) or (N, k)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    values = np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(len(x), -1))
    return Carriers(x, np.ascontiguousarray(vol, dtype=np.float64), values)


@njit(cache=True)
def _interpolate(points, src, kern, cells, out):
    """The Shepard sums at each point over the particles in reach (``src`` sorted into ``cells``)."""
    s = norm(kern.kernel, kern.dim)
    reach = SUPPORT * kern.h
    nv = src.values.shape[1]
    acc = np.zeros(nv)
    rows, dist = neighbourhood_room(cells)
    for q in range(points.shape[0]):
        count = within(cells, src.x, points[q, 0], points[q, 1], reach, rows, dist)
        acc[:] = 0.0
        sw = 0.0
        for t in range(count):
            j = rows[t]
            wv = src.vol[j] * w(kern.kernel, dist[t], kern.h, s, kern.dim)
            sw += wv
            for k in range(nv):
                acc[k] += wv * src.values[j, k]
        for k in range(nv):
            out[q, k] = acc[k] / sw if sw > 0.0 else np.nan


def interpolate(points, x, vol, values, h, kernel_id):
    """Values (N, k) carried by particles at x (N, 2) with volumes m/rho, at points (M, 2)."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    src = carriers(x, vol, values)
    lower = np.minimum(points.min(axis=0), src.x.min(axis=0)) - SUPPORT * h
    upper = np.maximum(points.max(axis=0), src.x.max(axis=0)) + SUPPORT * h
    cells = Grid(lower, upper, SUPPORT * h).sort(src.x)[0]
    out = np.empty((points.shape[0], src.values.shape[1]))
    _interpolate(points, src, Smoothing(float(h), int(kernel_id), 2), cells, out)
    return out


# --- the same sums, particle by particle (pieces of a snapshot in id order) ------------------------
@njit(cache=True)
def _scatter(points, cells, src, kern, acc, sw):
    """Add every particle's V_b f_b W and V_b W to the points within its support (``points``
    sorted into ``cells``), particle after particle: each point's sums run in the particles'
    order, whatever batches they come in."""
    s = norm(kern.kernel, kern.dim)
    reach = SUPPORT * kern.h
    nv = src.values.shape[1]
    rows, dist = neighbourhood_room(cells)
    for j in range(src.x.shape[0]):
        count = within(cells, points, src.x[j, 0], src.x[j, 1], reach, rows, dist)
        for t in range(count):
            q = rows[t]
            wv = src.vol[j] * w(kern.kernel, dist[t], kern.h, s, kern.dim)
            sw[q] += wv
            for k in range(nv):
                acc[q, k] += wv * src.values[j, k]


@njit(cache=True)
def _scatter_grid(xs, ys, src, kern, acc, sw):
    """:func:`_scatter` onto the points of a regular grid (xs along x, ys along y, point iy * nx +
    ix): a particle's points in reach are an index box, no cell lists; the same sums, bitwise."""
    s = norm(kern.kernel, kern.dim)
    x, vol, values = src.x, src.vol, src.values
    nv = values.shape[1]
    nx, ny = xs.shape[0], ys.shape[0]
    reach = SUPPORT * kern.h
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
                wv = vol[j] * w(kern.kernel, r, kern.h, s, kern.dim)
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
        self.cells = Grid(lower, upper, reach).sort(self.points)[0]

    def add(self, x, vol, values):
        if len(x) == 0:
            return
        src = carriers(x, vol, values)
        kern = Smoothing(self.h, self.kernel_id, 2)
        if self.axes is not None:
            _scatter_grid(*self.axes, src, kern, self.acc, self.sw)
        else:
            _scatter(self.points, self.cells, src, kern, self.acc, self.sw)

    def values(self):
        out = np.full(self.acc.shape, np.nan)
        np.divide(self.acc, self.sw[:, None], out=out, where=self.sw[:, None] > 0.0)
        return out

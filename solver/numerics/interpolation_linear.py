"""First-order-consistent (moving-least-squares, linear basis) interpolation of particle fields.

At a point r the field is fitted by f(r') ~ c_0 + c . (r' - r) in the kernel-weighted least-squares
sense over the particles b within the support (Liu & Liu 2003, Smoothed Particle Hydrodynamics,
sec. 3.2; the "MLS" correction of Dilts 1999, Int. J. Numer. Meth. Engng 44, 1115):

    M(r) [c_0, c]^T = sum_b V_b W(r - r_b, h) P_b f_b,   M(r) = sum_b V_b W(r - r_b, h) P_b P_b^T,
    P_b = [1, x_b - x, y_b - y],   f(r) = c_0,

so linear fields are reproduced exactly on any particle arrangement. The Shepard sum of
solver/numerics/interpolation.py (c = 0) reproduces constants only: where the particles in reach lie on one
side of the point (next to a wall, of which only the fluid is summed), it returns the value at the
particles' kernel-weighted centroid instead, off by grad f . (r_centroid - r). In the cavity at
Re = 100, 50 x 50, Ghia's point y = 0.9766 l lies 0.6 dx below the lid where du/dy ~ 5 U/l: the
Shepard sum read u 0.014 U low (averaged over the last l/U), this fit 0.005 U (measured on the same
snapshots; every point farther from the walls changed by less than 0.001 U).

Where M is (nearly) singular, fewer than three particles not on a line in reach, the point falls
back to the Shepard value; points with no particle in reach get NaN, as in solver/numerics/interpolation.py.
"""
import numpy as np
from numba import njit

from solver.numerics.interpolation import Smoothing, carriers
from solver.numerics.kernels import SUPPORT, norm, w
from solver.numerics.neighbours import Grid, neighbourhood_room, within
from solver.contract.particles import FLUID
from solver.io.snapshots import as_snapshot

# Smallest det(M) / (sum V W)^3 (dimensionless in h^4) at which the linear fit is trusted.
SINGULAR = 1e-6


@njit(cache=True)
def _solve3(m, b):
    """x of the symmetric 3 x 3 system m x = b (Cramer's rule), first component only, and det m."""
    det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
           - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
           + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
    num = (b[0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
           - m[0, 1] * (b[1] * m[2, 2] - m[1, 2] * b[2])
           + m[0, 2] * (b[1] * m[2, 1] - m[1, 1] * b[2]))
    return num, det


@njit(cache=True)
def _interpolate(points, src, kern, cells, out):
    """The linear fit at each point over the particles in reach (``src`` sorted into ``cells``)."""
    s = norm(kern.kernel, kern.dim)
    h = kern.h
    nv = src.values.shape[1]
    m = np.zeros((3, 3))
    rhs = np.zeros((nv, 3))
    rows, dist = neighbourhood_room(cells)
    for q in range(points.shape[0]):
        count = within(cells, src.x, points[q, 0], points[q, 1], SUPPORT * h, rows, dist)
        m[:, :] = 0.0
        rhs[:, :] = 0.0
        for t in range(count):
            j = rows[t]
            wv = src.vol[j] * w(kern.kernel, dist[t], h, s, kern.dim)
            # in units of h: M stays well scaled
            basis = (1.0, (src.x[j, 0] - points[q, 0]) / h, (src.x[j, 1] - points[q, 1]) / h)
            for u in range(3):
                for t2 in range(3):
                    m[u, t2] += wv * basis[u] * basis[t2]
                for k in range(nv):
                    rhs[k, u] += wv * basis[u] * src.values[j, k]
        sw = m[0, 0]
        for k in range(nv):
            if sw <= 0.0:
                out[q, k] = np.nan
                continue
            num, det = _solve3(m, rhs[k])
            if abs(det) > SINGULAR * sw * sw * sw:
                out[q, k] = num / det
            else:
                out[q, k] = rhs[k, 0] / sw  # Shepard


def interpolate_linear(points, x, vol, values, h, kernel_id):
    """Values (N, k) carried by particles at x (N, 2) with volumes V, at points (M, 2), by the
    linear moving-least-squares fit; returns (M, k)."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    src = carriers(x, vol, values)
    cell = SUPPORT * h
    # The cells on one lattice through the origin, whatever the particles and points: a point's sums
    # then run over the same cells in the same order for any selection that holds its neighbours,
    # so the fit at a point does not depend on which other points were asked for with it.
    lower = np.floor((np.minimum(points.min(axis=0), src.x.min(axis=0)) - cell) / cell) * cell
    upper = np.maximum(points.max(axis=0), src.x.max(axis=0)) + cell
    cells = Grid(lower, upper, cell).sort(src.x)[0]
    out = np.empty((points.shape[0], src.values.shape[1]))
    _interpolate(points, src, Smoothing(float(h), int(kernel_id), 2), cells, out)
    return out


def fluid_near(snap, point_sets, h):
    """The fluid particles within reach (the support 2 h) of the bounding box of any of
    ``point_sets``: (x (N, 2), V (N,), velocity (N, 2)), rows in id order. ``snap``: a
    solver.io.snapshots.Snapshot (its pieces are read once, and only these rows are kept) or a dict."""
    reach = SUPPORT * h
    boxes = [(np.min(p, axis=0) - reach, np.max(p, axis=0) + reach) for p in point_sets if len(p)]

    def near(piece):
        x = np.asarray(piece["position"])
        inside = np.zeros(len(x), dtype=bool)
        for lo, hi in boxes:
            inside |= np.all((x >= lo) & (x <= hi), axis=1)
        return inside & (np.asarray(piece["kind"]) == FLUID)

    rows = as_snapshot(snap).select(near, ("kind", "position", "velocity", "mass", "density"))
    if len(rows["id"]) == 0:
        raise ValueError("snapshot holds no fluid particles near the points to interpolate")
    vol = np.asarray(rows["mass"], dtype=np.float64) / np.asarray(rows["density"], dtype=np.float64)
    return np.asarray(rows["position"], dtype=np.float64), vol, np.asarray(rows["velocity"], dtype=np.float64)


def interpolate_fluid_linear(snap, point_sets, kernel_id, h):
    """The fluid velocity (u, v) at each set of points ``point_sets[k]`` (M_k, 2), by the linear
    fit, the snapshot read once: a list of (M_k, 2) arrays."""
    x, vol, velocity = fluid_near(snap, point_sets, h)
    return [interpolate_linear(points, x, vol, velocity, h, kernel_id) for points in point_sets]

"""Halo rows: copies of particles owned elsewhere that the owned particles interact with.

On one process the only halo is the periodic images: along a periodic axis of period L, particles
within ``band`` of the lower end are copied to x + L and those within ``band`` of the upper end to
x - L (both axes periodic: corners too). The MPI strips (solver/parallel/strips.py: Strips) provide the same methods for neighbours on other ranks, plus
migration at rebuilds, the gather of output snapshots and the per-step agreement on stop/failure.

An image's position is always computed as (owner's x) + shift, whoever computes it, so that a pair's
distance, and with it every sum, is bitwise the same however the domain is split.
"""
import numpy as np
from numba import njit

# the per-particle arrays a halo copies, and those refreshed before each force evaluation
ALL_FIELDS = ("id", "kind", "x", "v", "rho", "p", "m", "h", "wall_v")


def image_shifts(domain):
    """The shifts (sx, sy) of the periodic images, (0, 0) excluded, in a fixed order."""
    per_axis = [(0.0,) if domain.period(d) is None else (0.0, domain.period(d), -domain.period(d))
                for d in range(domain.dim)]
    return [(sx, sy) for sx in per_axis[0] for sy in per_axis[1] if (sx, sy) != (0.0, 0.0)]


def image_rows(x, domain, band, shift, x_window=None):
    """Rows of x whose image under ``shift`` lies within ``band`` of the period (or of ``x_window``
    along x, a strip's interval, when given) along every shifted axis."""
    keep = np.ones(x.shape[0], dtype=bool)
    for d, s in enumerate(shift):
        if d == 0 and x_window is not None:
            lo, hi = x_window
        elif s == 0.0:
            continue
        else:
            lo, hi = domain.fluid_lower[d], domain.fluid_upper[d]
        xs = x[:, d] + s if s != 0.0 else x[:, d]
        keep &= (xs >= lo - band) & (xs < hi + band)
    return np.flatnonzero(keep)


@njit(cache=True)
def _gather1(a, src, buf, c):
    for k in range(src.shape[0]):
        buf[k, c] = a[src[k]]


@njit(cache=True)
def _gather2(a, src, buf, c):
    for k in range(src.shape[0]):
        for d in range(a.shape[1]):
            buf[k, c + d] = a[src[k], d]


@njit(cache=True)
def _scatter1(recv, c, a, start):
    for k in range(recv.shape[0]):
        a[start + k] = recv[k, c]


@njit(cache=True)
def _scatter2(recv, c, a, start, shifted, shift, axes):
    for k in range(recv.shape[0]):
        for d in range(a.shape[1]):
            a[start + k, d] = recv[k, c + d]
            if shifted and axes[d]:  # the owner's position, then + shift: PeriodicImages' sum
                a[start + k, d] += shift[k, d]


def gather_rows(a, src, buf, c):
    """Rows ``src`` of ``a`` into columns c.. of the float64 buffer (ids and kinds are exact in
    float64); returns the next free column. One compiled copy: no temporary per refresh."""
    if a.ndim == 1:
        _gather1(a, src, buf, c)
        return c + 1
    _gather2(a, src, buf, c)
    return c + a.shape[1]


def scatter_rows(recv, c, a, start, shift=None, axes=None):
    """Columns c.. of ``recv`` into rows start.. of ``a`` (plus ``shift`` along ``axes`` when
    given: the positions of periodic images); returns the next column."""
    if a.ndim == 1:
        _scatter1(recv, c, a, start)
        return c + 1
    shifted = shift is not None
    _scatter2(recv, c, a, start, shifted, shift if shifted else _NO_SHIFT, axes if shifted else _NO_AXES)
    return c + a.shape[1]


_NO_SHIFT, _NO_AXES = np.zeros((0, 2)), np.zeros(2, dtype=np.bool_)


class PeriodicImages:
    """Halo of a single process: periodic images along the periodic axes (none without any).

    An owned row within ``band`` of a periodic end is copied shifted by one period (and, doubly
    periodic, by both periods next to a corner); halo rows are unique per (id, shift).
    """

    size = 1
    rank = 0

    def __init__(self, domain):
        self.domain = domain
        self.shifts = image_shifts(domain)
        self.src = np.zeros(0, dtype=np.int64)
        self.shift = np.zeros((0, domain.dim))

    def select(self, x_owned, band, rows=None):
        """Choose the owned rows to copy and their shifts (call after a neighbour rebuild);
        ``rows`` is for the MPI strips' interface (their values sent with the selection)."""
        srcs, shifts = [np.zeros(0, dtype=np.int64)], [np.zeros((0, self.domain.dim))]
        for shift in self.shifts:
            rows = image_rows(x_owned, self.domain, band, shift)
            srcs.append(rows)
            shifts.append(np.tile(np.asarray(shift), (rows.size, 1)))
        self.src = np.concatenate(srcs)
        self.shift = np.concatenate(shifts)
        return self.src.size

    def refresh(self, arrays, n_own, names):
        """Write the halo rows (n_own onward) of each named array from their owners."""
        if not self.src.size:  # no images (no periodic axis): nothing to do, at no cost
            return
        rows = slice(n_own, n_own + self.src.size)
        for name in names:
            a = arrays[name]
            a[rows] = a[self.src]
            if name == "x":
                for d in range(a.shape[1]):
                    if self.domain.periodic[d]:
                        a[rows, d] += self.shift[:, d]
    def migrate(self, particles):
        """The owned particles after a rebuild's migration (one process: all of them)."""
        return particles

    def gather(self, particles):
        """Every rank's owned particles, on rank 0 (None elsewhere)."""
        return particles

    def agree(self, stop, error, displacement=0.0, least=None):
        """The stop request, the state check's error, the largest displacement since the lists
        were built and the least of ``least`` (None: none given), agreed by every rank (one
        reduction under MPI)."""
        return stop, error, displacement, least

    def min(self, value):
        return value

    def max(self, value):
        return value

    def sum(self, value):
        return value

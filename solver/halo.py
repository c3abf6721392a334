"""Halo rows: copies of particles owned elsewhere that the owned particles interact with.

On one process the only halo is the periodic images: with periodic x, particles within ``band`` of
x = 0 are copied to x + L and those within ``band`` of x = L to x - L. The MPI strips
(solver/decomposition.py: Strips) provide the same methods for neighbours on other ranks, plus
migration at rebuilds, the gather of output snapshots and the per-step agreement on stop/failure.

An image's position is always computed as (owner's x) + shift, whoever computes it, so that a pair's
distance, and with it every sum, is bitwise the same however the domain is split.
"""
import numpy as np

# the per-particle arrays a halo copies, and those refreshed before each force evaluation
ALL_FIELDS = ("id", "kind", "x", "v", "rho", "p", "m", "h", "wall_v")


class PeriodicImages:
    """Halo of a single process: periodic images along x (none without periodicity)."""

    size = 1
    rank = 0

    def __init__(self, period=None):
        self.period = period
        self.src = np.zeros(0, dtype=np.int64)
        self.shift = np.zeros(0)

    def select(self, x_owned, band):
        """Choose the owned rows to copy and their shifts (call after a neighbour rebuild)."""
        if self.period is None:
            self.src = np.zeros(0, dtype=np.int64)
            self.shift = np.zeros(0)
            return 0
        xs = x_owned[:, 0]
        low = np.flatnonzero(xs < band)
        high = np.flatnonzero(xs >= self.period - band)
        self.src = np.concatenate([low, high])
        self.shift = np.concatenate([np.full(low.size, self.period), np.full(high.size, -self.period)])
        return self.src.size

    def refresh(self, arrays, n_own, names):
        """Write the halo rows (n_own onward) of each named array from their owners."""
        rows = slice(n_own, n_own + self.src.size)
        for name in names:
            a = arrays[name]
            a[rows] = a[self.src]
            if name == "x":
                a[rows, 0] += self.shift

    def migrate(self, particles):
        """The owned particles after a rebuild's migration (one process: all of them)."""
        return particles

    def gather(self, particles):
        """Every rank's owned particles, on rank 0 (None elsewhere)."""
        return particles

    def agree(self, stop, error):
        """The stop request and the state check's error, agreed by every rank."""
        return stop, error

    def min(self, value):
        return value

    def max(self, value):
        return value

    def sum(self, value):
        return value

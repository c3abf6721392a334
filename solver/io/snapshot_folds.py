"""What is computed from a snapshot's pieces, as objects: a fold has the column ``names`` it reads,
``add(piece)`` for each piece in id order, and ``result()`` once the pieces have passed.

``Snapshot.sum``, ``max``, ``select`` and ``interpolate_fluid`` (solver/io/snapshots.py) run one fold
over the snapshot alone; a consumer of a snapshot pass (solver/io/one_pass.py) yields folds instead,
so that one stream of the pieces serves every consumer. The arithmetic is the fold's in both cases,
so the results are bitwise the same whichever way the pieces come.
"""
import numpy as np

from solver.contract.kernel_ids import SUPPORT
from solver.contract.particles import FLUID


class Each:
    """``fn(piece)`` for every piece; no result (a file writer's rows)."""

    def __init__(self, names, fn):
        self.names, self.add = tuple(names), fn

    def result(self):
        return None


class Reduce:
    """``op`` (np.add, np.maximum) over the pieces of np.asarray(fn(piece)), in piece order."""

    def __init__(self, fn, names, op):
        self.fn, self.names, self.op = fn, tuple(names), op
        self.total = []

    def add(self, piece):
        value = np.asarray(self.fn(piece), dtype=np.float64)
        self.total.append(value if not self.total else self.op(self.total.pop(), value))

    def result(self):
        if not self.total:
            raise ValueError("the snapshot has no rows")
        return self.total[0]


class Sum(Reduce):
    def __init__(self, fn, names):
        super().__init__(fn, names, np.add)


class Max(Reduce):
    def __init__(self, fn, names):
        super().__init__(fn, names, np.maximum)


class Select:
    """The rows (key -> array, sorted by id) where fn(piece) is True, for small subsets."""

    def __init__(self, fn, names):
        self.fn, self.names = fn, tuple(dict.fromkeys(("id", *names)))
        self.parts = {name: [] for name in self.names}

    def add(self, piece):
        mask = np.asarray(self.fn(piece), dtype=bool)
        for name in self.names:
            self.parts[name].append(piece[name][mask])

    def result(self):
        return {name: np.concatenate(p) for name, p in self.parts.items()}


class Interpolation:
    """Fields ``fields`` (of u, v, p, rho) of the fluid particles at ``points`` (M, 2), Shepard-
    normalised (solver/io/fields.py): dict name -> (M,); NaN where no fluid particle is in reach.
    ``axes`` (xs, ys): the points are np.meshgrid(xs, ys), raveled (a faster sum, the same)."""

    def __init__(self, points, kernel_id, h, domain=None, fields=("u", "v", "p", "rho"), axes=None):
        # numba: only in a process that interpolates (the case modules, which the service imports,
        # import this one)
        from solver.numerics.interpolation import ShepardSums

        self.fields, self.h, self.domain = tuple(fields), h, domain
        self.sums = ShepardSums(points, len(self.fields), h, kernel_id, axes)
        self.fluid = 0
        names = ["kind", "position", "mass", "density"]
        names += ["velocity"] if {"u", "v"} & set(self.fields) else []
        names += ["pressure"] if "p" in self.fields else []
        self.names = tuple(names)

    def add(self, piece):
        x, vol, rows, originals = fluid_sources(piece, self.h, self.domain)
        self.fluid += originals
        columns = {"u": lambda: piece["velocity"][:, 0], "v": lambda: piece["velocity"][:, 1],
                   "p": lambda: piece["pressure"], "rho": lambda: piece["density"]}
        values = np.column_stack([np.asarray(columns[n](), dtype=np.float64)[rows] for n in self.fields])
        self.sums.add(x, vol, values)

    def result(self):
        if not self.fluid:
            raise ValueError("snapshot holds no fluid particles to interpolate")
        out = self.sums.values()
        return {name: out[:, k] for k, name in enumerate(self.fields)}


def fluid_particles(snap, h, domain=None):
    """Positions, volumes m/rho and rows of the fluid particles, with their periodic images along
    the periodic axes of ``domain`` (rows then repeat, so index the snapshot's arrays with them)."""
    x, vol, rows, originals = fluid_sources(snap, h, domain)
    if originals == 0:
        raise ValueError("snapshot holds no fluid particles to interpolate")
    return x, vol, rows


def fluid_sources(piece, h, domain=None):
    """:func:`fluid_particles` of some rows (a piece of a snapshot), and how many fluid rows they
    hold; none is no error here."""
    rows = np.flatnonzero(np.asarray(piece["kind"]) == FLUID)
    originals = rows.size
    x = np.asarray(piece["position"], dtype=np.float64)[rows].copy()
    for d in range(x.shape[1]):
        period = None if domain is None else domain.period(d)
        if period is None:
            continue
        lo = float(domain.fluid_lower[d])
        x[:, d] = lo + np.mod(x[:, d] - lo, period)
        reach = SUPPORT * h
        low = x[:, d] < lo + reach
        high = x[:, d] >= lo + period - reach
        shift = np.zeros(x.shape[1])
        shift[d] = period
        x = np.concatenate([x, x[low] + shift, x[high] - shift])
        rows = np.concatenate([rows, rows[low], rows[high]])
    vol = np.asarray(piece["mass"], dtype=np.float64)[rows] / np.asarray(piece["density"])[rows]
    return x, vol, rows, originals

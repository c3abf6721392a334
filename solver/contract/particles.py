"""The particle arrays (a struct of arrays) and their kinds.

Rows are in any order; ``id`` is the global identity (outputs are sorted by it). Wall particles have
``v = 0`` (walls never move here) and carry their prescribed velocity in ``wall_v`` (the lid's U);
fluid particles have ``wall_v = 0``. ``acc`` and ``drho`` are the rates of the last evaluation: they
travel with the rows (migration, cell order, checkpoints) because the one-evaluation integrator
(solver/numerics/integrator.py, ``integrator = pec``) predicts each step from the last step's rates.
"""
from dataclasses import dataclass, fields

import numpy as np

FLUID = 0
WALL = 1


@dataclass
class Particles:
    id: np.ndarray      # (N,) int64
    kind: np.ndarray    # (N,) int8: FLUID or WALL
    x: np.ndarray       # (N, d) m
    v: np.ndarray       # (N, d) m/s
    rho: np.ndarray     # (N,) kg/m^3
    p: np.ndarray       # (N,) Pa
    m: np.ndarray       # (N,) kg (per unit depth in 2D)
    h: np.ndarray       # (N,) m
    wall_v: np.ndarray  # (N, d) m/s, prescribed wall velocity
    acc: np.ndarray     # (N, d) m/s^2, dv/dt of the last evaluation
    drho: np.ndarray    # (N,) kg/m^3/s, drho/dt of the last evaluation

    def __len__(self):
        return self.id.shape[0]

    @property
    def dim(self):
        return self.x.shape[1]

    def take(self, rows):
        """A new Particles holding ``rows`` (an index array), in that order (fancy indexing copies;
        anything else, a slice, is copied explicitly)."""
        copy = not isinstance(rows, np.ndarray)
        return Particles(**{f.name: getattr(self, f.name)[rows].copy() if copy else
                            getattr(self, f.name)[rows] for f in fields(self)})

    @staticmethod
    def concat(parts):
        return Particles(**{f.name: np.concatenate([getattr(q, f.name) for q in parts])
                            for f in fields(Particles)})

    @staticmethod
    def lattice(x, kind, wall_v, rho0, mass, h, first_id=0):
        """Particles at rest at density rho0 on the given positions."""
        n = x.shape[0]
        return Particles(
            id=np.arange(first_id, first_id + n, dtype=np.int64),
            kind=np.asarray(kind, dtype=np.int8),
            x=np.ascontiguousarray(x, dtype=np.float64),
            v=np.zeros_like(x, dtype=np.float64),
            rho=np.full(n, rho0),
            p=np.zeros(n),
            m=np.full(n, mass),
            h=np.full(n, h),
            wall_v=np.ascontiguousarray(wall_v, dtype=np.float64),
            acc=np.zeros_like(x, dtype=np.float64),
            drho=np.zeros(n),
        )


def grid_points(nx, ny, dx, x0, y0):
    """Cell-centred lattice points (x0 + (i + 1/2) dx, y0 + (j + 1/2) dx), row-major in y then x."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.column_stack([x0 + (i.ravel() + 0.5) * dx, y0 + (j.ravel() + 0.5) * dx])

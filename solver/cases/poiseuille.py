"""Poiseuille flow (paper section 7; Morris, Fox & Zhu 1997).

Fluid between fixed plates at y = 0 and y = l, periodic along x, at rest at t = 0 and driven for t > 0
by a body force F along +x. Peak steady velocity v0 = F l^2 / (8 nu). Exact transient solution (method.md;
the paper's eq. 18 has both signs flipped):

    u(y, t) = F/(2 nu) y (l - y)
              - sum_n 4 F l^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / l) exp(-(2n+1)^2 pi^2 nu t / l^2)
"""
import numpy as np

from solver.domain import Domain
from solver.particles import FLUID, WALL, Particles, grid_points

NAME = "poiseuille"
DEFAULTS = {"t_end": 1.0, "output_interval": 0.05, "resolution": 40, "periodic_particles": 20}
PROFILE_TIMES = (0.05, 0.1, 0.5, 1.0)  # the paper's Fig. 9-11 times


def scales(params):
    """Velocity, length and force-per-mass scales for the sound-speed rule."""
    return peak_velocity(params), params["length"], params["body_force"]


def peak_velocity(params):
    return params["body_force"] * params["length"] ** 2 / (8.0 * params["nu"])


def exact_u(y, t, force, nu, length, terms=200):
    """The exact series solution u(y, t) at heights y (array) and time t."""
    y = np.asarray(y, dtype=np.float64)
    u = force / (2.0 * nu) * y * (length - y)
    n = np.arange(terms)[:, None]
    k = 2 * n + 1
    series = 4.0 * force * length**2 / (nu * np.pi**3 * k**3) * np.sin(k * np.pi * y / length) \
        * np.exp(-(k**2) * np.pi**2 * nu * t / length**2)
    return u - series.sum(axis=0)


def layout(params, dx, layers, mass, h, repulsive=False):
    """Fluid lattice between the plates, and the wall particles below and above."""
    nx, ny, length = params["periodic_particles"], params["resolution"], params["length"]
    period = nx * dx
    fluid = grid_points(nx, ny, dx, 0.0, 0.0)
    if repulsive:
        xs = (np.arange(nx) + 0.5) * dx
        walls = np.concatenate([np.column_stack([xs, np.full(nx, -0.5 * dx)]),
                                np.column_stack([xs, np.full(nx, length + 0.5 * dx)])])
    else:
        walls = np.concatenate([grid_points(nx, layers, dx, 0.0, -layers * dx),
                                grid_points(nx, layers, dx, 0.0, length)])
    x = np.concatenate([fluid, walls])
    kind = np.r_[np.full(len(fluid), FLUID), np.full(len(walls), WALL)]
    particles = Particles.lattice(x, kind, np.zeros_like(x), params["rho0"], mass, h)
    margin = (layers + 1) * dx
    domain = Domain(lower=(-margin, -margin), upper=(period + margin, length + margin),
                    fluid_lower=(None, 0.0), fluid_upper=(None, length), period_x=period)
    return particles, domain


def layer_profile(y, u, dx, length):
    """Mean height and mean u of each particle layer (bins of height dx across the channel)."""
    edges = np.arange(0.0, length + 0.5 * dx, dx)
    which = np.clip(np.digitize(y, edges) - 1, 0, len(edges) - 2)
    counts = np.bincount(which, minlength=len(edges) - 1)
    sums = np.bincount(which, weights=u, minlength=len(edges) - 1)
    ysum = np.bincount(which, weights=y, minlength=len(edges) - 1)
    keep = counts > 0
    return ysum[keep] / counts[keep], sums[keep] / counts[keep]


def max_error(y, u, t, params, dx):
    """max over particle layers of |layer-mean u - exact| / v0."""
    yc, um = layer_profile(y, u, dx, params["length"])
    exact = exact_u(yc, t, params["body_force"], params["nu"], params["length"])
    return float(np.max(np.abs(um - exact)) / peak_velocity(params))

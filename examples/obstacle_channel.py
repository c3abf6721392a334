"""Periodic channel with a square obstacle: a worked example of a user case file.

Run it as any case:   wcsph run examples/obstacle_channel.py --out out/obstacle [--set KEY=VALUE]
                      wcsph params examples/obstacle_channel.py

Plates at y = 0 and y = H (H = `length`), periodic along x with period `channel_length`; a square
obstacle of side `obstacle_side` sits on the centre line halfway along; a body force F along +x
drives the flow from rest. Walls and obstacle are dynamic boundary particles (the solver's
defaults); the obstacle's particles fill the square, so its surface lies half a spacing outside the
outermost row. There is no exact solution: the diagnostics are the mean velocity of the fluid
(its flux over the cross-section) at each output time and its apparent permeability
k = nu U_mean / F, which settle as the flow becomes steady.

A case module declares (see solver/cases/base.py): NAME, PARAMS (its own parameter rows), DEFAULTS
(its defaults for the shared rows), scales, domain, layout, estimate, and optionally profiles,
profiles_dataset, figures and plots. Nothing else in the solver needs to change.
"""
import numpy as np

from solver.contract.domain import Domain
from solver.contract.params import Param
from solver.contract.particles import FLUID, WALL, Particles, grid_points

NAME = "obstacle_channel"
PARAMS = (
    Param("length", float, 1e-3, "m", "channel height H (between the plates)", 0.0, None, True),
    Param("channel_length", float, 2e-3, "m", "periodic length of the channel along x", 0.0, None, True),
    Param("obstacle_side", float, 3e-4, "m", "side of the square obstacle on the centre line",
          0.0, None, False),
    Param("body_force", float, 1e-4, "m/s^2", "body force per unit mass along +x"),
)
DEFAULTS = {"resolution": 20, "t_end": 0.5, "output_interval": 0.05}


def _counts(params, dx):
    nx = int(round(params["channel_length"] / dx))
    side = int(round(params["obstacle_side"] / dx))
    return nx, params["resolution"], side


def check(params):
    from solver.contract.errors import ParameterError

    dx = params["length"] / params["resolution"]
    nx, ny, side = _counts(params, dx)
    if side > ny - 4:
        raise ParameterError("obstacle_side", params["obstacle_side"],
                             f"at most {(ny - 4) * dx:g} m (two particle rows free on each side)",
                             "too large:")


def scales(params):
    """The Poiseuille peak velocity of the empty channel bounds the flow's velocity."""
    height, force = params["length"], params["body_force"]
    return force * height**2 / (8.0 * params["nu"]), height, force


def body_force(params):
    return params["body_force"], 0.0


def domain(params, geom):
    nx, _, _ = _counts(params, geom.dx)
    period, height = nx * geom.dx, params["length"]
    margin = (geom.layers + 1) * geom.dx
    return Domain(lower=(-margin, -margin), upper=(period + margin, height + margin),
                  fluid_lower=(0.0, 0.0), fluid_upper=(period, height), periodic=(True, False))


def _lattice(params, geom):
    nx, ny, side = _counts(params, geom.dx)
    dx, layers = geom.dx, (1 if geom.repulsive else geom.layers)
    cells = grid_points(nx, ny, dx, 0.0, 0.0)
    i = np.floor(cells[:, 0] / dx).astype(int)
    j = np.floor(cells[:, 1] / dx).astype(int)
    i0, j0 = (nx - side) // 2, (ny - side) // 2
    solid = (i >= i0) & (i < i0 + side) & (j >= j0) & (j < j0 + side)
    plates = np.concatenate([grid_points(nx, layers, dx, 0.0, -layers * dx),
                             grid_points(nx, layers, dx, 0.0, params["length"])])
    return cells[~solid], np.concatenate([cells[solid], plates])


def estimate(params, geom):
    fluid, walls = _lattice(params, geom)
    return len(fluid) + len(walls)


def layout(params, geom):
    fluid, walls = _lattice(params, geom)
    x = np.concatenate([fluid, walls])
    kind = np.r_[np.full(len(fluid), FLUID), np.full(len(walls), WALL)]
    return Particles.lattice(x, kind, np.zeros_like(x), geom.rho0, geom.mass, geom.h0)


# --- diagnostics ----------------------------------------------------------------------------------
def profiles(snap, run):
    """The snapshot's rows come in pieces (solver/io/snapshots.py): sum over them, then divide."""

    def count_and_u(piece):
        fluid = piece["kind"] == FLUID
        return [fluid.sum(), piece["velocity"][fluid, 0].sum()]

    count, u_sum = snap.sum(count_and_u, ["kind", "velocity"])
    mean_u = float(u_sum / count)
    return {"mean_velocity": mean_u,
            "permeability": run.params["nu"] * mean_u / run.params["body_force"]}


def profiles_dataset(times, frames, run):
    import xarray as xr

    return xr.Dataset(
        {"mean_velocity": ("time", [f["mean_velocity"] for f in frames],
                           {"units": "m/s", "long_name": "mean u of the fluid particles"}),
         "permeability": ("time", [f["permeability"] for f in frames],
                          {"units": "m^2", "long_name": "apparent permeability nu U_mean / F"})},
        coords={"time": ("time", times, {"units": "s", "long_name": "time"})})


def figures(snaps, run):
    return profiles(snaps[-1], run)


def plots(fields, profiles, run):
    import matplotlib.pyplot as plt

    last = fields.isel(time=-1)
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    mesh = ax.pcolormesh(last.x * 1e3, last.y * 1e3, np.hypot(last.u, last.v), shading="nearest")
    fig.colorbar(mesh, ax=ax, label="speed (m/s)")
    ax.set(aspect="equal", xlabel="x (mm)", ylabel="y (mm)",
           title=f"Channel with a square obstacle, t = {float(last.time):.3g} s")
    return {"obstacle_channel_speed.png": fig}

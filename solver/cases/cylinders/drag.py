"""The force of the fluid on the cylinder's wall particles (solver/cases/cylinders/__init__.py's drag), with
the run's own pair terms; numba, imported only when a snapshot's diagnostics are computed (the job
service loads the case module without compiling anything)."""
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.cases.cylinders.geometry import centre, radius
from solver.numerics.kernels import dwdr_over_r, norm, w_q
from solver.contract.particles import FLUID
from solver.numerics.physics.eos import density_at, pressure_of, sound_speed
from solver.numerics.physics.viscosity import monaghan_pi, morris_factor, mu_ab
from solver.numerics.physics.walls import extrapolated, repulsive_factor
from solver.numerics.setup import laplacian_norm
from solver.contract.wall_model import WallModel


class DragOptions(NamedTuple):
    kernel: int        # kernels.CUBIC_SPLINE | WENDLAND_C2
    laminar: bool      # Morris' laminar viscosity
    artificial: bool   # Monaghan's artificial viscosity
    extrap_v: bool     # the walls' viscous velocity extrapolated from the fluid
    extrap_p: bool     # the walls' pressure extrapolated from the fluid
    repulsive: bool    # repulsive walls


class DragRows(NamedTuple):
    """The wall or the fluid rows of the diagnostic (the walls' ``v`` is not read)."""
    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    h: np.ndarray


class DragConstants(NamedTuple):
    period: float   # the periodic cell's side, for the minimum image
    s: float        # the kernel's normalisation
    support: float  # the support radius in units of h
    nu: float       # kinematic viscosity times the lattice normalisation of Morris' Laplacian
    rho0: float
    c0: float
    alpha: float
    rep_d: float
    rep_r0: float


def _wall_forces(walls, fluid, consts, options, out):
    """Force (x, y) that the fluid particles exert on each wall particle, into ``out`` (N_w, 2).

    The pair terms of solver/numerics/rates.py for fluid-wall pairs (the minimum image across the periodic
    cell): the fluid particle f gets m_f m_w e from wall particle w, the wall -m_f m_w e. First the
    wall state of physics/walls.py ``extrapolated``: the viscous-term velocity -(sum_f v_f W) /
    (sum_f W) (walls at rest), and with ``extrap_p`` the Shepard pressure and its Tait density.
    """
    drag_pass(options)(walls, fluid, consts, out)


@lru_cache(maxsize=None)
def drag_pass(options):
    """``_wall_forces`` compiled for ``options`` (closure constants, as rates.pair_pass)."""
    kernel, laminar, artificial, extrap_v, extrap_p, repulsive = options

    @njit(cache=True, error_model="numpy")
    def pass_(walls, fluid, consts, out):
        xw, rhow, pw, mw, hw = walls.x, walls.rho, walls.p, walls.m, walls.h
        xf, vf, rhof, pf, mf, hf = fluid.x, fluid.v, fluid.rho, fluid.p, fluid.m, fluid.h
        period, s, support = consts.period, consts.s, consts.support
        nw, nf = xw.shape[0], xf.shape[0]
        vw = np.zeros((nw, 2))
        for i in range(nw):
            sw = 0.0
            su = 0.0
            sv = 0.0
            sp = 0.0
            for j in range(nf):
                dx = xw[i, 0] - xf[j, 0]
                dy = xw[i, 1] - xf[j, 1]
                dx -= period * np.round(dx / period)
                dy -= period * np.round(dy / period)
                r = (dx * dx + dy * dy) ** 0.5
                hij = 0.5 * (hw[i] + hf[j])
                if r >= support * hij:
                    continue
                # W as s/h^2 times W(q): the diagnostic's own rounding of the run's kernels.w
                wij = s / (hij * hij) * w_q(kernel, r / hij)
                sw += wij
                su += vf[j, 0] * wij
                sv += vf[j, 1] * wij
                sp += pf[j] * wij
            wvx, wvy, p_wall = extrapolated(sw, su, sv, sp, 0.0, 0.0)
            if extrap_v and sw > 0.0:
                vw[i, 0] = wvx
                vw[i, 1] = wvy
            if extrap_p:
                pw[i] = p_wall
                rhow[i] = density_at(pw[i], consts.rho0, consts.c0)
        for i in range(nw):
            fx = 0.0
            fy = 0.0
            ci = sound_speed(rhow[i], consts.rho0, consts.c0)
            for j in range(nf):
                # pair (fluid j, wall i): r_ab = x_f - x_w
                dx = xf[j, 0] - xw[i, 0]
                dy = xf[j, 1] - xw[i, 1]
                dx -= period * np.round(dx / period)
                dy -= period * np.round(dy / period)
                r2 = dx * dx + dy * dy
                hij = 0.5 * (hw[i] + hf[j])
                rs = support * hij
                if r2 >= rs * rs or r2 == 0.0:
                    continue
                inv_h = 1.0 / hij
                q = r2 ** 0.5 * inv_h
                f = s * inv_h ** 4 * dwdr_over_r(kernel, q)
                gx = f * dx
                gy = f * dy
                inv_r2 = 1.0 / (r2 + 0.01 * hij * hij)
                ex = 0.0  # acceleration of the fluid particle per unit wall mass
                ey = 0.0
                ax = 0.0  # acceleration of the fluid particle not per unit mass (repulsive force)
                ay = 0.0
                if repulsive:
                    fr = repulsive_factor(consts.rep_d, consts.rep_r0, r2)
                    ax = fr * dx
                    ay = fr * dy
                else:
                    bracket = pf[j] / (rhof[j] * rhof[j]) + pw[i] / (rhow[i] * rhow[i])
                    if artificial:
                        vdotr = vf[j, 0] * dx + vf[j, 1] * dy
                        mu = mu_ab(hij, vdotr, inv_r2)
                        cj = sound_speed(rhof[j], consts.rho0, consts.c0)
                        bracket += monaghan_pi(consts.alpha, cj, ci, rhof[j], rhow[i], mu, vdotr)
                    ex = -bracket * gx
                    ey = -bracket * gy
                if laminar:
                    # Morris' factor per unit mass, F_ab r^2 = r_ab . grad_a W_ab given as the
                    # factors (F_ab, r^2): 4 nu F_ab r^2 / ((rho_f + rho_w)(r^2 + eta^2))
                    kv = morris_factor(f, consts.nu, rhof[j], rhow[i], r2, inv_r2)
                    ex += kv * (vf[j, 0] - vw[i, 0])
                    ey += kv * (vf[j, 1] - vw[i, 1])
                fx -= mf[j] * (mw[i] * ex + ax)
                fy -= mf[j] * (mw[i] * ey + ay)
            out[i, 0] = fx
            out[i, 1] = fy

    return pass_


def snapshot_wall_forces(snap, run):
    """:func:`wall_forces` of a solver.io.snapshots.Snapshot: its wall particles and the fluid within
    reach of the cylinder are selected a piece at a time (a small subset of the rows, sorted by id,
    the same on any rank count), then summed as in :func:`wall_forces`."""
    p = run.params
    h_max = float(snap.max(lambda piece: np.max(piece["h"], initial=-np.inf), ["h"]))
    cx, cy = centre(p)
    length = p["length"]
    reach = radius(p) + 2.0 * h_max * 1.01 + run.dx

    def near_or_wall(piece):
        d = np.asarray(piece["position"], dtype=np.float64) - np.array([cx, cy])
        d -= length * np.round(d / length)
        return (np.asarray(piece["kind"]) != FLUID) | (np.hypot(d[:, 0], d[:, 1]) <= reach)

    rows = snap.select(near_or_wall, ["kind", "position", "velocity", "density", "mass", "h"])
    return wall_forces(rows, run, h_max)


def wall_forces(snap, run, h_max=None):
    """(N_w, 2) force on each wall particle from the fluid, N/m, at the state of ``snap``.

    The pressures are those of the snapshot's densities (Tait EOS; the snapshot's own pressures
    are those of the last force evaluation, half a step earlier).
    """
    p = run.params
    kind = np.asarray(snap["kind"])
    x = np.asarray(snap["position"], dtype=np.float64)
    v = np.asarray(snap["velocity"], dtype=np.float64)
    rho = np.asarray(snap["density"], dtype=np.float64)
    m = np.asarray(snap["mass"], dtype=np.float64)
    h = np.asarray(snap["h"], dtype=np.float64) if "h" in snap else np.full(len(m), run.h0)
    fluid, wall = kind == FLUID, kind != FLUID
    pres = pressure_of(rho, p["rho0"], run.c0)
    # only the fluid within reach of the cylinder can touch it
    cx, cy = centre(p)
    length = p["length"]
    d = x - np.array([cx, cy])
    d -= length * np.round(d / length)
    h_max = float(h.max()) if h_max is None else h_max  # of every row, when snap is a selection
    reach = radius(p) + 2.0 * h_max * 1.01 + run.dx
    near = fluid & (np.hypot(d[:, 0], d[:, 1]) <= reach)
    out = np.zeros((int(wall.sum()), 2))
    walls = WallModel.from_params(p)
    viscosity = p["viscosity"]
    options = DragOptions(int(run.kernel_id), viscosity in ("laminar", "both"),
                          viscosity in ("artificial", "both"), walls.extrapolates_velocity,
                          walls.sets_density, walls.repulsive)
    consts = DragConstants(float(length), float(norm(run.kernel_id, 2)), 2.0,
                           p["nu"] * laplacian_norm(run.kernel_id, run.h0, run.dx), p["rho0"],
                           run.c0, p["alpha"], run.c0 ** 2, run.dx)
    _wall_forces(DragRows(np.ascontiguousarray(x[wall]), np.zeros((int(wall.sum()), 2)),
                          rho[wall].copy(), pres[wall].copy(), m[wall], h[wall]),
                 DragRows(np.ascontiguousarray(x[near]), np.ascontiguousarray(v[near]), rho[near],
                          pres[near], m[near], h[near]), consts, options, out)
    return out

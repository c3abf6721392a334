"""The force of the fluid on the cylinder's wall particles (solver/cases/cylinders.py's drag), with
the run's own pair terms; numba, imported only when a snapshot's diagnostics are computed (the job
service loads the case module without compiling anything)."""
import numpy as np
from numba import njit

from solver.cases.cylinders import centre, radius
from solver.kernels import dwdr_over_r, norm, w_q
from solver.particles import FLUID
from solver.physics.eos import GAMMA, sound_speed
from solver.physics.viscosity import monaghan_pi
from solver.physics.walls import repulsive_factor


@njit(cache=True, error_model="numpy")
def _wall_forces(xw, rhow, pw, mw, hw, xf, vf, rhof, pf, mf, hf, period, kernel, s, support,
                 nu_eff, rho0, c0, alpha, laminar, artificial, extrap_v, extrap_p, repulsive,
                 rep_d, rep_r0, out):
    """Force (x, y) that the fluid particles exert on each wall particle, into ``out`` (N_w, 2).

    The pair terms of solver/rates.py ``forces`` for fluid-wall pairs (the minimum image across the
    periodic cell): the fluid particle f gets m_f m_w e from wall particle w, the wall -m_f m_w e.
    First the wall state of solver/physics/walls.py ``extrapolate``: the viscous-term velocity
    -(sum_f v_f W) / (sum_f W) (walls at rest), and with ``extrap_p`` the Shepard pressure.
    """
    nw, nf = xw.shape[0], xf.shape[0]
    vw = np.zeros((nw, 2))
    b = c0 * c0 * rho0 / GAMMA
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
            wij = s / (hij * hij) * w_q(kernel, r / hij)
            sw += wij
            su += vf[j, 0] * wij
            sv += vf[j, 1] * wij
            sp += pf[j] * wij
        if extrap_v and sw > 0.0:
            vw[i, 0] = -su / sw
            vw[i, 1] = -sv / sw
        if extrap_p:
            pw[i] = sp / sw if sw > 0.0 else 0.0
            rhow[i] = rho0 * max(1.0 + pw[i] / b, 1e-12) ** (1.0 / GAMMA)
    for i in range(nw):
        fx = 0.0
        fy = 0.0
        ci = sound_speed(rhow[i], rho0, c0)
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
                fr = repulsive_factor(rep_d, rep_r0, r2)
                ax = fr * dx
                ay = fr * dy
            else:
                bracket = pf[j] / (rhof[j] * rhof[j]) + pw[i] / (rhow[i] * rhow[i])
                if artificial:
                    vdotr = vf[j, 0] * dx + vf[j, 1] * dy
                    mu = hij * vdotr * inv_r2
                    cj = sound_speed(rhof[j], rho0, c0)
                    bracket += monaghan_pi(alpha, cj, ci, rhof[j], rhow[i], mu, vdotr)
                ex = -bracket * gx
                ey = -bracket * gy
            if laminar:
                kv = 4.0 * nu_eff * f * r2 * inv_r2 / (rhof[j] + rhow[i])
                ex += kv * (vf[j, 0] - vw[i, 0])
                ey += kv * (vf[j, 1] - vw[i, 1])
            fx -= mf[j] * (mw[i] * ex + ax)
            fy -= mf[j] * (mw[i] * ey + ay)
        out[i, 0] = fx
        out[i, 1] = fy


def snapshot_wall_forces(snap, run):
    """:func:`wall_forces` of a solver.snapshots.Snapshot: its wall particles and the fluid within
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
    from solver.physics.eos import pressure_of
    from solver.setup import laplacian_norm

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
    repulsive = p["boundary"] == "repulsive"
    viscosity = p["viscosity"]
    _wall_forces(np.ascontiguousarray(x[wall]), rho[wall].copy(), pres[wall].copy(), m[wall], h[wall],
                 np.ascontiguousarray(x[near]), np.ascontiguousarray(v[near]), rho[near], pres[near],
                 m[near], h[near], float(length), int(run.kernel_id), float(norm(run.kernel_id, 2)), 2.0,
                 p["nu"] * laplacian_norm(run.kernel_id, run.h0, run.dx), p["rho0"], run.c0, p["alpha"],
                 viscosity in ("laminar", "both"), viscosity in ("artificial", "both"),
                 (not repulsive) and p["wall_velocity"] == "extrapolated",
                 (not repulsive) and p["wall_pressure"] == "extrapolated",
                 repulsive, run.c0 ** 2, run.dx, out)
    return out

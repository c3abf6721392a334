"""From a run configuration to a ready model: particle mass, kernel normalisations, particles, halo.

``solver.contract.config.resolve`` decides every number (spacing, smoothing length, sound speed, layers); this
module builds the arrays and the scheme from them.
"""
import math

import numpy as np

from solver.numerics.halo import PeriodicImages
from solver.numerics.kernels import KERNEL_IDS, SUPPORT, norm
from solver.numerics.model import Model
from solver.numerics.physics import density_diffusion
from solver.numerics.physics.transport_velocity import background_pressure
from solver.numerics.scheme import SHIFT_DENSITY, SHIFTING_FORMS, Scheme
from solver.numerics.transport_pass import Transport
from solver.contract.wall_model import WallModel


def lattice_mass(kernel, h, dx, rho0, dim=2):
    """Mass that makes summation density equal rho0 on the initial lattice (m = rho0 / sum_b W)."""
    s = norm(kernel, dim)
    k = int(math.ceil(SUPPORT * h / dx)) + 1
    offsets = np.arange(-k, k + 1) * dx
    gx, gy = np.meshgrid(offsets, offsets)
    q = np.hypot(gx, gy).ravel() / h
    if kernel == KERNEL_IDS["cubic_spline"]:
        f = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    else:
        f = np.where(q < 2, (1 - 0.5 * q) ** 4 * (2 * q + 1), 0.0)
    return rho0 / (s / h**dim * f.sum())


def laplacian_norm(kernel, h, dx, dim=2):
    """kappa such that kappa x Morris' viscous sum is exact for quadratics on the initial lattice.

    On a lattice of spacing dx, sum_b V 2 (r_ab . grad W_ab)/(r^2 + eta^2) (u_a - u_b) for u = y^2
    is not 2 but 2/kappa, off by a factor that depends on the kernel and h/dx and not on the
    resolution (kappa = 1.020 for Wendland C2 at h = 1.414 dx, 1.0002 for the cubic spline at 1.3 dx), so without it
    the Poiseuille error does not converge. Same idea as ``lattice_mass`` for summation density.
    """
    s = norm(kernel, dim)
    k = int(math.ceil(SUPPORT * h / dx)) + 1
    offsets = np.arange(-k, k + 1) * dx
    gx, gy = np.meshgrid(offsets, offsets)
    r = np.hypot(gx, gy).ravel()
    y2 = (gy * gy).ravel()
    inside = (r > 0) & (r < SUPPORT * h)
    q = r[inside] / h
    if kernel == KERNEL_IDS["cubic_spline"]:
        dw = np.where(q < 1, -3 * q + 2.25 * q**2, -0.75 * (2 - q) ** 2)
    else:
        dw = -5 * q * (1 - 0.5 * q) ** 3
    dw *= s / h ** (dim + 1)
    f = r[inside] * dw / (r[inside] ** 2 + 0.01 * h * h)
    laplacian = -np.sum(dx**dim * 2.0 * f * y2[inside])
    return 2.0 / laplacian


def reference_speed(run, c0):
    """The flow's reference speed U for the delta+ shift: the case's velocity scale, or, for a case
    without one, c0 sqrt(0.01) (what the sound-speed rule gives for Ma = 0.1)."""
    u = float(run.case.scales(run.params)[0])
    return u if u > 0.0 else 0.1 * c0


def wall_model(run):
    """The run's wall model (solver/contract/wall_model.py), with the case's scales U and L for the walls'
    relaxation time tau = wall_relaxation L/U (no velocity scale: no relaxation)."""
    u, length, _ = run.case.scales(run.params)
    return WallModel.from_params(run.params, float(u), float(length))


def build(run, halo=None, particles=None):
    """The model of the run configuration ``run`` (solver.contract.config.RunConfig).

    ``halo``: None (one process: periodic images only) or a factory ``halo(domain, scheme)`` (the MPI
    strips, solver/parallel/strips.py: Strips.world). ``particles``: instead of the case's layout
    (a resumed run's, from its checkpoint).
    """
    params, dim, dx, h0, kernel = run.params, run.dim, run.dx, run.h0, run.kernel_id
    c0 = run.c0
    summation = params["density"] == "summation"
    mass = lattice_mass(kernel, h0, dx, params["rho0"]) if summation else params["rho0"] * dx**dim
    force = run.case.body_force(params)
    scheme = Scheme(
        kernel=kernel, norm=norm(kernel, dim), dim=dim, dx=dx, h0=h0, h_max=run.h_max,
        skin=run.skin,
        nu=params["nu"], viscous_norm=laplacian_norm(kernel, h0, dx), rho0=params["rho0"], c0=c0,
        alpha=params["alpha"],
        laminar=params["viscosity"] in ("laminar", "both"),
        artificial=params["viscosity"] in ("artificial", "both"),
        summation=summation, variable_h=params["variable_h"],
        walls=wall_model(run), repulsive_d=c0 * c0, repulsive_r0=dx,
        body_force=tuple(force), cfl=params["cfl"],
        shifting=params["shifting"],
        diffusion=density_diffusion.IDS[params["density_diffusion"]], delta=params["delta"],
        shifting_form=SHIFTING_FORMS[params["shifting_form"]],
        shift_density=SHIFT_DENSITY[params["shift_density"]],
        shift_speed=reference_speed(run, c0),
        renormalised=params["continuity_form"] == "renormalised",
        transport=(Transport(background_pressure(params["rho0"], c0))
                   if params["transport_velocity"] else None),
    )
    domain = run.domain
    halo = PeriodicImages(domain) if halo is None else halo(domain, scheme)
    # the layout is made in the call, so that no name here holds it while the model sorts it
    return Model(run.case.layout(params, run.geometry(mass)) if particles is None else particles,
                 domain, scheme, halo)

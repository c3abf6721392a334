"""From resolved parameters to a ready model: spacing, smoothing length, sound speed, particles.

Sound speed (method.md, Morris et al. 1997): c0^2 >= max(U^2/delta, nu U/(L delta), F L/delta) with
delta = 0.01 (density varies by about 1 %). In the viscous criterion L is not the box but the scale of
the largest viscous pressure: next to a sliding lid's corners the pressure is about K rho nu U / dx.
We measured K ~ 3.5 on the cavity at Re = 1, 40 x 40 (c0 = 63 U gave a density range 0.967-1.035 rho0,
c0 = 100 U 0.989-1.019), so L = dx / VISCOUS_K with VISCOUS_K = 2.5: c0 = 100 U at 40 x 40, growing as
sqrt(resolution), as the corner pressure does. (With L = l, the textbook reading, c0 = 10 U, and the
prototype of method.md saw particles escape through the lid's corners.)
"""
import math

import numpy as np

from solver.cases import get_case
from solver.halo import PeriodicImages
from solver.kernels import KERNEL_IDS, SUPPORT, norm
from solver.model import Model
from solver.scheme import Scheme

DELTA = 0.01          # target relative density variation
VISCOUS_K = 2.5       # viscous length scale L = dx / VISCOUS_K (see above)
RHO_BAND = (0.8, 1.2)  # a run outside this density band (in rho0) is unstable
SKIN = 0.2            # neighbour-list skin, in units of h0


def sound_speed(params, case, dx):
    u, length, force = case.scales(params)
    c2 = max(u * u / DELTA, params["nu"] * u * VISCOUS_K / (dx * DELTA), force * length / DELTA)
    return math.sqrt(c2)


def wall_layers(h_max, dx):
    """Layers of wall particles that fill the kernel support: ceil(2 h_max / dx)."""
    return int(math.ceil(SUPPORT * h_max / dx - 1e-9))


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


def resolve_auto(case_name, params):
    """Fill in 'auto' values; returns a new dict (what every output file records)."""
    case = get_case(case_name)
    out = dict(params)
    dx = params["length"] / params["resolution"]
    if out["sound_speed"] == "auto":
        out["sound_speed"] = sound_speed(params, case, dx)
        if out["sound_speed"] <= 0.0:
            from solver.params import ParameterError

            raise ParameterError("sound_speed", "auto", "a number > 0 when the case has no velocity "
                                 "or force scale (lid_velocity or body_force is 0)",
                                 "cannot be derived:")
    return out


def build(case_name, params, halo=None):
    """The model of ``case_name`` with resolved parameters (no 'auto' left)."""
    case = get_case(case_name)
    dim = 2
    dx = params["length"] / params["resolution"]
    h0 = params["h_over_dx"] * dx
    h_max = h0 * (1.0 / RHO_BAND[0]) ** (1.0 / dim) if params["variable_h"] else h0
    kernel = KERNEL_IDS[params["kernel"]]
    c0 = params["sound_speed"]
    summation = params["density"] == "summation"
    mass = lattice_mass(kernel, h0, dx, params["rho0"]) if summation else params["rho0"] * dx**dim
    repulsive = params["boundary"] == "repulsive"
    particles, domain = case.layout(params, dx, wall_layers(h_max, dx), mass, h0, repulsive)
    scheme = Scheme(
        kernel=kernel, norm=norm(kernel, dim), dim=dim, dx=dx, h0=h0, h_max=h_max, skin=SKIN * h0,
        nu=params["nu"], viscous_norm=laplacian_norm(kernel, h0, dx), rho0=params["rho0"], c0=c0,
        alpha=params["alpha"],
        laminar=params["viscosity"] in ("laminar", "both"),
        artificial=params["viscosity"] in ("artificial", "both"),
        summation=summation, variable_h=params["variable_h"],
        extrapolated_velocity=params["wall_velocity"] == "extrapolated",
        extrapolated_pressure=params["wall_pressure"] == "extrapolated",
        repulsive=repulsive, repulsive_d=c0 * c0, repulsive_r0=dx,
        body_force=(params.get("body_force", 0.0), 0.0), cfl=params["cfl"],
        shifting=params["shifting"],
    )
    if halo is None:
        halo = PeriodicImages(domain.period_x)
    elif callable(halo):  # a factory that needs the geometry (solver/decomposition.py: Strips.world)
        halo = halo(domain, scheme)
    return Model(particles, domain, scheme, halo), case

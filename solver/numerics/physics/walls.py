"""Wall treatments.

Dynamic boundary particles (Crespo, Gomez-Gesteira & Dalrymple 2007): wall particles on the fluid
lattice, several layers deep, that evolve density by continuity (from fluid neighbours only) and get
pressure from the EOS, with prescribed position and velocity.

Viscous wall velocity (Morris et al. 1997; Adami, Hu & Adams 2012, eq. 22): for the viscous term only,
    v_w = 2 v_wall - (sum_f v_f W_wf) / (sum_f W_wf)
over the wall particle's fluid neighbours f, so that the no-slip condition holds at the wall surface
rather than about half a kernel further out.

Extrapolated wall pressure (Adami et al. 2012, eq. 27, with no body force normal to the walls here):
    P_w = (sum_f P_f W_wf) / (sum_f W_wf),   rho_w = EOS^-1(P_w).

Relaxation of the dynamic walls' density (``wall_relaxation``, tau = L/U by default; wcsph's own
regularisation, not from the literature): with tau = wall_relaxation L/U, L and U the case's scales,
    d rho_w/dt += -(rho_w - rho0) / tau.
A dynamic wall particle's density is a boundary device with no conservation law of its own, moved
by continuity alone; where the flow keeps passing it (the cavity's lid corners) it drifts for as
long as the run lasts, and stops long runs (``relax_density``). The relaxation bounds that drift
while the wall keeps its memory of rho0, which holds the fluid's mean density at rho0 (walls that
follow the fluid's density lose it: physics/density_diffusion.py, ``wall_diffusion``); the
acoustic response to fluid coming nearer (times h/c0) is far faster than tau and stays as it was.

Repulsive boundary (Monaghan 1994; Monaghan & Kos 1999): a row of wall particles acting on fluid
particles closer than r0 with the central force per unit mass
    f = D ((r0/r)^p1 - (r0/r)^p2) r_ab / r^2,   p1 = 12, p2 = 4, D = c0^2.
"""
from numba import njit

from solver.contract.particles import FLUID

REPULSIVE_P1 = 12
REPULSIVE_P2 = 4


@njit(cache=True, inline="always")
def extrapolated(sw, su, sv, sp, wall_vx, wall_vy):
    """(v_w, P_w) of a wall particle from its Shepard sums over fluid neighbours f, sw = sum_f W_wf,
    (su, sv) = sum_f v_f W_wf, sp = sum_f P_f W_wf (Adami et al. 2012, eqs. 22 and 27):
    v_w = 2 v_wall - (su, sv)/sw, P_w = sp/sw; without fluid neighbours (sw = 0) the prescribed
    velocity and P_w = 0. The sums are wall_pass.py's."""
    if sw > 0.0:
        return 2.0 * wall_vx - su / sw, 2.0 * wall_vy - sv / sw, sp / sw
    return wall_vx, wall_vy, 0.0


@njit(cache=True)
def prescribed_velocity(kind, v, wall_v, out):
    """The viscous term's velocity of every row: the particle's own for fluid, the prescribed
    wall velocity for walls (one compiled pass: the array expression it replaces allocated two
    temporaries per evaluation, 0.07 ms a step at 3,000 particles)."""
    for i in range(kind.shape[0]):
        src = v if kind[i] == FLUID else wall_v
        for d in range(out.shape[1]):
            out[i, d] = src[i, d]


@njit(cache=True, inline="always")
def repulsive_factor(d, r0, r2):
    """D ((r0/r)^12 - (r0/r)^4) / r^2 for r < r0, else 0; multiply by r_ab."""
    if r2 >= r0 * r0:
        return 0.0
    s2 = r0 * r0 / r2
    s4 = s2 * s2
    return d * (s4 * s4 * s4 - s4) / r2


@njit(cache=True)
def relax_density(rho, drho, kind, n_own, rho0, rate):
    """Add -(rho_w - rho0) * rate to each owned wall row's density rate (rate = 1/tau)."""
    for i in range(n_own):
        if kind[i] != FLUID:
            drho[i] -= (rho[i] - rho0) * rate

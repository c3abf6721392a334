"""The transport-velocity formulation (Adami, Hu & Adams 2013, J. Comput. Phys. 241, 292-307).

Particles are advected with a transport velocity v~ that differs from the momentum velocity v by a
background-pressure push towards a uniform particle distribution (their eqs. 5 and 13):

    v~_a = v_a + (dt/2) a^b_a,   a^b_a = -(p_b / m_a) sum_b (V_a^2 + V_b^2) grad_a W_ab,   V = m / rho,

a constant background pressure p_b acting through the particle volumes: with no particle disorder
sum_b (V_a^2 + V_b^2) grad_a W_ab vanishes and so does the push (a lattice is left alone). Moving the
particles with v~ instead of v adds the extra stress A = rho v (v~ - v) (a tensor, v outer v~ - v)
to the momentum equation (their eq. 8):

    dv_a/dt += (1/m_a) sum_b (V_a^2 + V_b^2) (A_a + A_b)/2 . grad_a W_ab,

so the momentum is transported with the particles' real motion (A . grad W = rho v ((v~ - v) . grad W)
here). Background pressure: p_b = rho0 c0^2, Adami et al.'s choice (their sec. 3: p_b = p0 =
rho0 c0^2, with c0 = 10 U) and PySPH's (``pb = p0``). The pair sums run over fluid and
dynamic-wall neighbours (walls complete the support, as Adami et al.'s wall particles do); only fluid
rows are pushed. Each pair adds to both rows with opposite signs, scaled by 1/m, so sum_a m_a a_a of
the extra stress vanishes (momentum is conserved) and so does sum_a m_a a^b_a.

The density follows the particles' real motion: Adami et al. use summation density, tied to the
positions; with the continuity equation the rate of sum_b m_b W_ab along the transport velocity adds
    d rho_a/dt += sum_b m_b (dv_a - dv_b) . grad_a W_ab,   dv = v~ - v
(the plain continuity equation applied to dv, ``continuity_pair``). The half step dt/2 is that of
Adami et al.'s kick-drift-kick integrator (v~ at the half step; PySPH's TransportVelocityStep).
Within a step, dv = (dt/2) a^b of the last evaluation; the step's first evaluation uses the dv of
the step before (the step size is chosen after it): solver/numerics/transport_pass.py, hooks in
solver/numerics/scheme.py, solver/numerics/integrator.py and solver/numerics/setup.py.
"""
from numba import njit


def background_pressure(rho0, c0):
    """p_b = rho0 c0^2 (Adami, Hu & Adams 2013, sec. 3)."""
    return rho0 * c0 * c0


@njit(cache=True, inline="always")
def background_factor(vol_a, vol_b):
    """(V_a^2 + V_b^2): times -p_b grad_a W_ab / m_a, the push on a (and +... / m_b on b)."""
    return vol_a * vol_a + vol_b * vol_b


@njit(cache=True, inline="always")
def extra_stress_pair(rho_a, rho_b, va_x, va_y, vb_x, vb_y, da_x, da_y, db_x, db_y, gx, gy):
    """(A_a + A_b)/2 . grad_a W_ab with A = rho v (dv)^T: rho v_i (dv . grad W), both rows."""
    pa = rho_a * (da_x * gx + da_y * gy)
    pb = rho_b * (db_x * gx + db_y * gy)
    return 0.5 * (pa * va_x + pb * vb_x), 0.5 * (pa * va_y + pb * vb_y)


@njit(cache=True, inline="always")
def continuity_pair(da_x, da_y, db_x, db_y, gx, gy):
    """(dv_a - dv_b) . grad_a W_ab: times m_b the density rate of a (times m_a that of b)."""
    return (da_x - db_x) * gx + (da_y - db_y) * gy

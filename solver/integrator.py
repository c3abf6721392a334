"""Time integration: the symplectic midpoint predictor-corrector (Leimkuhler et al. 1996; as in
DualSPHysics, Crespo et al. 2015), second order, two evaluations of the rates per step:

    predictor:  x* = x + dt/2 v,   v* = v + dt/2 a(x, v, rho),   rho* = rho + dt/2 D(x, v, rho)
    corrector:  v' = v + dt a*,    x' = x + dt (v + v')/2,
                rho' = rho (2 - eps)/(2 + eps),  eps = -(D*/rho*) dt
with a*, D* the rates at the predicted state. Only fluid particles move; wall particles keep their
positions and evolve density only. The step size comes from the rates at the start of the step
(Scheme.time_step), reduced over all ranks, and is clipped so output times are hit exactly.
"""
import numpy as np


class Midpoint:
    def __init__(self, model):
        self.model = model

    def step(self, dt_max):
        """Advance one step of at most ``dt_max``; returns the dt taken."""
        m = self.model
        m.maybe_rebuild()
        n = m.n_own
        p = m.p
        max_mu, max_acc = m.evaluate()
        h_min = float(p.h[:n].min()) if n else m.scheme.h0
        dt = m.halo.min(min(m.scheme.time_step(max_mu, max_acc, h_min), dt_max))
        fluid = m.fluid
        x0 = p.x[:n].copy()
        v0 = p.v[:n].copy()
        rho0 = p.rho[:n].copy()
        half = 0.5 * dt
        p.x[:n][fluid] += half * v0[fluid]
        p.v[:n][fluid] += half * m.acc[fluid]
        p.rho[:n] += half * m.drho
        m.evaluate()
        rho_half = p.rho[:n]
        eps = -m.drho / rho_half * dt
        v_new = v0[fluid] + dt * m.acc[fluid]
        p.v[:n][fluid] = v_new
        p.x[:n][fluid] = x0[fluid] + half * (v0[fluid] + v_new)
        p.rho[:n] = rho0 * (2.0 - eps) / (2.0 + eps)
        if m.scheme.shifting > 0.0:
            m.shift(dt)
        return dt

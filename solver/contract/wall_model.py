"""The wall model: the six wall parameters and the rules they make together, in one object.

``boundary``       dynamic boundary particles (Crespo et al. 2007) or a repulsive row (Monaghan 1994)
``wall_velocity``  what the viscous term sees of a wall: its prescribed velocity or one extrapolated
                   from the fluid (Adami et al. 2012, eq. 22)
``wall_pressure``  the dynamic walls' density from continuity, or each evaluation's Shepard pressure
                   of the fluid (Adami et al. 2012, eq. 27) and its Tait density
``wall_density_floor``, ``wall_diffusion``, ``wall_relaxation``: what acts on a dynamic wall's density.

Repulsive walls carry no density and see nothing extrapolated: the other five parameters act on the
dynamic boundary only. No numba here: the run configuration (solver/contract/config.py) asks the model
whether an integrator suits it before anything is compiled. The equations are in physics/walls.py.
"""
from dataclasses import dataclass

import numpy as np

PRESCRIBED, EXTRAPOLATED = "prescribed", "extrapolated"


@dataclass(frozen=True)
class WallModel:
    boundary: str = "dynamic"         # "dynamic" | "repulsive"
    velocity: str = EXTRAPOLATED      # wall_velocity: "prescribed" | "extrapolated"
    pressure: str = "continuity"      # wall_pressure: "continuity" | "extrapolated"
    density_floor: bool = False       # wall_density_floor: the walls' density held at or above rho0
    diffusion: bool = False           # wall_diffusion: the density diffusion over fluid-wall pairs
    relaxation: float = 0.0           # wall_relaxation: tau in units of L/U; 0: off
    speed: float = 0.0                # the case's velocity scale U (m/s), for tau
    length: float = 1.0               # the case's length scale L (m), for tau

    @classmethod
    def from_params(cls, params, speed=0.0, length=1.0):
        """The wall model of a run's parameters, with the case's scales U and L for the relaxation."""
        return cls(params["boundary"], params["wall_velocity"], params["wall_pressure"],
                   bool(params["wall_density_floor"]), bool(params["wall_diffusion"]),
                   float(params["wall_relaxation"]), float(speed), float(length))

    @property
    def repulsive(self):
        return self.boundary == "repulsive"

    @property
    def extrapolates_velocity(self):
        """The viscous term sees the wall velocity extrapolated from the fluid (else the prescribed)."""
        return not self.repulsive and self.velocity == EXTRAPOLATED

    @property
    def sets_density(self):
        """Each evaluation sets the walls' pressure (and density) from the fluid's."""
        return not self.repulsive and self.pressure == EXTRAPOLATED

    @property
    def extrapolates(self):
        """Each evaluation runs the wall extrapolation pass (wall_pass.py) for either of the above."""
        return self.extrapolates_velocity or self.sets_density

    @property
    def integrates_density(self):
        """The integrator steps the wall rows' density (the dynamic boundary's continuity); where
        each evaluation sets it the integrator leaves it alone (integrating it too kept a density that
        nothing read but the state check and the output: under pec, whose steps start from the last
        corrector's state rather than an evaluation, it drifted and stopped the paper's cavity).
        Repulsive walls' density is stepped with a zero rate."""
        return not self.sets_density

    @property
    def dynamic(self):
        """Dynamic walls: rows with a density that continuity integrates (neither repulsive nor set
        by each evaluation)."""
        return not self.repulsive and not self.sets_density

    def diffuses(self, diffusion_on):
        """The density diffusion runs over fluid-wall pairs too, on both rows: ``wall_diffusion``
        on dynamic walls where a density diffusion (``diffusion_on``) runs at all
        (physics/density_diffusion.py)."""
        return self.diffusion and diffusion_on and self.dynamic

    @property
    def relax_rate(self):
        """1/tau of the dynamic walls' relaxation to rho0, tau = wall_relaxation L/U; 0 (off) when
        it is 0, the case has no velocity scale or the walls are not dynamic (physics/walls.py)."""
        if self.relaxation > 0.0 and self.speed > 0.0 and self.dynamic:
            return self.speed / (self.relaxation * self.length)
        return 0.0

    def density_min(self, rho0):
        """The least density a wall row may take: rho0 with ``wall_density_floor`` (DualSPHysics'
        rule for its dynamic boundary particles, against the absorption of fluid by walls in
        tension), else none."""
        return rho0 if self.density_floor else -np.inf

    def unstable_with_pec(self):
        """Why the pec integrator is not allowed with these walls (None: it is): measured in the
        paper's cavity, pec goes unstable with the repulsive boundary (a fluid particle in the lid's
        corner at 0.78 rho0 by t = 0.67 s)."""
        return "boundary = repulsive" if self.repulsive else None

"""The geometry a case hands the solver: bounding box, periodicity and where fluid may be."""
from dataclasses import dataclass


@dataclass(frozen=True)
class Domain:
    lower: tuple        # lower corner of the box holding every particle (walls included), m
    upper: tuple        # upper corner, m
    fluid_lower: tuple  # fluid must stay inside [fluid_lower, fluid_upper]; None: periodic axis
    fluid_upper: tuple
    period_x: float | None = None  # periodic length along x, or None

    @property
    def periodic(self):
        return self.period_x is not None

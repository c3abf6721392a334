"""The geometry a case hands the solver: bounding box, periodic axes and where fluid may be."""
from dataclasses import dataclass


@dataclass(frozen=True)
class Domain:
    lower: tuple        # lower corner of the box holding every particle (walls included), m
    upper: tuple        # upper corner, m
    fluid_lower: tuple  # the fluid region [fluid_lower, fluid_upper]: fluid may not leave it along a
    fluid_upper: tuple  # closed axis; along a periodic axis it is the period [lower, upper)
    periodic: tuple = (False, False)  # per axis

    @property
    def dim(self):
        return len(self.lower)

    def period(self, axis):
        """The periodic length along ``axis``, or None for a closed axis."""
        if not self.periodic[axis]:
            return None
        return float(self.fluid_upper[axis] - self.fluid_lower[axis])

    @property
    def period_x(self):
        return self.period(0)

    @property
    def any_periodic(self):
        return any(self.periodic)

    def x_extent(self):
        """(lo, hi) of x that the strips divide: one period along a periodic x, else the box."""
        if self.periodic[0]:
            return float(self.fluid_lower[0]), float(self.fluid_upper[0])
        return float(self.lower[0]), float(self.upper[0])

"""The cylinders case's geometry (the cylinder's radius and centre), shared by the case, its drag
diagnostic and its plots without an import cycle between them."""
import math


def radius(params):
    """Cylinder radius a = L sqrt(phi / pi), m."""
    return params["length"] * math.sqrt(params["solid_fraction"] / math.pi)


def centre(params):
    return 0.5 * params["length"], 0.5 * params["length"]

"""The grid of ``fields.nc``: cell-centred points over the case's fluid region (solver/io/fields.py).
Numpy only, so that the job layer can size a run's fields without the solver's heavy imports."""
import numpy as np


def grid_points_per_length(params):
    """Grid points across ``length``: fields_resolution, or the particle resolution when it is 0."""
    n = int(params.get("fields_resolution", 0) or 0)
    return n if n > 0 else int(params["resolution"])


def grid_axes(params, domain):
    """The cell-centred grid coordinates (xs, ys) in m, as solver/io/fields.py describes them."""
    length = float(params["length"])
    n = grid_points_per_length(params)
    axes = []
    for d in range(2):
        lo, hi = float(domain.fluid_lower[d]), float(domain.fluid_upper[d])
        count = max(1, int(round((hi - lo) * n / length)))
        axes.append(lo + (np.arange(count) + 0.5) * (hi - lo) / count)
    return axes[0], axes[1]

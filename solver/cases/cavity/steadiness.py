"""How steady a cavity run ends: the relative change of the fluid's kinetic energy over the last
l/U (``kinetic_energy_change`` in summary.json; solver/cases/cavity/__init__.py)."""
import math

import numpy as np

from solver.contract.particles import FLUID


def kinetic_energy(snap):
    """sum_fluid m |v|^2 / 2 of a snapshot (a solver.io.snapshots.Snapshot or a dict of columns), J per
    m of depth, summed over its pieces in id order."""
    from solver.io.snapshots import as_snapshot  # h5py: not for the service, which lists cases

    def piece_energy(piece):
        fluid = np.asarray(piece["kind"]) == FLUID
        v = np.asarray(piece["velocity"])[fluid]
        return 0.5 * np.sum(np.asarray(piece["mass"])[fluid] * np.sum(v * v, axis=1))

    return float(as_snapshot(snap).sum(piece_energy, ("kind", "velocity", "mass")))


def steadiness(snaps, times, crossing):
    """|E(t_last) - E(t_last - l/U)| / E(t_last) of the fluid's kinetic energy and the time between
    the two snapshots, the earlier one nearest t_last - l/U (NaN with one snapshot or no flow)."""
    e_last = kinetic_energy(snaps[-1])
    if len(times) < 2 or e_last <= 0.0:
        return math.nan, math.nan
    k = min(range(len(times) - 1), key=lambda i: abs(times[i] - (times[-1] - crossing)))
    return abs(e_last - kinetic_energy(snaps[k])) / e_last, times[-1] - times[k]

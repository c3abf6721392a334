"""NetCDF files that grow along ``time`` (fields.nc, profiles.nc): appending a snapshot writes it only.

The first snapshot is written by xarray (h5netcdf engine) with ``time`` unlimited, under a temporary
name and renamed; later ones are appended in place with h5py: ``time`` grows by one and every
variable along ``time`` gets its new slice (variables without ``time``, e.g. coordinates and
reference tables, are written once). A kill during an append can damage the file; a resumed run
rewrites it from particles.h5.
"""
from pathlib import Path

import h5py
import numpy as np

from solver.io.writers.atomic import atomic_write


class TimeSeriesFile:
    def __init__(self, path):
        self.path = Path(path)
        self.count = 0

    def append(self, ds):
        """Append ``ds``, a Dataset with one time (the other variables as in the first one)."""
        if ds.sizes.get("time") != 1:
            raise ValueError("append one time at a time")
        if self.count == 0:
            atomic_write(self.path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf",
                                                             unlimited_dims=["time"]))
        else:
            self._append_in_place(ds)
        self.count += 1

    def _append_in_place(self, ds):
        """Grow every variable along ``time`` by one slice, with h5py: a netCDF-4 unlimited
        dimension's size is its variables' extent, so resizing them is all there is to it.
        (h5netcdf's resize_dimension re-reads the file's whole dimension structure: 28 ms an
        append against 2 ms here, which at a hundred snapshots of a small run was most of its
        output time.)"""
        with h5py.File(self.path, "a") as f:
            n = f["time"].shape[0]
            for name, var in ds.variables.items():
                if "time" in var.dims:
                    if var.dims[0] != "time":
                        raise ValueError(f"variable {name!r}: time must be its first dimension")
                    data = f[name]
                    data.resize(n + 1, axis=0)
                    data[n, ...] = np.asarray(var.values)[0]

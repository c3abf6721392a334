"""Shared fixtures: a runner for whole cases into a temporary directory."""
import json

import pytest
import xarray as xr

from solver.params import resolve
from solver.run import run_case


class CaseRun:
    def __init__(self, out, result):
        self.out, self.result, self.summary = out, result, result.summary

    def profiles(self):
        return xr.open_dataset(self.out / "profiles.nc", engine="h5netcdf").load()


@pytest.fixture
def run(tmp_path):
    """run(case, **overrides) -> CaseRun, in a fresh directory."""
    count = [0]

    def _run(case, **overrides):
        count[0] += 1
        out = tmp_path / f"{case}-{count[0]}"
        result = run_case(case, resolve(case, overrides), out, progress_bar=False)
        return CaseRun(out, result)

    return _run

"""The output files of a real run: particles.vtkhdf opens in VTK's own reader (what ParaView uses)
with the same points, fields and times as particles.h5, and a snapshot costs the same bytes however
many came before it."""
import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def test_particles_vtkhdf_reads_back_in_vtk_as_the_snapshots_of_particles_h5(run):
    vtk = pytest.importorskip("vtk", reason="the vtk wheel is a test dependency (pyproject [test])")
    from vtk.util.numpy_support import vtk_to_numpy

    r = run("couette", resolution=10, periodic_particles=6, t_end=0.2, output_interval=0.05)
    reader = vtk.vtkHDFReader()
    reader.SetFileName(str(r.out / "particles.vtkhdf"))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    with h5py.File(r.out / "particles.h5") as f:
        snaps = [f["snapshots"][name] for name in sorted(f["snapshots"])]
        assert [s.attrs["time"] for s in snaps] == list(times) and len(times) == 5
        for t, snap in zip(times, snaps):
            reader.UpdateTimeStep(t)
            out = reader.GetOutput()
            assert out.GetClassName() == "vtkPolyData" and out.GetNumberOfVerts() == len(snap["id"])
            points = vtk_to_numpy(out.GetPoints().GetData())
            np.testing.assert_array_equal(points[:, :2], snap["position"][:])
            assert not points[:, 2].any()
            data = out.GetPointData()
            np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("velocity"))[:, :2], snap["velocity"][:])
            for name in ("id", "kind", "density", "pressure", "mass", "smoothing_length"):
                np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(name)), snap[name][:], err_msg=name)


WRITTEN = """
import json, sys
from solver.contract.config import resolve
from solver.app.run import run_case

def written():
    for line in open("/proc/self/io"):
        if line.startswith("wchar:"):
            return int(line.split()[1])

run = resolve("cavity", json.loads(sys.argv[2]))
before = written()
run_case(run, sys.argv[1], progress_bar=False)
print(json.dumps({"bytes": written() - before}))
"""


def bytes_written(out, params):
    res = subprocess.run([sys.executable, "-c", WRITTEN, str(out), json.dumps(params)], cwd=ROOT,
                         capture_output=True, text=True, timeout=600, check=True)
    snapshots = len(list((Path(out) / "particles").glob("*.h5")))
    return json.loads(res.stdout.splitlines()[-1])["bytes"], snapshots


@pytest.mark.skipif(not Path("/proc/self/io").exists(), reason="counts bytes with /proc/self/io")
def test_a_snapshot_costs_the_same_bytes_whatever_came_before(tmp_path):
    """The README's measurement at a smaller size: 120 steps, a snapshot every step against one
    every 7.5 steps; bytes the process wrote per snapshot within 25 %."""
    from solver.contract.config import resolve

    base = {"resolution": 50, "max_steps": 120, "t_end": 1.0}
    run = resolve("cavity", base)
    from solver.contract.stability import VISCOUS_LIMIT

    # the step: the acoustic limit or the integrator's viscous one, whichever is smaller here
    viscous = VISCOUS_LIMIT[run.params["integrator"]] * run.h0 ** 2 / run.params["nu"]
    dt = min(run.params["cfl"] * run.h0 / run.c0, viscous)
    many = bytes_written(tmp_path / "many", {**base, "output_interval": 0.5 * dt})
    few = bytes_written(tmp_path / "few", {**base, "output_interval": 7.5 * dt})
    per_many, per_few = many[0] / many[1], few[0] / few[1]
    print(f"{many[1]} snapshots: {per_many / 1e6:.3f} MB each; {few[1]} snapshots: {per_few / 1e6:.3f} MB each")
    assert many[1] == 122 and 15 <= few[1] <= 18
    assert per_many <= 1.25 * per_few

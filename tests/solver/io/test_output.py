"""The output contract (solver/io/output.py): files, layouts, accuracy of fields and profiles, atomicity.

Synthetic snapshots stand in for a run: particles on a lattice carrying a known velocity field
(the exact Poiseuille profile; a cavity vortex from a stream function with a known minimum).
"""
import json

import h5py
import numpy as np
import pytest
import xarray as xr

import solver.io.particle_files as particle_files
from solver.cases import poiseuille
from solver.numerics.kernels import KERNEL_IDS
from solver.cases import cavity
from solver.cases.cavity import ghia as cavity_ghia
from solver.contract.config import resolve
from solver.io.output import Outputs

H_OVER_DX = 1.3
LAYERS = 3
KERNEL = KERNEL_IDS["cubic_spline"]
# Cavity test vortex: psi = -A g(x) f(y), g = x^2 (1 - x), f = y^3 (1 - y): minimum at (2/3, 3/4).
VORTEX = (2.0 / 3.0, 0.75)


def lattice(nx, ny, dx, x0=0.0, y0=0.0):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.column_stack([x0 + (i.ravel() + 0.5) * dx, y0 + (j.ravel() + 0.5) * dx])


def make_snapshot(fluid, walls, fluid_velocity, dx, rho0, time, step):
    """A snapshot dict per the contract: ids sorted with gaps, walls at rest, density varying in y."""
    position = np.concatenate([fluid, walls])
    n, nf = len(position), len(fluid)
    kind = np.r_[np.zeros(nf), np.ones(n - nf)].astype(np.int8)
    velocity = np.zeros((n, 2))
    velocity[:nf] = fluid_velocity
    density = rho0 * (1.0 + 1e-3 * np.sin(1e4 * position[:, 1]))  # uniform along x (periodic)
    return {"time": time, "step": step, "id": 3 * np.arange(n, dtype=np.int64) + 7, "kind": kind,
            "position": position, "velocity": velocity, "density": density,
            "pressure": 10.0 * (density / rho0 - 1.0), "mass": np.full(n, rho0 * dx * dx),
            "h": np.full(n, H_OVER_DX * dx)}


def poiseuille_snapshot(params, t, step):
    length, n, nx = params["length"], params["resolution"], params["periodic_particles"]
    dx = length / n
    fluid = lattice(nx, n, dx)
    walls = np.concatenate([lattice(nx, LAYERS, dx, 0.0, -LAYERS * dx), lattice(nx, LAYERS, dx, 0.0, length)])
    u = poiseuille.exact_u(fluid[:, 1], t, params["body_force"], params["nu"], length)
    return make_snapshot(fluid, walls, np.column_stack([u, np.zeros_like(u)]), dx, params["rho0"], t, step)


def cavity_velocity(points, length, lid):
    x, y = points[:, 0] / length, points[:, 1] / length
    a = 20.0 * lid
    u = -a * x**2 * (1 - x) * (3 * y**2 - 4 * y**3)      # d psi / dy
    v = a * (2 * x - 3 * x**2) * y**3 * (1 - y)          # -d psi / dx
    return np.column_stack([u, v])


def cavity_snapshot(params, t, step):
    length, n = params["length"], params["resolution"]
    dx = length / n
    fluid = lattice(n, n, dx)
    box = lattice(n + 2 * LAYERS, n + 2 * LAYERS, dx, -LAYERS * dx, -LAYERS * dx)
    inside = np.all((box > 0) & (box < length), axis=1)
    vel = cavity_velocity(fluid, length, params["lid_velocity"]) * min(1.0, t + 0.5)
    return make_snapshot(fluid, box[~inside], vel, dx, params["rho0"], t, step)


def run_writer(directory, run, snapshots, finish=True):
    out = Outputs(directory, run, "test-1.0")
    for snap in snapshots:
        out.snapshot(snap)
    files = out.finish({"steps": 10, "density_range": [np.float64(0.99), 1.01]}) if finish else None
    return out, files


@pytest.fixture(scope="module")
def poiseuille_run(tmp_path_factory):
    run = resolve("poiseuille", {"resolution": 20, "periodic_particles": 10})
    params = dict(run.params)
    snaps = [poiseuille_snapshot(params, t, k) for k, t in enumerate((0.0, 0.1, 1.0))]
    directory = tmp_path_factory.mktemp("poiseuille")
    out, files = run_writer(directory, run, snaps)
    return directory, params, snaps, out, files


@pytest.fixture(scope="module")
def cavity_run(tmp_path_factory):
    run = resolve("cavity", {"resolution": 40, "t_end": 1.0})
    params = dict(run.params)
    snaps = [cavity_snapshot(params, t, k) for k, t in enumerate((0.0, 1.0))]
    directory = tmp_path_factory.mktemp("cavity")
    out, files = run_writer(directory, run, snaps)
    return directory, params, snaps, out, files


def test_particles_h5_layout(poiseuille_run):
    directory, params, snaps, _, _ = poiseuille_run
    with h5py.File(directory / "particles.h5", "r") as f:
        assert json.loads(f.attrs["parameters"]) == params
        assert f.attrs["version"] == "test-1.0"
        assert list(f["snapshots"]) == ["000000", "000001", "000002"]
        for name, snap in zip(sorted(f["snapshots"]), snaps):
            g = f["snapshots"][name]
            assert g.attrs["time"] == snap["time"] and g.attrs["step"] == snap["step"]
            assert g["id"].dtype == np.int64 and g["kind"].dtype == np.int8
            assert np.all(np.diff(g["id"][:]) > 0)
            for key in ("position", "velocity", "density", "pressure", "mass"):
                assert g[key].dtype == np.float64
                np.testing.assert_array_equal(g[key][:], snap[key])
            assert g["position"].shape == (len(snap["id"]), 2)
            assert g["velocity"].attrs["units"] == "m/s"


def test_unsorted_rows_are_refused(tmp_path, poiseuille_run):
    _, params, snaps, _, _ = poiseuille_run
    snap = dict(snaps[0], id=snaps[0]["id"][::-1].copy())
    with pytest.raises(ValueError, match="sorted by id"):
        Outputs(tmp_path, resolve("poiseuille", params), "v").snapshot(snap)


def test_fields_nc_poiseuille(poiseuille_run):
    directory, params, _, _, _ = poiseuille_run
    with xr.open_dataset(directory / "fields.nc", engine="h5netcdf") as ds:
        assert ds.u.dims == ("time", "y", "x")
        assert ds.sizes == {"time": 3, "y": 20, "x": 10}
        for name in ("u", "v", "p", "rho", "x", "y", "time"):
            assert ds[name].attrs["units"]
        assert json.loads(ds.attrs["parameters"]) == params
        v0 = poiseuille.peak_velocity(params)
        h = H_OVER_DX * params["length"] / params["resolution"]
        frame = ds.isel(time=-1)
        interior = (frame.y > 2 * h) & (frame.y < params["length"] - 2 * h)
        exact = poiseuille.exact_u(frame.y.values, 1.0, params["body_force"], params["nu"], params["length"])
        error = np.abs(frame.u.values - exact[:, None]).max(axis=1) / v0
        assert error[interior.values].max() < 1e-2
        # the periodic images make the end columns as complete as the middle ones
        np.testing.assert_allclose(frame.u.values[:, 0], frame.u.values[:, 5], rtol=0, atol=1e-9 * v0)


def test_profiles_nc_poiseuille(poiseuille_run):
    directory, params, snaps, _, _ = poiseuille_run
    with xr.open_dataset(directory / "profiles.nc", engine="h5netcdf") as ds:
        assert ds.u.dims == ("time", "y") and ds.sizes["y"] == 20
        assert float(ds.max_error.max()) < 1e-6
        np.testing.assert_allclose(ds.u.values, ds.u_exact.values, atol=1e-9)
    y, u = poiseuille.channel.fluid_columns(snaps[1])
    dx = params["length"] / params["resolution"]
    assert poiseuille.max_error(y, u, snaps[1]["time"], params, dx) < 1e-6


def test_fields_nc_cavity(cavity_run):
    directory, params, _, _, _ = cavity_run
    length = params["length"]
    with xr.open_dataset(directory / "fields.nc", engine="h5netcdf") as ds:
        assert ds.sizes == {"time": 2, "y": 40, "x": 40}
        frame = ds.isel(time=-1)
        gx, gy = np.meshgrid(frame.x.values, frame.y.values)
        exact = cavity_velocity(np.column_stack([gx.ravel(), gy.ravel()]), length, params["lid_velocity"])
        h = H_OVER_DX * length / params["resolution"]
        inner = ((gx > 2 * h) & (gx < length - 2 * h) & (gy > 2 * h) & (gy < length - 2 * h)).ravel()
        scale = np.abs(exact[:, 0]).max()
        assert np.abs(frame.u.values.ravel() - exact[:, 0])[inner].max() < 0.02 * scale


def test_profiles_nc_cavity(cavity_run):
    directory, params, snaps, _, _ = cavity_run
    with xr.open_dataset(directory / "profiles.nc", engine="h5netcdf") as ds:
        assert ds.u.dims == ("time", "y_line") and ds.v.dims == ("time", "x_line")
        assert abs(float(ds.vortex_x[-1]) - VORTEX[0]) < 0.01
        assert abs(float(ds.vortex_y[-1]) - VORTEX[1]) < 0.01
        assert "reference_vortex_centres_re1" in ds.attrs
        assert "ghia_u" not in ds  # Re = 1 has no Ghia table
    run = resolve("cavity", params)
    x_c, y_c = cavity.snapshot_vortex_centre(snaps[0], run)
    assert abs(x_c - VORTEX[0]) < 0.01 and abs(y_c - VORTEX[1]) < 0.01
    at_rest = dict(snaps[0], velocity=np.zeros_like(snaps[0]["velocity"]))
    assert np.isnan(cavity.snapshot_vortex_centre(at_rest, run)).all()


def test_ghia_reference_when_re_matches(cavity_run):
    directory, params, snaps, _, _ = cavity_run
    re100 = resolve("cavity", {"nu": params["lid_velocity"] * params["length"] / 100.0})
    frames = [cavity.profiles(snap, re100) for snap in snaps]
    ds = re100.case.profiles_dataset(np.array([s["time"] for s in snaps]), frames, re100)
    assert ds.attrs["ghia_re"] == 100 and ds.sizes["ghia_y"] == 17
    assert float(ds.ghia_u.sel(ghia_y=1.0)) == 1.0


def test_finish_writes_summary_and_pngs(poiseuille_run, cavity_run):
    for directory, _, _, _, files in (poiseuille_run, cavity_run):
        names = {p.split("/")[-1] for p in files}
        summary = json.loads((directory / "summary.json").read_text())
        assert summary["steps"] == 10 and summary["density_range"] == [0.99, 1.01]
        assert set(summary["files"]) == names
        for png in (n for n in names if n.endswith(".png")):
            assert (directory / png).read_bytes()[:4] == b"\x89PNG"
        assert not list(directory.glob(".*")) and not list(directory.glob("particles/.*"))
    def names(run):
        return {p.split("/")[-1] for p in run[4]}

    assert {"poiseuille_profiles.png", "poiseuille_error.png"} <= names(poiseuille_run)
    assert {"cavity_centrelines.png", "cavity_velocity.png"} <= names(cavity_run)


def test_interrupted_snapshot_leaves_last_good_files(tmp_path, monkeypatch, poiseuille_run):
    _, params, snaps, _, _ = poiseuille_run
    out, _ = run_writer(tmp_path, resolve("poiseuille", params), snaps[:2], finish=False)
    real = particle_files.write_rows

    def failing(dataset, key, start, piece):
        if key == "density":  # the third snapshot's file fails half-way
            raise OSError("disk full (simulated)")
        real(dataset, key, start, piece)

    monkeypatch.setattr(particle_files, "write_rows", failing)
    with pytest.raises(OSError, match="simulated"):
        out.snapshot(snaps[2])
    # The abandoned writer left valid files under the final names, with the two good snapshots.
    with h5py.File(tmp_path / "particles.h5", "r") as f:
        assert list(f["snapshots"]) == ["000000", "000001"]
        np.testing.assert_array_equal(f["snapshots/000001/velocity"][:], snaps[1]["velocity"])
    with xr.open_dataset(tmp_path / "fields.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time"] == 2
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
    # the writer recovers: the next snapshot gets the next number
    monkeypatch.setattr(particle_files, "write_rows", real)
    out.snapshot(snaps[2])
    with h5py.File(tmp_path / "particles.h5", "r") as f:
        assert list(f["snapshots"]) == ["000000", "000001", "000002"]


def test_write_json_atomic(tmp_path):
    path = Outputs.write_json_atomic(tmp_path / "progress.json", {"a": np.int64(3), "b": float("nan"),
                                                                  "c": np.arange(2.0)})
    assert json.loads(path.read_text()) == {"a": 3, "b": None, "c": [0.0, 1.0]}
    assert [p.name for p in tmp_path.iterdir()] == ["progress.json"]


def test_ghia_errors_when_re_matches(cavity_run):
    """At Re = 100 the profiles and figures give max |u - u_Ghia| and |v - v_Ghia| over Ghia's
    interior centre-line points; here the synthetic vortex against the table, so the figure must be
    what a direct evaluation of the known field gives, to the interpolation's accuracy (2 % of the
    field's scale, as for fields.nc)."""
    _, params, snaps, _, _ = cavity_run
    run = resolve("cavity", {"nu": params["lid_velocity"] * params["length"] / 100.0})
    yg, ug, xg, vg = cavity_ghia.ghia_points(100)
    assert len(yg) == 15 and len(xg) == 15  # the 17 rows of Table I/II without the two walls
    length, lid = params["length"], params["lid_velocity"]
    exact_u = cavity_velocity(np.column_stack([np.full_like(yg, 0.5), yg]) * length, length, lid)[:, 0] / lid
    exact_v = cavity_velocity(np.column_stack([xg, np.full_like(xg, 0.5)]) * length, length, lid)[:, 1] / lid
    u, v = cavity.ghia_profiles(snaps[-1], run, 100)
    h = H_OVER_DX / params["resolution"]  # in units of l
    inner_y, inner_x = (yg > 2 * h) & (yg < 1 - 2 * h), (xg > 2 * h) & (xg < 1 - 2 * h)
    scale = 0.02 * np.abs(exact_u).max()  # the interpolation's accuracy away from the walls
    assert np.abs(u - exact_u)[inner_y].max() < scale and np.abs(v - exact_v)[inner_x].max() < scale
    frame = cavity.profiles(snaps[-1], run)
    assert frame["ghia_u_error"] == np.abs(u - ug).max() and frame["ghia_v_error"] == np.abs(v - vg).max()
    figures = cavity.figures(snaps, run)
    assert figures["ghia_error_last"] == [frame["ghia_u_error"], frame["ghia_v_error"]]
    assert len(figures["ghia_error_mean"]) == 2 and figures["ghia_error_window"][1] == snaps[-1]["time"]
    assert [frame["reference_u_error"], frame["reference_v_error"]] == list(
        cavity_ghia.reference_errors(u, v, 100)) == figures["reference_error_last"]
    ds = run.case.profiles_dataset(np.array([s["time"] for s in snaps]),
                                   [cavity.profiles(s, run) for s in snaps], run)
    assert ds.ghia_u_error.dims == ("time",) and float(ds.ghia_u_error[-1]) == frame["ghia_u_error"]
    assert float(ds.reference_v_error[-1]) == frame["reference_v_error"]
    ref_x, ref_v = cavity_ghia.reference_tables()["v"]  # beside Ghia's points, point by point
    at = dict(zip(np.round(ref_x, 4), ref_v[100]))
    assert ds.reference_v.dims == ("ghia_x",)
    assert [at[x] for x in np.round(ds.ghia_x.values, 4)] == list(ds.reference_v.values)
    assert "ghia_u_error" not in cavity.profiles(snaps[-1], resolve("cavity", params))  # Re = 1


def test_cavity_profiles_read_the_pieces_twice_and_equal_each_diagnostic_read_alone(cavity_run):
    """Two passes over the pieces: the linear fit at every centre-line point (the lines and Ghia's
    points) and the Shepard sums of the stream-function grid. Each point's sums are its own, so the
    values are bitwise those of one pass per set."""
    from solver.io.snapshots import as_snapshot

    _, params, snaps, _, _ = cavity_run
    run = resolve("cavity", {"resolution": 40, "nu": params["lid_velocity"] * params["length"] / 100.0})
    snap = as_snapshot(snaps[-1])
    passes = []
    real = snap.stream.each
    snap.stream.each = lambda names, fn: (passes.append(names), real(names, fn))[1]
    frame = cavity.profiles(snap, run)
    assert len(passes) == 2
    lines = cavity.centrelines(snaps[-1], run)
    for key in ("u", "v", "y_line", "x_line"):
        np.testing.assert_array_equal(frame[key], lines[key])
    assert (frame["vortex_x"], frame["vortex_y"]) == cavity.snapshot_vortex_centre(snaps[-1], run)
    u, v = cavity.ghia_profiles(snaps[-1], run, 100)
    _, ug, _, vg = cavity_ghia.ghia_points(100)
    assert frame["ghia_u_error"] == np.abs(u - ug).max() and frame["ghia_v_error"] == np.abs(v - vg).max()

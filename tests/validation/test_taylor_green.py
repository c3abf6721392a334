"""Taylor-Green vortex (Re = 100, doubly periodic) against the exact decaying solution.

Figures (solver/cases/taylor_green.py, as PySPH's taylor_green example reports them): the relative
error of the largest particle speed against U exp(-8 pi^2 nu t / L^2) at every output time, and the
L1 error of the speed over all particles relative to the mean exact speed.

The target, 50 x 50 to t = 2 L/U: max-speed error <= 1 % at every output time and L1 <= 1.5 %
at t = 2 (PySPH's EDAC scheme: 1.75 % / 2.0 %); at 100 x 100 both smaller. The shared defaults
(renormalised continuity, delta+ shifting C = 1, Antuono's density diffusion: 0.92 % worst, 0.68 % L1;
the case module's DEFAULTS comment has every variant measured) reach it: the slow tests assert the target and the fall with
resolution. The layout and the exact solution are checked fast (not slow).
"""
import math

import numpy as np
import pytest

from solver.cases import taylor_green as tg
from solver.contract.config import resolve
from solver.numerics.physics.eos import pressure_of
from solver.numerics.setup import lattice_mass
from solver.validation.runner import judge_runs

# The targets are the case's declared checks (``VALIDATION`` in solver/cases/taylor_green.py, what
# `wcsph validate` judges).


def layout_of(**overrides):
    run = resolve("taylor_green", overrides)
    p = run.params
    mass = lattice_mass(run.kernel_id, run.h0, run.dx, p["rho0"]) if p["density"] == "summation" \
        else p["rho0"] * run.dx**2
    geom = run.geometry(mass)
    return run, geom, run.case.layout(p, geom)


# --- fast: the layout and the exact solution ----------------------------------------------------------
@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_layout_is_the_exact_field_on_the_cell_centred_lattice(density):
    run, geom, parts = layout_of(density=density)
    p = run.params
    n, length = p["resolution"], p["length"]
    assert n == 50 and run.dx == pytest.approx(length / n)
    assert len(parts) == n * n == run.particles
    assert np.all(parts.kind == 0)  # fluid only, no walls
    assert run.domain.periodic == (True, True)
    assert run.domain.fluid_lower == (0.0, 0.0) and run.domain.fluid_upper == (length, length)
    # the lattice (i + 1/2) dx on both axes, each point once
    index = parts.x / run.dx - 0.5
    assert np.allclose(index, np.round(index), atol=1e-9)
    cells = {tuple(c) for c in np.round(index).astype(int)}
    assert cells == {(i, j) for i in range(n) for j in range(n)}
    # velocity: the exact field at t = 0, peak U cos(pi/n) on the lattice
    u, v = tg.exact_velocity(parts.x[:, 0], parts.x[:, 1], 0.0, p["velocity"], length, p["nu"])
    assert np.array_equal(parts.v[:, 0], u) and np.array_equal(parts.v[:, 1], v)
    assert np.hypot(u, v).max() == pytest.approx(p["velocity"] * math.cos(math.pi / n), rel=1e-12)
    # pressure: the exact one; density its Tait inverse with the run's c0; volumes m / rho0
    exact_p = tg.exact_pressure(parts.x[:, 0], parts.x[:, 1], 0.0, p["velocity"], length, p["nu"],
                                p["rho0"])
    assert np.allclose(parts.p, exact_p, rtol=0, atol=1e-12)
    assert np.allclose(pressure_of(parts.rho, p["rho0"], run.c0), exact_p, rtol=0, atol=1e-9)
    assert parts.rho.min() < p["rho0"] < parts.rho.max()
    assert np.allclose(parts.m / parts.rho, geom.mass / p["rho0"], rtol=1e-12)
    assert np.allclose(parts.h, run.h0)


def test_exact_solution_decays_at_the_stated_rate():
    p = resolve("taylor_green").params
    U, L, nu, rho0 = p["velocity"], p["length"], p["nu"], p["rho0"]
    assert U * L / nu == pytest.approx(100.0) and p["t_end"] == pytest.approx(2 * L / U)
    assert p["output_interval"] == pytest.approx(0.1 * L / U)
    rate = 8 * math.pi**2 * nu / L**2
    assert tg.decay_rate(p) == pytest.approx(rate)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0, L, 50), rng.uniform(0, L, 50)
    u0, v0 = tg.exact_velocity(x, y, 0.0, U, L, nu)
    p0 = tg.exact_pressure(x, y, 0.0, U, L, nu, rho0)
    for t in (0.25 * L / U, 2 * L / U):
        u, v = tg.exact_velocity(x, y, t, U, L, nu)
        assert np.allclose(u, u0 * math.exp(-rate * t)) and np.allclose(v, v0 * math.exp(-rate * t))
        assert np.allclose(tg.exact_pressure(x, y, t, U, L, nu, rho0), p0 * math.exp(-2 * rate * t))
        assert tg.exact_max_speed(t, p) == pytest.approx(U * math.exp(-8 * math.pi**2 * t * U / (L * 100)))


def test_exact_solution_satisfies_the_navier_stokes_equations():
    """u_t + (u . grad) u = -grad p / rho0 + nu lap u, and div u = 0, by central differences."""
    p = resolve("taylor_green").params
    U, L, nu, rho0 = p["velocity"], p["length"], p["nu"], p["rho0"]
    rng = np.random.default_rng(2)
    x, y, t = rng.uniform(0, L, 20), rng.uniform(0, L, 20), 0.3 * L / U
    e, dt = 1e-4 * L, 1e-4 * L / U

    def vel(x, y, t):
        return np.array(tg.exact_velocity(x, y, t, U, L, nu))

    def pres(x, y):
        return tg.exact_pressure(x, y, t, U, L, nu, rho0)

    w = vel(x, y, t)
    wt = (vel(x, y, t + dt) - vel(x, y, t - dt)) / (2 * dt)
    wx = (vel(x + e, y, t) - vel(x - e, y, t)) / (2 * e)
    wy = (vel(x, y + e, t) - vel(x, y - e, t)) / (2 * e)
    lap = (vel(x + e, y, t) + vel(x - e, y, t) + vel(x, y + e, t) + vel(x, y - e, t) - 4 * w) / e**2
    grad_p = np.array([(pres(x + e, y) - pres(x - e, y)) / (2 * e),
                       (pres(x, y + e) - pres(x, y - e)) / (2 * e)])
    residual = wt + w[0] * wx + w[1] * wy + grad_p / rho0 - nu * lap
    scale = U * U / L  # the size of the inertial terms
    assert np.abs(residual).max() < 1e-5 * scale
    assert np.abs(wx[0] + wy[1]).max() < 1e-6 * U / L


def test_diagnostics_of_the_exact_field():
    """On the exact field the L1 error is 0 and the max-speed error is the lattice's 1 - cos(pi/n);
    profiles.nc, the figures and the plots build from such frames."""
    import matplotlib

    matplotlib.use("Agg")
    run, _, parts = layout_of()
    p = run.params
    n = p["resolution"]
    snaps = []
    for t in np.arange(1, 4) * p["output_interval"]:
        u, v = tg.exact_velocity(parts.x[:, 0], parts.x[:, 1], t, p["velocity"], p["length"], p["nu"])
        snaps.append({"time": t, "kind": parts.kind, "position": parts.x,
                      "velocity": np.column_stack([u, v])})
    frames = [tg.profiles(s, run) for s in snaps]
    lattice = 1 - math.cos(math.pi / n)
    for f in frames:
        assert f["l1_speed_error"] < 1e-12
        assert f["max_speed_error"] == pytest.approx(lattice, rel=1e-9)
    figures = run.case.figures(snaps, run)
    assert figures["max_speed_error_worst"] == pytest.approx(lattice, rel=1e-9)
    assert figures["decay_rate_ratio"] == pytest.approx(1.0, rel=1e-9)
    assert tg.summary_window(p) == p["t_end"]
    times = np.array([s["time"] for s in snaps])
    ds = run.case.profiles_dataset(times, frames, run)
    assert set(ds.data_vars) == {"max_speed", "max_speed_exact", "max_speed_error", "l1_speed_error"}
    assert all(ds[k].attrs["units"] and ds[k].attrs["long_name"] for k in ds.data_vars)
    assert ds.attrs["reynolds"] == pytest.approx(100.0)
    figs = tg.plots(None, ds, run)
    assert set(figs) == {"taylor_green_decay.png", "taylor_green_errors.png"}
    import matplotlib.pyplot as plt

    for fig in figs.values():
        plt.close(fig)


# --- slow: the runs -------------------------------------------------------------------------------
def last_mean_pressure(out):
    import h5py

    with h5py.File(out / "particles.h5", "r") as f:
        snaps = f["snapshots"]
        return float(np.mean(snaps[sorted(snaps)[-1]]["pressure"][()]))


def errors_of(r):
    prof = r.profiles()
    later = prof.time.values > 0
    return (float(prof.max_speed_error.values[later].max()), float(prof.max_speed_error.values[-1]),
            float(prof.l1_speed_error.values[-1]))


@pytest.mark.slow
def test_default_set_up_meets_the_target(run):
    r = run("taylor_green")
    assert r.result.state == "succeeded", r.result.message
    prof = r.profiles()
    assert len(prof.time) == 21 and float(prof.time[-1]) == pytest.approx(0.02)
    worst, last, l1 = errors_of(r)
    figures = r.summary["figures"]
    assert figures["max_speed_error_worst"] == pytest.approx(worst)
    assert figures["max_speed_error"] == pytest.approx(last)
    assert figures["l1_speed_error"] == pytest.approx(l1)
    print(f"taylor_green 50 x 50: max-speed error worst {worst:.2%}, at t = 2 L/U {last:.2%}, "
          f"L1 at t = 2 L/U {l1:.2%}, decay-rate ratio {figures['decay_rate_ratio']:.4f}")
    for name in ("re100_50_max_speed", "re100_50_l1", "re100_50_decay_rate"):  # decay rate within 2 %
        verdict = judge_runs("taylor_green", name, r.out)
        assert verdict.passed, (name, verdict)
    # no mean-pressure drift (the plain continuity equation's 12 Pa; the exact mean is 0)
    assert abs(last_mean_pressure(r.out)) < 1.0


@pytest.mark.slow
def test_errors_fall_with_resolution(run):
    runs = run("taylor_green"), run("taylor_green", resolution=100)
    coarse, fine = (errors_of(r) for r in runs)
    orders = [math.log(c / f) / math.log(2.0) for c, f in zip(coarse, fine)]
    print("taylor_green 50 -> 100: max-speed worst {:.2%} -> {:.2%}, at t = 2 {:.2%} -> {:.2%}, "
          "L1 {:.2%} -> {:.2%}; observed orders {:.2f}, {:.2f}, {:.2f}".format(
              coarse[0], fine[0], coarse[1], fine[1], coarse[2], fine[2], *orders))
    for name in ("re100_50_to_100_max_speed", "re100_50_to_100_l1"):  # worst max-speed and L1 fall
        verdict = judge_runs("taylor_green", name, *(r.out for r in runs))
        assert verdict.passed, (name, verdict)

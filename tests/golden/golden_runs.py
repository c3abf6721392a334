"""The golden set-ups (short runs of every case and of option variants) and how a run's output
becomes the stored arrays, read by both tests/golden/refresh.py and tests/solver/test_golden.py.

Each set-up is a case and its ``--set`` overrides, run for ``STEPS`` steps; what is stored of it
(``collect``): every dataset and the time and step of every snapshot of particles.h5, every
dataset (variables and coordinates) of fields.nc and profiles.nc, and ``SUMMARY_KEYS`` of
summary.json. A run is a subprocess ``python -m wcsph run``, under ``mpiexec -n N`` for N ranks,
in the caller's environment: with PYTHONPATH set, the code it names; else this repository's.
"""
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
MPIEXEC = str(Path(sys.executable).parent / "mpiexec")
STEPS = 200
SUMMARY = "summary.json"
SUMMARY_KEYS = ("steps", "time", "figures", "density_range", "particles", "fluid_particles")
NETCDF = ("fields.nc", "profiles.nc")


@dataclass(frozen=True)
class Setup:
    case: str
    sets: tuple       # KEY=VALUE overrides (output_interval chosen for 3 snapshots in STEPS steps)
    ranks: tuple = (1,)  # the rank counts the test runs it on (the answer is the same on any)


CAVITY = ("resolution=16", "output_interval=0.035")
POISEUILLE = ("resolution=16", "periodic_particles=12")
TAYLOR_GREEN = ("resolution=20", "output_interval=0.0017")
# Each case with its own defaults, then variants that between them turn on every non-default
# option of the pair passes, the wall treatments, the shifting and the integrators.
SETUPS = {
    "cavity": Setup("cavity", ("resolution=20", "output_interval=0.025"), (1, 2)),
    "poiseuille": Setup("poiseuille", (*POISEUILLE, "output_interval=0.09"), (1, 2)),
    "couette": Setup("couette", ("resolution=16", "periodic_particles=12", "output_interval=0.09"),
                     (1, 2)),
    "taylor_green": Setup("taylor_green", TAYLOR_GREEN, (1, 2)),
    "cylinders": Setup("cylinders", ("resolution=20", "output_interval=0.06"), (1, 2)),
    "cavity_summation": Setup("cavity", (*CAVITY, "density=summation", "variable_h=true",
                                         "kernel=wendland_c2", "viscosity=both",
                                         "shifting_form=skillen", "shift_density=gradient",
                                         "integrator=midpoint")),
    "cavity_repulsive": Setup("cavity", (*CAVITY, "boundary=repulsive", "viscosity=both",
                                         "shift_density=ale")),
    # on 2 ranks too: the wall rows' density and pressure come from the fluid, and their halo
    # rows are refreshed before the pre-pass reads them
    "cavity_extrapolated": Setup("cavity", (*CAVITY, "wall_pressure=extrapolated",
                                            "wall_velocity=prescribed", "integrator=pec"), (1, 2)),
    "cavity_dynamic_walls": Setup("cavity", (*CAVITY, "wall_density_floor=true",
                                             "wall_diffusion=true", "wall_relaxation=0",
                                             "continuity_form=plain", "shifting_form=skillen",
                                             "shift_density=ale", "integrator=midpoint")),
    "cavity_transport": Setup("cavity", (*CAVITY, "transport_velocity=true",
                                         "density_diffusion=none", "continuity_form=plain",
                                         "shifting=0", "wall_velocity=prescribed")),
    "poiseuille_variable_h": Setup("poiseuille", (*POISEUILLE, "output_interval=0.045",
                                                  "kernel=wendland_c2", "variable_h=true",
                                                  "viscosity=both", "density_diffusion=molteni",
                                                  "wall_diffusion=true", "shift_density=gradient",
                                                  "integrator=pec")),
    "taylor_green_artificial": Setup("taylor_green", (*TAYLOR_GREEN, "viscosity=artificial",
                                                      "density=summation", "integrator=midpoint")),
}


def golden_file(name):
    return HERE / f"{name}.npz"


def command(setup, out, ranks=1):
    """The command line of a set-up's run into ``out`` on ``ranks`` ranks."""
    run = [sys.executable, "-m", "wcsph", "run", setup.case, "--out", str(out), "--quiet"]
    for item in (*setup.sets, f"max_steps={STEPS}", "t_end=10"):
        run += ["--set", item]
    return run if ranks == 1 else [MPIEXEC, "-n", str(ranks), *run]


def solve(setup, out, ranks=1, timeout=600):
    """Run a set-up (a subprocess in ``out``'s parent, so that no working directory shadows the
    code under test); returns the CompletedProcess."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    return subprocess.run(command(setup, out, ranks), capture_output=True, text=True,
                          env=environment(), timeout=timeout, stdin=subprocess.DEVNULL,
                          cwd=out.parent)


def environment():
    """The runs' environment: the caller's without fault hooks, PYTHONPATH this repository's
    unless the caller set one."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_TEST")}
    env.setdefault("PYTHONPATH", str(ROOT))
    return env


def code_path():
    """Where the runs import the solver from."""
    proc = subprocess.run([sys.executable, "-c", "import solver; print(solver.__path__[0])"],
                          capture_output=True, text=True, env=environment(), cwd=HERE, check=True)
    return proc.stdout.strip()


def collect(out):
    """What is stored of a run in ``out``: {'FILE/PATH': array}; summary.json's keys as one JSON
    string under 'summary.json'."""
    out, arrays = Path(out), {}
    with h5py.File(out / "particles.h5", "r") as f:
        snaps = f["snapshots"]
        for name in sorted(snaps):
            group = snaps[name]
            for key in sorted(group):
                arrays[f"particles.h5/{name}/{key}"] = group[key][()]
            for key in ("time", "step"):
                arrays[f"particles.h5/{name}@{key}"] = np.asarray(group.attrs[key])
    for file in NETCDF:
        with h5py.File(out / file, "r") as f:
            f.visititems(lambda path, item, file=file: _dataset(arrays, f"{file}/{path}", item))
    summary = json.loads((out / SUMMARY).read_text())
    arrays[SUMMARY] = np.asarray(json.dumps({k: summary.get(k) for k in SUMMARY_KEYS}))
    return arrays


def _dataset(arrays, key, item):
    if isinstance(item, h5py.Dataset):
        arrays[key] = item[()]


def save(name, arrays):
    np.savez_compressed(golden_file(name), **arrays)


def load(name):
    with np.load(golden_file(name), allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def differences(stored, got):
    """Every way ``got`` differs from ``stored``, one line each (empty: bitwise the same)."""
    lines = [f"{key}: missing from the run" for key in sorted(set(stored) - set(got))]
    lines += [f"{key}: not in the golden file" for key in sorted(set(got) - set(stored))]
    for key in sorted(set(stored) & set(got)):
        a, b = stored[key], got[key]
        if key == SUMMARY:
            lines += _summary_differences(json.loads(str(a)), json.loads(str(b)))
        elif a.dtype != b.dtype or a.shape != b.shape:
            lines.append(f"{key}: dtype/shape {a.dtype}{a.shape} stored, {b.dtype}{b.shape} now")
        elif not np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"):
            lines.append(_value_difference(key, a, b))
    return lines


def _value_difference(key, a, b):
    same = a == b
    if a.dtype.kind in "fc":
        same |= np.isnan(a) & np.isnan(b)
    first = np.unravel_index(np.argmin(same), a.shape) if a.shape else ()
    with np.errstate(invalid="ignore", over="ignore"):
        diff = np.abs(a.astype(np.float64) - b.astype(np.float64))[~same]
    finite = diff[np.isfinite(diff)]
    largest = finite.max() if finite.size else np.nan  # nan: only NaN against a number differs
    return (f"{key}: {int((~same).sum())} of {a.size} values differ, largest difference "
            f"{largest:.6g}; first at {tuple(int(i) for i in first)}: {a[first].item()!r} stored, "
            f"{b[first].item()!r} now")


def _summary_differences(a, b):
    return [f"{SUMMARY} {key}: {json.dumps(a.get(key))} stored, {json.dumps(b.get(key))} now"
            for key in sorted(set(a) | set(b)) if json.dumps(a.get(key)) != json.dumps(b.get(key))]

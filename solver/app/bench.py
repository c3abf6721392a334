"""`wcsph bench` / `make bench`: the speed benchmarks. They print figures; they are never timed tests.

``main`` (`wcsph bench`): the cavity at resolution 200 (40,000 fluid particles plus walls) with the
Wendland C2 kernel and h = 1.414 dx (about 25 neighbours, as DualSPHysics' usual set-up) for a fixed
number of steps on one process: particles, steps, JIT (or cache-load) time, loop time, particle-steps
per second and peak memory per particle (numpy allocations traced by tracemalloc during set-up and
loop), and the loop's time per phase (solver/contract/phases.py) with the time outside the pair passes per
step and a rebuild in force evaluations, first with the plain numerics (``PLAIN_NUMERICS``), then
with the default numerics (``NEW_NUMERICS``); then a small run (the Re = 100 cavity at 50 x 50,
``SMALL``) and its rate against both and against the same set-up at the bench's resolution (only the
size differs), and the same small run with the plain bench's kernel and numerics against the plain
bench (like against like); then the fixed cost per step, fitted over the small run's set-up at a
few sizes (``fixed_cost``).

``re100_bench`` (`python -m solver.app.bench re100`): that small run as a user runs it, to t = 10 l/U
with its outputs, against PySPH's 280 s on this machine (measured once, with PySPH 1.0b2).

``mpi_bench`` (`python -m solver.app.bench mpi [RESOLUTION [STEPS]]`): the cavity on 1 and 2 ranks
(MPI strips, solver/parallel/strips.py): loop time, speed-up and the share of the halo refresh,
halo selection, migration and reductions; each rank count runs in its own ``mpiexec`` subprocess
(``python -m solver.app.bench mpi-worker RESOLUTION STEPS``).
"""
import json
import os
import shutil
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from solver.cases.registry import BENCH as BENCH_CASE  # the one case the bench times
from solver.app.command import run_command, under_mpiexec
from solver.contract.config import resolve
from solver.numerics.integrator import INTEGRATORS
from solver.parallel.strips import Strips, world_from_environment
from solver.numerics.setup import build
from solver.app.simulation import Simulation
from solver.contract.stability import run_time_step


def measure(resolution, steps, bench_kernel=True, trace_memory=True, **overrides):
    """One run of the bench case; with ``trace_memory`` its peak memory is traced (tracemalloc,
    which slows every Python allocation: the fixed-cost fit runs without it), after the same set-up
    has run a few steps at resolution 10 untraced, so that what numba allocates to load or compile
    its functions (some 15 MB, once per process) is not counted per particle."""
    kernel = {"kernel": "wendland_c2", "h_over_dx": 1.414} if bench_kernel else {}
    if trace_memory:
        measure(10, 5, bench_kernel, False, **overrides)
    run = resolve(BENCH_CASE, {"resolution": resolution, **kernel, "max_steps": steps, **overrides})
    if trace_memory:
        tracemalloc.start()
    model = build(run)
    integrator = INTEGRATORS[run.params["integrator"]](model)
    sim = Simulation(model, integrator, run.params["t_end"], run.params["output_interval"], steps)
    sim.run(lambda snap: None)
    peak = None
    if trace_memory:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    n = model.n_own
    return {"particles": n, "steps": sim.step, "jit_seconds": sim.jit_seconds,
            "loop_seconds": sim.wall_seconds, "particle_steps_per_second": n * sim.step / sim.wall_seconds,
            "peak_bytes_per_particle": None if peak is None else peak / n,
            "integrator": run.params["integrator"], **sim.phases()}


FIXED_RESOLUTIONS, FIXED_STEPS = (10, 20, 30, 40), 1500


def fixed_cost(resolutions=FIXED_RESOLUTIONS, steps=FIXED_STEPS):
    """The fixed cost of a step, for the small run's set-up (SMALL) at a few resolutions, without
    memory tracing: the time per step (the loop's less its rebuilds and output: a rebuild has its
    own figure, output its own schedule) against the particle count. The smallest set-up's whole
    step bounds the fixed cost from above; the least-squares line's intercept estimates it (it can
    come out below zero: the cost per particle grows a little with the size, as the rows outgrow
    the caches). Returns (intercept s, slope s, [(particles, seconds per step), ...])."""
    points = []
    for res in resolutions:
        r = measure(res, steps, bench_kernel=False, trace_memory=False, **SMALL)
        ph = r["phase_seconds"]
        step = r["loop_seconds"] - ph["neighbour_lists"] - ph["rebuild"] - ph["output"]
        points.append((r["particles"], step / r["steps"]))
    n, t = (np.array(c, dtype=float) for c in zip(*points))
    slope, intercept = np.polyfit(n, t, 1)
    return intercept, slope, points


# every case's default numerics: renormalised continuity, delta+ shift C = 1, Antuono's density
# diffusion
NEW_NUMERICS = {"continuity_form": "renormalised", "shifting_form": "delta_plus", "shifting": 1.0,
                "density_diffusion": "antuono"}


# the plain numerics, every case's default before the current ones: plain continuity, no density
# diffusion, no shifting (the plain bench; with {} it would time the defaults twice)
PLAIN_NUMERICS = {"continuity_form": "plain", "shifting_form": "skillen", "shifting": 0.0,
                  "density_diffusion": "none"}


def print_phases(r):
    """The loop's time per phase, the fixed cost per step and a rebuild against a force pass."""
    loop = r["loop_seconds"]
    for phase, sec in r["phase_seconds"].items():
        if sec > 0.0:
            calls = r["phase_calls"][phase]
            print(f"    {phase:<22}{sec:7.3f} s {sec / loop:6.1%}" + (f"  ({calls} calls)" if calls else ""))
    if r["fixed_seconds_per_step"] is not None:
        print(f"  outside the pair passes   {r['fixed_seconds_per_step'] * 1e3:.3f} ms a step "
              "(loop minus pair passes, rebuilds and output: O(N) sweeps and the fixed cost)")
    if r["force_evaluation_seconds"]:
        print(f"  one force evaluation      {r['force_evaluation_seconds'] * 1e3:.2f} ms "
              "(its pair passes: pre-pass, wall state, forces)")
    if r["rebuild_over_force_evaluation"]:
        print(f"  one rebuild               {r['rebuild_seconds'] * 1e3:.2f} ms = "
              f"{r['rebuild_over_force_evaluation']:.2f} force evaluations")


def main(steps=100, resolution=200):
    start = time.perf_counter()
    rates = []
    for label, overrides in (("the plain numerics", PLAIN_NUMERICS),
                              ("the new default numerics", NEW_NUMERICS)):
        r = measure(resolution, steps, **overrides)
        rates.append(r["particle_steps_per_second"])
        print(f"{BENCH_CASE} resolution={resolution}, wendland_c2, h=1.414 dx, one process, {label}"
              + "".join(f" {k}={v}" for k, v in overrides.items()))
        print(f"  particles                 {r['particles']}")
        print(f"  steps                     {r['steps']}")
        print(f"  JIT / cache load          {r['jit_seconds']:.2f} s")
        print(f"  loop                      {r['loop_seconds']:.2f} s "
              f"({r['loop_cpu_seconds']:.2f} s of CPU: a figure that a shared machine's load inflates less)")
        print(f"  particle-steps per second {r['particle_steps_per_second'] / 1e6:.3f} M "
              f"({r['particles'] * r['steps'] / r['loop_cpu_seconds'] / 1e6:.3f} M per CPU second)")
        print(f"  peak memory               {r['peak_bytes_per_particle']:.0f} bytes per particle")
        print("  time per phase")
        print_phases(r)
    # a small run as users make them: the Re = 100 cavity at 50 x 50, the case's own kernel
    r = measure(SMALL_RESOLUTION, SMALL_STEPS, bench_kernel=False, **SMALL)
    print(f"{BENCH_CASE} resolution={SMALL_RESOLUTION} " + " ".join(f"{k}={v}" for k, v in SMALL.items())
          + ", the case's kernel, "
          f"one process, {r['particles']} particles, {r['steps']} steps, integrator {r['integrator']}")
    print(f"  particle-steps per second {r['particle_steps_per_second'] / 1e6:.3f} M "
          f"({r['particle_steps_per_second'] / rates[0]:.0%} of the plain bench above, "
          f"{r['particle_steps_per_second'] / rates[1]:.0%} of the second, its numerics; "
          f"{r['particles'] * r['steps'] / r['loop_cpu_seconds'] / 1e6:.3f} M per CPU second)")
    print("  time per phase")
    print_phases(r)
    # the same run made big: the one comparison in which only the size differs
    big = measure(resolution, SMALL_STEPS // 6, bench_kernel=False, trace_memory=False, **SMALL)
    print(f"  the same set-up at resolution {resolution} ({big['particles']} particles, "
          f"{big['steps']} steps): {big['particle_steps_per_second'] / 1e6:.3f} M particle-steps per "
          f"second; the small run is at {r['particle_steps_per_second'] / big['particle_steps_per_second']:.0%} of it")
    # the small run with the plain bench's kernel and numerics: like against like, as the speed
    # target was first measured (its numerics were every case's default then)
    like = measure(SMALL_RESOLUTION, SMALL_STEPS, trace_memory=False, **{**SMALL, **PLAIN_NUMERICS})
    print(f"  the same small run with the plain bench's kernel and numerics: "
          f"{like['particle_steps_per_second'] / 1e6:.3f} M particle-steps per second, "
          f"{like['particle_steps_per_second'] / rates[0]:.0%} of the plain bench "
          f"(integrator {like['integrator']})")
    intercept, slope, points = fixed_cost()
    print(f"fixed cost per step         at most {points[0][1] * 1e3:.3f} ms: a whole step of the small run's "
          f"set-up at {points[0][0]} particles (resolution {FIXED_RESOLUTIONS[0]}; rebuilds and output "
          f"left out; {FIXED_STEPS} steps, one process, no memory tracing)")
    print(f"  least-squares line through " + ", ".join(f"{n} particles {t * 1e3:.3f} ms" for n, t in points)
          + f": intercept {intercept * 1e3:.3f} ms, slope {slope * 1e9:.0f} ns a particle-step")
    print(f"  total                     {time.perf_counter() - start:.1f} s")
    return 0


SMALL = {"nu": 1e-8}  # Re = U L / nu = 100 with the cavity's U = 1 mm/s, L = 1 mm
SMALL_RESOLUTION, SMALL_STEPS = 50, 600


# --- the MPI benchmark -------------------------------------------------------------------------------
def _bench_worker(resolution, steps):
    """One benchmark run on this process's ranks; rank 0 prints one JSON line."""
    rank, size = world_from_environment()
    run = resolve(BENCH_CASE, {"resolution": resolution, "max_steps": steps}, ranks=size)
    model = build(run, Strips.world if size > 1 else None)
    integrator = INTEGRATORS[run.params["integrator"]](model)
    sim = Simulation(model, integrator, run.params["t_end"], run.params["output_interval"], steps)
    halo = model.halo
    sim.warm_up()
    before = dict(getattr(halo, "seconds", {}))
    sim.run(lambda snap: None)
    after = getattr(halo, "seconds", {})
    spent = {k: after[k] - before.get(k, 0.0) for k in after}
    loop = sim.wall_seconds
    rebuilds = getattr(halo, "rebuilds", None)  # during the loop
    t0 = time.perf_counter()
    model.rebuild()  # one forced rebuild (wrap, migrate, select, relist): its cost
    rebuild = time.perf_counter() - t0
    if size > 1:
        loop, rebuild = halo.max(loop), halo.max(rebuild)
        spent = {k: halo.max(v) for k, v in spent.items()}
    if rank == 0:
        print(json.dumps({"ranks": size, "particles": halo.sum(model.n_own) if size > 1 else model.n_own,
                          "steps": sim.step, "loop_seconds": loop, "seconds": spent,
                          "rebuilds": rebuilds, "rebuild_seconds": rebuild}),
              flush=True)
    elif size > 1:
        halo.sum(model.n_own)


def mpi_bench(resolution=300, steps=50, ranks=(1, 2)):
    """The bench case at ``resolution`` for ``steps`` steps on each rank count: speed-up and halo
    share."""
    results = {}
    for n in ranks:
        cmd = under_mpiexec([sys.executable, "-m", "solver.app.bench", "mpi-worker", str(resolution), str(steps)], n)
        env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_TEST")}
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout
        results[n] = json.loads([line for line in out.splitlines() if line.startswith("{")][-1])
    base = results[ranks[0]]["loop_seconds"]
    print(f"{BENCH_CASE} resolution={resolution}, {results[ranks[0]]['particles']} particles, "
          f"{steps} steps (loop time, JIT excluded)")
    for n, r in results.items():
        s = r["seconds"]
        comm = s.get("refresh", 0.0) + s.get("select", 0.0) + s.get("migrate", 0.0)
        share = comm / r["loop_seconds"] if r["loop_seconds"] > 0 else 0.0
        per_step = r["loop_seconds"] / max(r["steps"], 1) * 1e3
        print(f"  {n} rank(s): loop {r['loop_seconds']:.2f} s, {per_step:.1f} ms/step, "
              f"speed-up {base / r['loop_seconds']:.2f}x; halo refresh {s.get('refresh', 0.0):.3f} s, "
              f"select {s.get('select', 0.0):.3f} s, migration {s.get('migrate', 0.0):.3f} s, "
              f"reductions {s.get('reduce', 0.0):.3f} s: halo+migration {share:.1%} of the loop"
              + (f" ({r['rebuilds']} rebuilds)" if r.get("rebuilds") is not None else "")
              + f"; one rebuild {r['rebuild_seconds'] * 1e3:.0f} ms")
    return results


def output_bench(resolution=1000, snapshots=20, ranks=2, steps_between=20, out="out/bench-output"):
    """What outputs cost at scale: the bench case at ``resolution`` on ``ranks`` ranks with a
    snapshot every ``steps_between`` steps: the write time of each snapshot, output as a share of the
    loop, the peak memory of the writing rank and of the others, bytes on disk per particle per
    snapshot. Figures from the run's summary.json (``output``)."""
    run = resolve(BENCH_CASE, {"resolution": resolution})
    dt = run_time_step(run.params, run.h0, run.c0)  # the force limit is larger here
    steps = steps_between * (snapshots - 1)
    sets = {"resolution": resolution, "max_steps": steps, "t_end": 1.0,
            "output_interval": steps_between * dt * (1 - 1e-6)}
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run(run_command(BENCH_CASE, out, ranks, sets=sets, flags=["--quiet"]), check=True)
    summary = json.loads((Path(out) / "summary.json").read_text())
    o = summary["output"]
    written = sum(f.stat().st_size for f in Path(out).rglob("*") if f.is_file() and f.suffix in (".h5", ".nc", ".vtkhdf"))
    n, s = summary["particles"], o["snapshots"]
    seconds = o["snapshot_seconds"]
    print(f"{BENCH_CASE} resolution={resolution}, {n} particles, {ranks} rank(s), {summary['steps']} steps, "
          f"{s} snapshots")
    print(f"  snapshot write time: first in the loop {seconds[1]:.2f} s, last in the loop {seconds[-2]:.2f} s "
          f"(t = 0: {seconds[0]:.2f} s, end: {seconds[-1]:.2f} s)")
    loop = np.array(seconds[1:-1])  # the snapshots written in the loop
    k = min(5, len(loop))
    slope = np.polyfit(np.arange(len(loop)), loop, 1)[0] / loop.mean() if len(loop) > 1 else 0.0
    print(f"  in the loop: first {k} average {loop[:k].mean():.2f} s, last {k} {loop[-k:].mean():.2f} s; "
          f"least-squares trend {slope:+.1%} of the mean per snapshot")
    print(f"  output share of the loop {o['share_of_loop']:.1%} (loop {summary['wall_seconds']:.1f} s)")
    print(f"  peak memory: writer (rank 0) {o['peak_rss_bytes_rank0'] / 2**20:.0f} MiB, "
          f"largest other rank {(o['peak_rss_bytes_other_ranks'] or 0) / 2**20:.0f} MiB")
    print(f"  on disk {written / (n * s):.0f} bytes per particle per snapshot "
          f"(particles.h5, particles.vtkhdf, fields.nc, profiles.nc)")
    return summary


PYSPH_RE100_SECONDS = 280.0  # PySPH 1.0b2's cavity example, Re = 100, 50 x 50, one process, this machine


RE100_T_END = 10.0  # s: 10 l/U, the length of PySPH's run it is compared with (t_end = auto runs 15 l/U)


def re100_bench(out="out/bench-re100"):
    """The Re = 100 cavity at 50 x 50 to t = 10 l/U as a user runs it, one process, outputs on:
    loop time against PySPH's 280 s on this machine for the same length, and Ghia's errors."""
    shutil.rmtree(out, ignore_errors=True)
    sets = {**SMALL, "resolution": SMALL_RESOLUTION, "t_end": RE100_T_END}
    subprocess.run(run_command(BENCH_CASE, out, sets=sets, flags=["--quiet"]), check=True,
                   stdout=subprocess.DEVNULL)
    s = json.loads((Path(out) / "summary.json").read_text())
    loop, f = s["wall_seconds"], s["figures"]
    print(f"{BENCH_CASE} resolution={SMALL_RESOLUTION} " + " ".join(f"{k}={v}" for k, v in SMALL.items())
          + f" to t = {s['time']:g} s, one process, integrator {s['parameters']['integrator']}, "
          f"{s['particles']} particles, {s['steps']} steps")
    print(f"  loop                      {loop:.1f} s ({PYSPH_RE100_SECONDS / loop:.1f} x faster than "
          f"PySPH's {PYSPH_RE100_SECONDS:.0f} s; output {s['phase_seconds']['output'] / loop:.0%} of it)")
    print(f"  particle-steps per second {s['particle_steps_per_second'] / 1e6:.3f} M")
    print("  Ghia errors / U (u, v)    mean of the last l/U (%.4f, %.4f), last snapshot (%.4f, %.4f)"
          % (*f["ghia_error_mean"], *f["ghia_error_last"]))
    return s


def cmd_bench(args):
    """`wcsph bench` (solver/app/cli.py's parser)."""
    return main(steps=args.steps, resolution=args.resolution)


USAGE = ("usage: python -m solver.app.bench [steps [resolution]] | mpi [resolution [steps]] | "
         "output [resolution [snapshots [ranks [steps_between]]]] | re100")

if __name__ == "__main__":
    argv = sys.argv[1:]
    if argv[:1] == ["mpi-worker"]:
        _bench_worker(int(argv[1]), int(argv[2]))
    elif argv[:1] == ["mpi"]:
        mpi_bench(*(int(a) for a in argv[1:3]))
    elif argv[:1] == ["output"]:
        output_bench(*(int(a) for a in argv[1:5]))
    elif argv == ["re100"]:
        re100_bench()
    elif all(a.isdigit() for a in argv[:2]) and len(argv) <= 2:
        sys.exit(main(*(int(a) for a in argv)))
    else:
        sys.exit(USAGE)

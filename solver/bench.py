"""`wcsph bench` / `make bench`: the speed benchmark. It prints figures; it is never a timed test.

The cavity at resolution 200 (40,000 fluid particles plus walls) with the Wendland C2 kernel and
h = 1.414 dx (about 25 neighbours, as DualSPHysics' usual set-up) for a fixed number of steps on one
process: particles, steps, JIT (or cache-load) time, loop time, particle-steps per second and peak
memory per particle (numpy allocations traced by tracemalloc during set-up and loop).
"""
import time
import tracemalloc

from solver.integrator import Midpoint
from solver.params import resolve
from solver.setup import build, resolve_auto
from solver.simulation import Simulation


def measure(resolution, steps, **overrides):
    params = resolve_auto("cavity", resolve("cavity", {
        "resolution": resolution, "kernel": "wendland_c2", "h_over_dx": 1.414,
        "max_steps": steps, **overrides}))
    tracemalloc.start()
    model, _ = build("cavity", params)
    sim = Simulation(model, Midpoint(model), params["t_end"], params["output_interval"], steps)
    sim.run(lambda snap: None)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    n = model.n_own
    return {"particles": n, "steps": sim.step, "jit_seconds": sim.jit_seconds,
            "loop_seconds": sim.wall_seconds, "particle_steps_per_second": n * sim.step / sim.wall_seconds,
            "peak_bytes_per_particle": peak / n}


def main(steps=100, resolution=200):
    start = time.perf_counter()
    r = measure(resolution, steps)
    print(f"cavity resolution={resolution}, wendland_c2, h=1.414 dx, one process")
    print(f"  particles                 {r['particles']}")
    print(f"  steps                     {r['steps']}")
    print(f"  JIT / cache load          {r['jit_seconds']:.2f} s")
    print(f"  loop                      {r['loop_seconds']:.2f} s")
    print(f"  particle-steps per second {r['particle_steps_per_second'] / 1e6:.3f} M")
    print(f"  peak memory               {r['peak_bytes_per_particle']:.0f} bytes per particle")
    print(f"  total                     {time.perf_counter() - start:.1f} s")
    return 0

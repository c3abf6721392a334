"""MPI strips along x: one strip per rank, halo exchange, migration and load balancing.

The domain's x extent (one period with periodic x) is cut into ``size`` strips, one per rank. Borders
lie on a fixed global grid of bins, BINS_PER_RADIUS bins per neighbour-list radius, and a particle
belongs to the strip that holds its bin, so every rank computes the same owner for the same x. Each
strip is at least one radius (BINS_PER_RADIUS bins) wide; a case with more ranks than that allows is
refused before it starts (ParameterError, which says how many ranks the case can use).

:class:`Strips` is the halo of solver/halo.py for several ranks:

* ``migrate(owned)`` (at each neighbour rebuild): sends particles that crossed a border to their new
  owner (Alltoallv of packed float64 rows). Before that, the global histogram of x over the bins
  (Allreduce) gives every rank the same load per strip; when max/mean - 1 exceeds THRESHOLD the
  borders move to the bin edges nearest the equal-count quantiles (same result on every rank).
* ``select(x_owned, band)``: every owned particle whose x + shift (shift 0, and +-period when
  periodic) lies within ``band`` of another strip (or of its own, for a non-zero shift) is sent to
  that strip's rank, once per (destination, shift), so halo rows are unique per (id, shift). The
  receiver adds the shift to the owner's x, as PeriodicImages does.
* ``refresh(arrays, n_own, names)`` (between stages, the hot path): the same rows, values only,
  packed into one float64 buffer per call and exchanged with Irecv/Isend with the peers only.
* ``min``/``max``/``sum`` (Allreduce of one value), ``agree`` (once per step: the stop request and the
  state check, so every rank stops at the same step with the failing rank's message) and ``gather``
  (the owned rows to rank 0 at output times).

mpi4py is imported here (lazily, in :func:`mpi`) and nowhere else but the run entry; importing this
module does not start MPI. :func:`guarded` is the run entry's wrapper: an exception on one rank prints
``wcsph: error: ...`` from that rank and aborts every rank (MPI_Abort), so a run never hangs.

Test hooks (environment variables, read at start-up): WCSPH_TEST_BORDERS="f1,f2,..." starts with
the given interior borders (fractions of the x extent) instead of balanced ones;
WCSPH_TEST_FAIL_RANK=R (with WCSPH_TEST_FAIL_STEP=S, default 3, and WCSPH_TEST_FAIL_MODE = raise |
unstable | kill, default raise) makes rank R fail after step S.
"""
import os
import sys
import time as clock
from dataclasses import fields

import numpy as np

from solver.params import ParameterError
from solver.particles import Particles

THRESHOLD = 0.10        # rebalance when the largest strip holds more than (1 + THRESHOLD) x the mean
BINS_PER_RADIUS = 16    # border grid: bins per neighbour-list radius (the narrowest strip)
BAND_MARGIN = 1e-6      # halo band widened by this fraction: a superset is harmless (lists filter)
TAG = 7


def mpi():
    from mpi4py import MPI

    return MPI


def world_from_environment():
    """(rank, size) from the launcher's environment, without importing MPI (1 process: (0, 1))."""
    for rank_key, size_key in (("PMI_RANK", "PMI_SIZE"), ("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE")):
        if size_key in os.environ:
            return int(os.environ.get(rank_key, "0")), int(os.environ[size_key])
    return 0, 1


# --- packing particle rows into float64 buffers (ids and kinds are exact in float64) ---------------
def _columns(p):
    return [(f.name, getattr(p, f.name)) for f in fields(p)]


def pack(p, rows=None):
    """Rows of a Particles as one (n, k) float64 array, fields side by side."""
    cols = _columns(p)
    n = len(p) if rows is None else len(rows)
    width = sum(1 if a.ndim == 1 else a.shape[1] for _, a in cols)
    buf = np.empty((n, width))
    c = 0
    for _, a in cols:
        w = 1 if a.ndim == 1 else a.shape[1]
        data = a if rows is None else a[rows]
        buf[:, c:c + w] = data.reshape(n, w)
        c += w
    return buf


def unpack(buf, like):
    """A Particles from a pack()ed buffer, with the dtypes and widths of ``like``."""
    out, c = {}, 0
    for name, a in _columns(like):
        w = 1 if a.ndim == 1 else a.shape[1]
        block = buf[:, c] if a.ndim == 1 else buf[:, c:c + w]
        out[name] = np.array(block, dtype=a.dtype, order="C")
        c += w
    return Particles(**out)


class Strips:
    """The halo of one rank among ``comm.size`` strips along x (see the module docstring)."""

    def __init__(self, comm, domain, radius, test_borders=None):
        self.comm = comm
        self.MPI = mpi()
        self.size, self.rank = comm.Get_size(), comm.Get_rank()
        self.period = domain.period_x
        self.lo, self.hi = (0.0, self.period) if self.period is not None else \
            (float(domain.lower[0]), float(domain.upper[0]))
        self.radius = float(radius)
        self.bin = self.radius / BINS_PER_RADIUS
        self.nbins = max(1, int((self.hi - self.lo) // self.bin))  # the last bin reaches hi
        self.max_ranks = max(1, self.nbins // BINS_PER_RADIUS)
        if self.size > self.max_ranks:
            raise ParameterError(
                "ranks", self.size,
                f"at most {self.max_ranks} rank(s) for this case: every strip must be at least the "
                f"neighbour radius {self.radius:.4g} m wide and the x extent is "
                f"{self.hi - self.lo:.4g} m", "too many MPI ranks:")
        self.test_borders = test_borders
        self.cuts = None                      # interior borders as bin indices, (size - 1,)
        self.counts = np.zeros(self.size, dtype=np.int64)
        self.n_total = 0
        self.rebuilds = 0
        self.rebalances = 0
        self.migrated = 0
        self.seconds = {"refresh": 0.0, "select": 0.0, "migrate": 0.0, "reduce": 0.0}
        self.src = np.zeros(0, dtype=np.int64)
        self._no_peers()

    @classmethod
    def world(cls, domain, scheme):
        """The strips of MPI.COMM_WORLD for a model (a factory for solver.setup.build)."""
        fractions = os.environ.get("WCSPH_TEST_BORDERS")
        borders = [float(f) for f in fractions.split(",")] if fractions else None
        return cls(mpi().COMM_WORLD, domain, scheme.radius, borders)

    # --- ownership ---------------------------------------------------------------------------------
    def _bins(self, x):
        b = np.floor((x - self.lo) / self.bin)
        return np.clip(b, 0, self.nbins - 1).astype(np.int64)

    def _owner(self, bins, cuts=None):
        return np.searchsorted(self.cuts if cuts is None else cuts, bins, side="right")

    def _loads(self, hist, cuts):
        edges = np.concatenate([[0], cuts, [self.nbins]])
        cum = np.concatenate([[0], np.cumsum(hist)])
        return cum[edges[1:]] - cum[edges[:-1]]

    @staticmethod
    def imbalance(loads):
        mean = loads.sum() / len(loads)
        return float(loads.max() / mean - 1.0) if mean > 0 else 0.0

    def _clamped(self, wanted):
        """Bin indices of the interior borders, each strip at least BINS_PER_RADIUS bins wide."""
        cuts, prev, w = [], 0, BINS_PER_RADIUS
        for k, j in enumerate(wanted, start=1):
            j = min(max(int(j), prev + w), self.nbins - w * (self.size - k))
            cuts.append(j)
            prev = j
        return np.array(cuts, dtype=np.int64)

    def _balanced(self, hist):
        """Borders at the bin edges nearest the equal-count quantiles of the histogram."""
        cum = np.concatenate([[0], np.cumsum(hist)])
        total = cum[-1]
        wanted = [int(np.argmin(np.abs(cum - total * k / self.size))) for k in range(1, self.size)]
        return self._clamped(wanted)

    def borders(self):
        """The interior borders in x (m)."""
        return [self.lo + int(j) * self.bin for j in self.cuts]

    def _strip(self, d):
        """The x interval of strip d; the outer ends are open unless x is periodic."""
        inner = self.borders()
        left = inner[d - 1] if d > 0 else (self.lo if self.period is not None else -np.inf)
        right = inner[d] if d < self.size - 1 else (self.hi if self.period is not None else np.inf)
        return left, right

    def migrate(self, own):
        """Send owned particles that crossed a border (or all but this strip's, the first time)."""
        t0 = clock.perf_counter()
        bins = self._bins(own.x[:, 0])
        if self.cuts is None:
            # First call: every rank holds the whole case, built from the same parameters.
            hist = np.bincount(bins, minlength=self.nbins)
            if self.test_borders is not None:
                self.cuts = self._clamped([round(f * self.nbins) for f in self.test_borders])
            else:
                self.cuts = self._balanced(hist)
            self.n_total = len(own)
            self.counts = self.initial_counts = self._loads(hist, self.cuts)
            own = own.take(np.flatnonzero(self._owner(bins) == self.rank))
            self.seconds["migrate"] += clock.perf_counter() - t0
            return own
        self.rebuilds += 1
        hist = np.bincount(bins, minlength=self.nbins).astype(np.int64)
        self.comm.Allreduce(self.MPI.IN_PLACE, hist, op=self.MPI.SUM)
        loads = self._loads(hist, self.cuts)
        if self.imbalance(loads) > THRESHOLD:
            cuts = self._balanced(hist)
            new = self._loads(hist, cuts)
            if self.imbalance(new) < self.imbalance(loads):
                self.cuts, loads = cuts, new
                self.rebalances += 1
        self.counts = loads
        dest = self._owner(bins)
        stay = np.flatnonzero(dest == self.rank)
        leave = np.flatnonzero(dest != self.rank)
        leave = leave[np.argsort(dest[leave], kind="stable")]
        send_counts = np.bincount(dest[leave], minlength=self.size).astype(np.int64)
        recv_counts = np.empty_like(send_counts)
        self.comm.Alltoall(send_counts, recv_counts)
        send = pack(own, leave)
        width = send.shape[1]
        recv = np.empty((int(recv_counts.sum()), width))
        sc, rc = send_counts * width, recv_counts * width
        self.comm.Alltoallv([send, (sc, _offsets(sc)), self.MPI.DOUBLE],
                            [recv, (rc, _offsets(rc)), self.MPI.DOUBLE])
        self.migrated += int(recv_counts.sum())
        own = Particles.concat([own.take(stay), unpack(recv, own)])
        self.seconds["migrate"] += clock.perf_counter() - t0
        return own

    # --- the halo ------------------------------------------------------------------------------------
    def _no_peers(self):
        self.send_counts = np.zeros(self.size, dtype=np.int64)
        self.recv_counts = np.zeros(self.size, dtype=np.int64)
        self.send_off = np.zeros(self.size + 1, dtype=np.int64)
        self.recv_off = np.zeros(self.size + 1, dtype=np.int64)
        self.recv_shift = np.zeros(0)

    def select(self, x_owned, band):
        """Choose the owned rows each other strip needs, with their shifts; returns the halo size."""
        t0 = clock.perf_counter()
        xs = x_owned[:, 0]
        reach = band * (1.0 + BAND_MARGIN)
        shifts = (0.0,) if self.period is None else (0.0, self.period, -self.period)
        srcs, shift_of = [], []
        counts = np.zeros(self.size, dtype=np.int64)
        for d in range(self.size):
            left, right = self._strip(d)
            for s in shifts:
                if d == self.rank and s == 0.0:
                    continue
                xsh = xs + s if s != 0.0 else xs
                rows = np.flatnonzero((xsh >= left - reach) & (xsh < right + reach))
                srcs.append(rows)
                shift_of.append(np.full(rows.size, s))
                counts[d] += rows.size
        self.src = np.concatenate(srcs) if srcs else np.zeros(0, dtype=np.int64)
        send_shift = np.concatenate(shift_of) if shift_of else np.zeros(0)
        self.send_counts = counts
        self.recv_counts = np.empty_like(counts)
        self.comm.Alltoall(self.send_counts, self.recv_counts)
        self.send_off = _offsets(self.send_counts, total=True)
        self.recv_off = _offsets(self.recv_counts, total=True)
        self.send_peers = [d for d in range(self.size) if self.send_counts[d] and d != self.rank]
        self.recv_peers = [d for d in range(self.size) if self.recv_counts[d] and d != self.rank]
        self.recv_shift = self._exchange(send_shift.reshape(-1, 1))[:, 0].copy()
        self.seconds["select"] += clock.perf_counter() - t0
        return int(self.recv_off[-1])

    def _exchange(self, send):
        """Rows grouped by destination (send_off) -> rows grouped by source (recv_off)."""
        MPI = self.MPI
        recv = np.empty((int(self.recv_off[-1]), send.shape[1]))
        requests = []
        for d in self.recv_peers:
            requests.append(self.comm.Irecv([recv[self.recv_off[d]:self.recv_off[d + 1]], MPI.DOUBLE],
                                            source=d, tag=TAG))
        for d in self.send_peers:
            requests.append(self.comm.Isend([send[self.send_off[d]:self.send_off[d + 1]], MPI.DOUBLE],
                                            dest=d, tag=TAG))
        me = self.rank
        if self.send_counts[me]:  # own images (a strip that wraps onto itself)
            recv[self.recv_off[me]:self.recv_off[me + 1]] = send[self.send_off[me]:self.send_off[me + 1]]
        MPI.Request.Waitall(requests)
        return recv

    def refresh(self, arrays, n_own, names):
        """Write the halo rows (n_own onward) of each named array from their owners."""
        t0 = clock.perf_counter()
        cols = [arrays[name] for name in names]
        widths = [1 if a.ndim == 1 else a.shape[1] for a in cols]
        send = np.empty((self.src.size, sum(widths)))
        c = 0
        for a, w in zip(cols, widths):
            if a.ndim == 1:
                send[:, c] = a[self.src]
            else:
                send[:, c:c + w] = a[self.src]
            c += w
        recv = self._exchange(send)
        rows = slice(n_own, n_own + recv.shape[0])
        c = 0
        for name, a, w in zip(names, cols, widths):
            if a.ndim == 1:
                a[rows] = recv[:, c]
            else:
                a[rows] = recv[:, c:c + w]
            if name == "x":
                a[rows, 0] += self.recv_shift
            c += w
        self.seconds["refresh"] += clock.perf_counter() - t0

    # --- global reductions -------------------------------------------------------------------------
    def _reduce(self, value, op):
        t0 = clock.perf_counter()
        kind = type(value)
        buf = np.array([value], dtype=np.int64 if isinstance(value, (int, np.integer)) else np.float64)
        self.comm.Allreduce(self.MPI.IN_PLACE, buf, op=op)
        self.seconds["reduce"] += clock.perf_counter() - t0
        return kind(buf[0]) if kind in (int, float) else buf[0]

    def min(self, value):
        return self._reduce(value, self.MPI.MIN)

    def max(self, value):
        return self._reduce(value, self.MPI.MAX)

    def sum(self, value):
        return self._reduce(value, self.MPI.SUM)

    def agree(self, stop, error):
        """(stop, error) agreed by every rank: stop if any rank was asked to; the error of the
        lowest failing rank (an Unstable, rebuilt on every rank), or None."""
        t0 = clock.perf_counter()
        flags = np.array([int(bool(stop)), 0 if error is None else self.size - self.rank], dtype=np.int64)
        self.comm.Allreduce(self.MPI.IN_PLACE, flags, op=self.MPI.MAX)
        self.seconds["reduce"] += clock.perf_counter() - t0
        if flags[1]:
            failing = self.size - int(flags[1])
            from solver.checks import Unstable

            mine = None if error is None else (error.reason, error.step, error.time, error.particle_id,
                                                tuple(float(c) for c in error.position), error.density)
            error = Unstable(*self.comm.bcast(mine, root=failing))  # the failure path only
        return bool(flags[0]), error

    def gather(self, own):
        """Every rank's owned particles on rank 0 (None elsewhere); any order."""
        MPI = self.MPI
        send = pack(own)
        counts = np.zeros(self.size, dtype=np.int64)
        self.comm.Gather(np.array([send.shape[0]], dtype=np.int64), counts, root=0)
        if self.rank != 0:
            self.comm.Gatherv(send, None, root=0)
            return None
        recv = np.empty((int(counts.sum()), send.shape[1]))
        sizes = counts * send.shape[1]
        self.comm.Gatherv(send, [recv, (sizes, _offsets(sizes)), MPI.DOUBLE], root=0)
        return unpack(recv, own)

    def describe(self):
        """The decomposition for summary.json."""
        return {"ranks": self.size, "borders": self.borders(), "counts": [int(c) for c in self.counts],
                "initial_counts": [int(c) for c in self.initial_counts],
                "imbalance": self.imbalance(self.counts), "threshold": THRESHOLD,
                "rebuilds": self.rebuilds, "rebalances": self.rebalances,
                "migrated": self.comm.allreduce(self.migrated), "max_ranks": self.max_ranks}


def _offsets(counts, total=False):
    off = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return off if total else off[:-1]


# --- the run entry's guard and test hooks ---------------------------------------------------------
def guarded(fn, *args, **kwargs):
    """Call fn on this rank; an exception ends every rank (MPI_Abort) with this rank's message.

    ParameterError comes only from checks that every rank makes identically before any communication
    (parameters, the rank count), so it is raised on every rank and handed on to the CLI (exit 2,
    printed once); anything else is this rank's alone and must not leave the others waiting.
    """
    try:
        return fn(*args, **kwargs)
    except ParameterError:
        raise
    except BaseException as exc:  # noqa: BLE001 - every failure must end the run
        import traceback

        MPI = mpi()
        rank = MPI.COMM_WORLD.Get_rank()
        expected = isinstance(exc, (OSError, ValueError))  # as the CLI's exit 2
        code = 130 if isinstance(exc, KeyboardInterrupt) else 2 if expected else 1
        # The message first, then the details, then a moment for mpiexec to forward them: Abort
        # kills the launcher's proxies, and with them whatever output is still in their pipes.
        print(f"wcsph: error: rank {rank}: {exc}", file=sys.stderr, flush=True)
        if not isinstance(exc, (KeyboardInterrupt, OSError, ValueError)):
            traceback.print_exc(file=sys.stderr)
        sys.stderr.flush()
        clock.sleep(0.5)
        MPI.COMM_WORLD.Abort(code)
        raise


def install_test_failure(sim, rank):
    """WCSPH_TEST_FAIL_RANK / _STEP / _MODE: make this rank fail after a step (tests only)."""
    target = os.environ.get("WCSPH_TEST_FAIL_RANK")
    if target is None or int(target) != rank:
        return
    at = int(os.environ.get("WCSPH_TEST_FAIL_STEP", "3"))
    mode = os.environ.get("WCSPH_TEST_FAIL_MODE", "raise")
    inner = sim.integrator.step

    def step(dt_max):
        dt = inner(dt_max)
        if sim.step + 1 >= at:
            if mode == "kill":
                import signal

                os.kill(os.getpid(), signal.SIGKILL)
            elif mode == "unstable":
                sim.model.p.rho[:sim.model.n_own] = np.nan
            else:
                raise RuntimeError(f"test failure injected on rank {rank} after step {sim.step + 1}")
        return dt

    sim.integrator.step = step


# --- benchmark ------------------------------------------------------------------------------------
def _bench_worker(resolution, steps):
    """One benchmark run on this process's ranks; rank 0 prints one JSON line."""
    import json

    from solver.integrator import Midpoint
    from solver.params import resolve
    from solver.setup import build, resolve_auto
    from solver.simulation import Simulation

    rank, size = world_from_environment()
    params = resolve_auto("cavity", resolve("cavity", {"resolution": resolution, "max_steps": steps}))
    model, _ = build("cavity", params, Strips.world if size > 1 else None)
    sim = Simulation(model, Midpoint(model), params["t_end"], params["output_interval"], steps)
    halo = model.halo
    sim.warm_up()
    before = dict(getattr(halo, "seconds", {}))
    sim.run(lambda snap: None)
    after = getattr(halo, "seconds", {})
    spent = {k: after[k] - before.get(k, 0.0) for k in after}
    loop = sim.wall_seconds
    rebuilds = getattr(halo, "rebuilds", None)  # during the loop
    t0 = clock.perf_counter()
    model.rebuild()  # one forced rebuild (wrap, migrate, select, relist): its cost
    rebuild = clock.perf_counter() - t0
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
    """Cavity at ``resolution`` for ``steps`` steps on each rank count: speed-up and halo share."""
    import json
    import subprocess

    python = sys.executable
    mpiexec = os.path.join(os.path.dirname(python), "mpiexec")
    results = {}
    for n in ranks:
        cmd = [python, "-m", "solver.decomposition", "bench-worker", str(resolution), str(steps)]
        if n > 1:
            cmd = [mpiexec, "-n", str(n), *cmd]
        env = {k: v for k, v in os.environ.items() if not k.startswith("WCSPH_TEST")}
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout
        results[n] = json.loads([line for line in out.splitlines() if line.startswith("{")][-1])
    base = results[ranks[0]]["loop_seconds"]
    print(f"cavity resolution={resolution}, {results[ranks[0]]['particles']} particles, "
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


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "bench-worker":
        _bench_worker(int(sys.argv[2]), int(sys.argv[3]))
    else:
        mpi_bench(*(int(a) for a in sys.argv[1:3]))

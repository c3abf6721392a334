"""MPI strips along x: one strip per rank, halo exchange, migration and the run entry's guard.

The partition (which rank owns which x, the borders and their rebalancing, the migration plan) is
solver/parallel/partition.py, pure numpy; this module moves the rows. :class:`Strips` is the halo of
solver/numerics/halo.py for several ranks:

* ``migrate(owned)`` (at each neighbour rebuild): every rank's histogram of x over the bins (one
  Allreduce of a ranks x bins array) gives every rank the same loads and, above the threshold, the
  same new borders, and how many rows each rank sends to each; then the rows that crossed a border
  go to their new owner (Alltoallv of packed float64 rows). The first
  call, where every rank holds the whole case, only keeps this strip's rows.
* ``select(x_owned, band)``: for each destination strip d and each shift s (zero, and the periodic
  images' shifts ``halo.image_shifts(domain)``: along x, along y and at the corners), every owned
  row whose x + s lies within ``band`` of strip d along x (and within ``band`` of the period along a
  shifted y) is sent to d's rank, once per (destination, shift), except (this rank, zero shift): halo
  rows are unique per (id, shift). A strip that wraps onto itself (one rank along a periodic x, or
  any rank along a periodic y) sends those images to itself. The receiver adds the shift (a vector)
  to the owner's position along the periodic axes, exactly as PeriodicImages does, so a pair's
  distance and every sum are bitwise the same on any number of ranks.
  ``select(x, band, rows)`` sends the rows' values with the selection (sized by MPI_Probe): a
  rebuild is three rounds of messages (Allreduce, Alltoallv, this), not six.
* ``refresh(arrays, n_own, names)`` (between stages, the hot path): the same rows, values only,
  copied by compiled loops into a float64 buffer made once per selection and set of names, and
  exchanged with the peers only by that set's persistent requests (Startall, Waitall).
* ``min``/``max``/``sum`` (Allreduce of one value), ``agree`` (once per step: the stop request and the
  state check, so every rank stops at the same step with the failing rank's message) and ``gather``
  (the owned rows to rank 0 at output times).

mpi4py is imported lazily (solver/parallel/world.py: ``mpi``); importing this module does not start MPI.
:func:`guarded` is the run entry's wrapper: an exception on one rank prints ``wcsph: error: ...``
from that rank and aborts every rank (MPI_Abort), so a run never hangs.
"""
import atexit
import sys
import time as clock
import traceback
from functools import cached_property

import numpy as np

from solver.numerics.checks import Unstable
from solver.contract.errors import ParameterError
from solver.numerics.halo import ALL_FIELDS, gather_rows, image_rows, image_shifts, scatter_rows
from solver.parallel.packing import offsets, pack, unpack
from solver.parallel.partition import THRESHOLD, Partition
from solver.parallel.world import mpi, world_from_environment  # noqa: F401 - the run entries import them from here
from solver.contract.particles import Particles

BAND_MARGIN = 1e-6      # halo band widened by this fraction: a superset is harmless (lists filter)
TAG = 7


class Strips:
    """The halo of one rank among ``comm.size`` strips along x (see the module docstring).

    ``borders``: the first interior borders as fractions of the x extent (rounded to bins and
    clamped to the minimum width) instead of balanced ones; by default the class attribute
    ``initial_borders`` (None: balanced), which the tests' fault injection sets.
    """

    initial_borders = None

    def __init__(self, comm, domain, radius, borders=None):
        self.comm = comm
        self.size, self.rank = comm.Get_size(), comm.Get_rank()
        self.domain = domain
        self.dim = domain.dim
        self.part = Partition(domain, radius, self.size)  # ParameterError: too many ranks
        self.radius = self.part.radius
        self.max_ranks = self.part.max_ranks
        self.shifts = [(0.0,) * self.dim] + [tuple(s) for s in image_shifts(domain)]
        self.periodic_axes = [d for d in range(self.dim) if domain.periodic[d]]
        self.shift_axes = np.array(domain.periodic, dtype=np.bool_)
        self._plans = {}
        self._selected = None  # the ALL_FIELDS rows that came with the last selection
        atexit.register(self._free_plans)  # before mpi4py's MPI_Finalize (atexit runs LIFO)
        self.start_borders = self.initial_borders if borders is None else borders
        self.counts = np.zeros(self.size, dtype=np.int64)
        self.initial_counts = self.counts
        self.n_total = 0
        self.rebuilds = 0
        self.rebalances = 0
        self.migrated = 0
        self.seconds = {"refresh": 0.0, "select": 0.0, "migrate": 0.0, "reduce": 0.0}
        self.src = np.zeros(0, dtype=np.int64)
        self._no_peers()

    @cached_property
    def MPI(self):  # mpi4py's MPI module, on first use (the halo plan itself needs no MPI)
        return mpi()

    @classmethod
    def world(cls, domain, scheme):
        """The strips of MPI.COMM_WORLD for a model (a factory for solver.numerics.setup.build)."""
        return cls(mpi().COMM_WORLD, domain, scheme.radius)

    @property
    def cuts(self):
        return self.part.cuts

    def borders(self):
        """The interior borders in x (m)."""
        return self.part.borders()

    imbalance = staticmethod(Partition.imbalance)

    # --- migration -----------------------------------------------------------------------------------
    def migrate(self, own):
        """Send owned particles that crossed a border (or drop all but this strip's, the first time)."""
        t0 = clock.perf_counter()
        part = self.part
        if part.cuts is None:
            # First call: every rank holds the whole case, built from the same parameters.
            hist = part.histogram(own.x[:, 0])
            self.counts = self.initial_counts = part.start(hist, self.start_borders)
            self.n_total = len(own)
            own = own.take(np.flatnonzero(part.owner_of(own.x[:, 0]) == self.rank))
            self.seconds["migrate"] += clock.perf_counter() - t0
            return own
        self.rebuilds += 1
        # every rank's histogram, row by row (a size x bins sum): the global one for the
        # borders, and what each rank holds in this strip's bins, i.e. how many rows it will send
        # here, so no Alltoall of the counts is needed
        per_rank = np.zeros((self.size, part.nbins), dtype=np.int64)
        per_rank[self.rank] = part.histogram(own.x[:, 0])
        self.comm.Allreduce(self.MPI.IN_PLACE, per_rank, op=self.MPI.SUM)
        self.counts, moved = part.rebalance(per_rank.sum(axis=0))
        self.rebalances += int(moved)
        stay, leave, send_counts = part.plan(own.x[:, 0], self.rank)
        recv_counts = per_rank[:, part.owner(np.arange(part.nbins)) == self.rank].sum(axis=1)
        recv_counts[self.rank] = 0
        send = pack(own, leave)
        width = send.shape[1]
        recv = np.empty((int(recv_counts.sum()), width))
        sc, rc = send_counts * width, recv_counts * width
        self.comm.Alltoallv([send, (sc, offsets(sc)), self.MPI.DOUBLE],
                            [recv, (rc, offsets(rc)), self.MPI.DOUBLE])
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
        self.send_peers, self.recv_peers = [], []
        self.recv_shift = np.zeros((0, self.dim))

    def plan_halo(self, x_owned, band):
        """(src, shift, counts): the owned rows each strip needs, grouped by destination rank and,
        within one, by shift (in ``self.shifts`` order), with their shifts; no MPI."""
        reach = band * (1.0 + BAND_MARGIN)
        srcs, shift_of = [np.zeros(0, dtype=np.int64)], [np.zeros((0, self.dim))]
        counts = np.zeros(self.size, dtype=np.int64)
        for d in range(self.size):
            window = self.part.interval(d)
            for s in self.shifts:
                if d == self.rank and not any(s):
                    continue
                rows = image_rows(x_owned, self.domain, reach, s, x_window=window)
                srcs.append(rows)
                shift_of.append(np.tile(np.asarray(s, dtype=np.float64), (rows.size, 1)))
                counts[d] += rows.size
        return np.concatenate(srcs), np.concatenate(shift_of), counts

    def select(self, x_owned, band, rows=None):
        """Choose the owned rows each strip needs, with their shifts; returns the halo size.

        ``rows`` (the owned arrays by name, ALL_FIELDS): their values travel with the selection,
        in the same message per peer (its length found by MPI_Probe instead of an Alltoall of the
        counts), and the next ``refresh`` of ALL_FIELDS writes them without exchanging again:
        one round of messages for the rebuild's halo instead of three."""
        t0 = clock.perf_counter()
        self._free_plans()  # the buffers and requests of the last selection
        self.src, send_shift, self.send_counts = self.plan_halo(x_owned, band)
        self.send_off = offsets(self.send_counts, total=True)
        if rows is None:
            self.recv_counts = np.empty_like(self.send_counts)
            self.comm.Alltoall(self.send_counts, self.recv_counts)
            self._peers()
            self.recv_shift = self._exchange(np.ascontiguousarray(send_shift))
        else:
            self._selected = self._select_with(rows, send_shift)
        self.seconds["select"] += clock.perf_counter() - t0
        return int(self.recv_off[-1])

    def _peers(self):
        self.recv_off = offsets(self.recv_counts, total=True)
        self.send_peers = [d for d in range(self.size) if self.send_counts[d] and d != self.rank]
        self.recv_peers = [d for d in range(self.size) if self.recv_counts[d] and d != self.rank]

    def _select_with(self, rows, send_shift):
        """The selection's exchange with the rows' ALL_FIELDS values: one message to every other
        rank (empty ones too, so each knows whom to expect), sized on arrival by a probe; returns
        the received ALL_FIELDS columns (the shifts are kept in ``recv_shift``)."""
        MPI, me = self.MPI, self.rank
        cols = [rows[name] for name in ALL_FIELDS]
        width = sum(1 if a.ndim == 1 else a.shape[1] for a in cols)
        send = np.empty((self.src.size, width + self.dim))
        c = 0
        for a in cols:
            c = gather_rows(a, self.src, send, c)
        send[:, width:] = send_shift
        others = [d for d in range(self.size) if d != me]
        requests = [self.comm.Isend([send[self.send_off[d]:self.send_off[d + 1]], MPI.DOUBLE], dest=d, tag=TAG)
                    for d in others]
        self.recv_counts = np.zeros(self.size, dtype=np.int64)
        self.recv_counts[me] = self.send_counts[me]
        status = MPI.Status()
        for d in others:
            self.comm.Probe(source=d, tag=TAG, status=status)
            self.recv_counts[d] = status.Get_count(MPI.DOUBLE) // send.shape[1]
        self._peers()
        recv = np.empty((int(self.recv_off[-1]), send.shape[1]))
        for d in others:
            self.comm.Recv([recv[self.recv_off[d]:self.recv_off[d + 1]], MPI.DOUBLE], source=d, tag=TAG)
        if self.send_counts[me]:  # own images (a strip that wraps onto itself)
            recv[self.recv_off[me]:self.recv_off[me + 1]] = send[self.send_off[me]:self.send_off[me + 1]]
        if requests:
            MPI.Request.Waitall(requests)
        self.recv_shift = np.ascontiguousarray(recv[:, width:])
        return recv

    def _exchange(self, send):
        """Rows grouped by destination (send_off) -> rows grouped by source (recv_off)."""
        recv = np.empty((int(self.recv_off[-1]), send.shape[1]))
        requests = []
        for d in self.recv_peers:
            requests.append(self.comm.Irecv([recv[self.recv_off[d]:self.recv_off[d + 1]], self.MPI.DOUBLE],
                                            source=d, tag=TAG))
        for d in self.send_peers:
            requests.append(self.comm.Isend([send[self.send_off[d]:self.send_off[d + 1]], self.MPI.DOUBLE],
                                            dest=d, tag=TAG))
        me = self.rank
        if self.send_counts[me]:  # own images (a strip that wraps onto itself)
            recv[self.recv_off[me]:self.recv_off[me + 1]] = send[self.send_off[me]:self.send_off[me + 1]]
        if requests:  # none on one rank: no MPI call at all
            self.MPI.Request.Waitall(requests)
        return recv

    def refresh(self, arrays, n_own, names):
        """Write the halo rows (n_own onward) of each named array from their owners: the rows
        gathered into one pre-allocated buffer per set of names (compiled copies), exchanged by
        the persistent requests of that set (one Startall and one Waitall: all peers at once)."""
        t0 = clock.perf_counter()
        cols = [arrays[name] for name in names]
        if self._selected is not None and tuple(names) == ALL_FIELDS:  # came with the selection
            recv, self._selected = self._selected, None
            self._scatter(recv, names, cols, n_own)
            self.seconds["refresh"] += clock.perf_counter() - t0
            return
        send, recv, requests = self._buffers(names, cols)
        c = 0
        for a in cols:
            c = gather_rows(a, self.src, send, c)
        me = self.rank
        if requests:
            self.MPI.Prequest.Startall(requests)
        if self.send_counts[me]:  # own images (a strip that wraps onto itself)
            recv[self.recv_off[me]:self.recv_off[me + 1]] = send[self.send_off[me]:self.send_off[me + 1]]
        if requests:  # none on one rank: no MPI call at all
            self.MPI.Request.Waitall(requests)
        self._scatter(recv, names, cols, n_own)
        self.seconds["refresh"] += clock.perf_counter() - t0

    def _scatter(self, recv, names, cols, n_own):
        c = 0
        for name, a in zip(names, cols):
            # x: the owner's position + shift, as PeriodicImages computes it
            shifted = name == "x" and self.periodic_axes
            c = scatter_rows(recv, c, a, n_own, self.recv_shift if shifted else None, self.shift_axes)

    def _buffers(self, names, cols):
        """(send, recv, requests) of a set of names, made once per halo selection."""
        plan = self._plans.get(names)
        if plan is None:
            width = sum(1 if a.ndim == 1 else a.shape[1] for a in cols)
            send = np.empty((self.src.size, width))
            recv = np.empty((int(self.recv_off[-1]), width))
            requests = [self.comm.Recv_init([recv[self.recv_off[d]:self.recv_off[d + 1]], self.MPI.DOUBLE],
                                            source=d, tag=TAG) for d in self.recv_peers]
            requests += [self.comm.Send_init([send[self.send_off[d]:self.send_off[d + 1]], self.MPI.DOUBLE],
                                             dest=d, tag=TAG) for d in self.send_peers]
            plan = self._plans[names] = (send, recv, requests)
        return plan

    def _free_plans(self):
        for _, _, requests in getattr(self, "_plans", {}).values():
            for r in requests:
                r.Free()
        self._plans = {}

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

    def agree(self, stop, error, displacement=0.0, least=None):
        """(stop, error, displacement, least) agreed by every rank, in one reduction: stop if any
        rank was asked to; the error of the lowest failing rank (an Unstable, rebuilt on every
        rank), or None; the largest displacement since the lists were built (the next step's
        rebuild test); the least of ``least`` (None on every rank: none), reduced as the greatest
        of its negation (exact)."""
        t0 = clock.perf_counter()
        flags = np.array([float(bool(stop)), 0.0 if error is None else float(self.size - self.rank),
                          float(displacement), -np.inf if least is None else -float(least)])
        self.comm.Allreduce(self.MPI.IN_PLACE, flags, op=self.MPI.MAX)
        self.seconds["reduce"] += clock.perf_counter() - t0
        if flags[1]:
            failing = self.size - int(flags[1])
            mine = None if error is None else (error.reason, error.step, error.time, error.particle_id,
                                                tuple(float(c) for c in error.position), error.density)
            error = Unstable(*self.comm.bcast(mine, root=failing))  # the failure path only
        return bool(flags[0]), error, float(flags[2]), None if least is None else -float(flags[3])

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
        self.comm.Gatherv(send, [recv, (sizes, offsets(sizes)), MPI.DOUBLE], root=0)
        return unpack(recv, own)

    def describe(self):
        """The decomposition for summary.json."""
        return {"ranks": self.size, "borders": self.borders(), "counts": [int(c) for c in self.counts],
                "initial_counts": [int(c) for c in self.initial_counts],
                "imbalance": self.imbalance(self.counts), "threshold": THRESHOLD,
                "rebuilds": self.rebuilds, "rebalances": self.rebalances,
                "migrated": self.comm.allreduce(self.migrated), "max_ranks": self.max_ranks}


# --- the run entry's guard ---------------------------------------------------------------------------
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

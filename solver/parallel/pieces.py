"""A snapshot's rows in bounded pieces, in id order, on rank 0: the output's gather without a gather.

The writer (rank 0) must see the rows sorted by id, but no rank may hold every row. So the id range
[0, max id] is cut into consecutive ranges of ``piece_rows`` ids (``PIECE_ROWS``, 65,536 by default;
``WCSPH_PIECE_ROWS`` overrides it), and for each range in turn every rank sends its owned rows in
that range to rank 0 (one Gatherv of packed float64 rows), which merges them by id and hands the
piece to the consumer (a file writer, an interpolation sum). Rank 0 then holds its own share plus
one piece of at most ``piece_rows`` rows: its memory stays within a few pieces of any other rank's.

Why pieces of ids and not of ranks (each rank's rows in turn): a piece of ids is a slice of every
dataset of the snapshot file, written once in order; and it is the same piece on any rank count,
so anything computed piece by piece in id order (the Shepard sums of solver/io/snapshots.py) is
bitwise the same on 1, 2 or 3 ranks and when recomputed from the files.

Protocol (collective): rank 0 calls ``each(names, fn)`` as often as it needs, then ``close()``; every
other rank calls ``serve()``, which answers each ``each`` until the ``close``. An exception in
``fn`` (a full disk) does not leave the other ranks waiting: the remaining pieces are still
received (and dropped) before it is raised.
"""
import os

import numpy as np

from solver.parallel.world import mpi

PIECE_ROWS = int(os.environ.get("WCSPH_PIECE_ROWS", "65536"))


class Rows:
    """Named columns of one rank's rows (views, not copies) and their order by id."""

    def __init__(self, columns, ids):
        self.columns = columns
        self.order = np.argsort(ids, kind="stable")
        self.ids = np.asarray(ids)[self.order]

    def __len__(self):
        return len(self.ids)

    def end(self):
        """One past the largest id (0 without rows)."""
        return int(self.ids[-1]) + 1 if len(self.ids) else 0

    def span(self, lo, hi):
        """The rows (indices into the columns) with lo <= id < hi, in id order."""
        a, b = np.searchsorted(self.ids, [lo, hi])
        return self.order[a:b]

    def take(self, names, rows):
        return {name: self.columns[name][rows] for name in names}


def _width(a):
    return 1 if a.ndim == 1 else int(np.prod(a.shape[1:]))


class PieceStream:
    """Pieces of the rows of every rank, merged in id order on rank 0 (see the module docstring).

    ``comm`` None: one process, whose rows are every row. ``largest_received`` is the largest number
    of other ranks' rows that rank 0 held at once (for the test of the bound)."""

    def __init__(self, rows, comm=None, piece_rows=None):
        self.rows, self.comm = rows, comm
        self.piece_rows = int(piece_rows or PIECE_ROWS)
        if self.piece_rows < 1:
            raise ValueError(f"piece_rows must be at least 1, not {self.piece_rows}")
        end = rows.end()
        if comm is not None:
            end = comm.allreduce(end, op=mpi().MAX)
        self.pieces = -(-end // self.piece_rows)
        self.rank = 0 if comm is None else comm.Get_rank()
        self.largest_received = 0
        self.closed = False

    # -- rank 0 ---------------------------------------------------------------------------------
    def each(self, names, fn):
        """fn(piece) for each piece in id order (rank 0 only); ``piece``: name -> array, with 'id'."""
        names = tuple(dict.fromkeys(("id", *names)))
        if self.comm is not None:
            self.comm.bcast(names, root=0)
        error = None
        for k in range(self.pieces):
            piece = self._piece(names, k)
            if error is None:
                try:
                    fn(piece)
                except BaseException as exc:  # noqa: BLE001 - the other ranks still send theirs
                    error = exc
        if error is not None:
            raise error

    def close(self):
        """End the other ranks' ``serve`` (rank 0; idempotent)."""
        if not self.closed and self.comm is not None:
            self.comm.bcast(None, root=0)
        self.closed = True

    def _piece(self, names, k):
        mine = self.rows.span(k * self.piece_rows, (k + 1) * self.piece_rows)
        if self.comm is None:
            return self.rows.take(names, mine)
        send = self._pack(names, mine)
        counts = np.asarray(self.comm.gather(len(mine), root=0), dtype=np.int64)
        width = send.shape[1]
        recv = np.empty((int(counts.sum()), width))
        sizes = counts * width
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.comm.Gatherv(send, [recv, (sizes, offsets), mpi().DOUBLE], root=0)
        self.largest_received = max(self.largest_received, int(counts.sum() - len(mine)))
        del send
        piece = self._unpack(names, recv)
        order = np.argsort(piece["id"], kind="stable")
        return {name: a[order] for name, a in piece.items()}

    # -- the other ranks ------------------------------------------------------------------------
    def serve(self):
        """Send this rank's rows of every piece that rank 0 asks for, until it closes."""
        while True:
            names = self.comm.bcast(None, root=0)
            if names is None:
                self.closed = True
                return
            for k in range(self.pieces):
                mine = self.rows.span(k * self.piece_rows, (k + 1) * self.piece_rows)
                self.comm.gather(len(mine), root=0)
                self.comm.Gatherv(self._pack(names, mine), None, root=0)

    # -- packing (ids and kinds are exact in float64) -------------------------------------------
    def _pack(self, names, rows):
        cols = [self.rows.columns[name] for name in names]
        buf = np.empty((len(rows), sum(_width(a) for a in cols)))
        c = 0
        for a in cols:
            w = _width(a)
            buf[:, c:c + w] = a[rows].reshape(len(rows), w)
            c += w
        return buf

    def _unpack(self, names, buf):
        out, c = {}, 0
        for name in names:
            a = self.rows.columns[name]
            w = _width(a)
            block = buf[:, c] if a.ndim == 1 else buf[:, c:c + w].reshape(len(buf), *a.shape[1:])
            out[name] = np.array(block, dtype=a.dtype, order="C")
            c += w
        return out

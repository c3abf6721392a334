"""Cell lists and Verlet neighbour lists, in a fixed global order.

Particles are binned into square cells of side >= the largest interaction radius on a grid whose origin
and size are global (the same on every rank), so each neighbour is in one of the 3^d cells around a
particle. A particle's neighbours are listed cell by cell in a fixed order (dy, then dx, from -1 to
+1) and, within a cell, by global particle id. A sum over that list therefore runs in an order that
does not depend on how particles are stored or distributed over ranks, which is what makes results
bitwise identical on any number of ranks. Building the lists costs O(N).

The list includes a skin: it holds every pair closer than radius + skin at build time, and stays valid
until some particle has moved by skin/2. Pairs beyond the kernel support contribute exactly zero.
"""
from typing import NamedTuple

import numpy as np
from numba import njit


class Cells(NamedTuple):
    """Rows sorted into the cells of a :class:`Grid`, as the compiled scans read them."""

    origin: np.ndarray  # the grid's lower corner (2,)
    cell: float         # the cell side
    ncx: int            # cells along x
    ncy: int            # cells along y
    order: np.ndarray   # the rows by (cell, id)
    start: np.ndarray   # the rows of cell c are order[start[c]:start[c + 1]] (CSR)


@njit(cache=True)
def cell_of(x, n, origin, cell, ncx, ncy, out_cx, out_cy):
    """Integer cell coordinates of the first n rows of x, clamped into the grid."""
    for i in range(n):
        cx = int(np.floor((x[i, 0] - origin[0]) / cell))
        cy = int(np.floor((x[i, 1] - origin[1]) / cell))
        out_cx[i] = min(max(cx, 0), ncx - 1)
        out_cy[i] = min(max(cy, 0), ncy - 1)


@njit(cache=True)
def sort_into_cells(cx, cy, ids, ncx, ncy):
    """Order of rows by (cell, id) and the start of each cell in it (CSR, length ncx*ncy + 1).

    Counting sort by cell, then insertion sort by id inside each cell (cells hold a handful of
    particles, so this is linear in practice).
    """
    n = cx.shape[0]
    ncell = ncx * ncy
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        start[cy[i] * ncx + cx[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cy[i] * ncx + cx[i]
        order[fill[c]] = i
        fill[c] += 1
    for c in range(ncell):
        for a in range(start[c] + 1, start[c + 1]):
            row = order[a]
            key = ids[row]
            b = a - 1
            while b >= start[c] and ids[order[b]] > key:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = row
    return order, start


@njit(cache=True, inline="always")
def _room(nbr, k, more):
    """``nbr`` with room for ``more`` entries after its first ``k`` (grown by doubling)."""
    if k + more <= nbr.shape[0]:
        return nbr
    grown = np.empty(2 * nbr.shape[0] + more, dtype=nbr.dtype)
    grown[:k] = nbr[:k]
    return grown


@njit(cache=True, inline="always")
def rows_around(cells, cy):
    """The grid rows next to grid row ``cy`` (cy - 1 .. cy + 1, clipped): range(*rows_around(...)).

    With ``row_span`` this is the 3 x 3 scan around a cell (cells dy, then dx, from -1 to +1):
    ``for yy in range(*rows_around(cells, cy))`` and ``lo, hi = row_span(cells, cx, yy)``. Bounds
    of a range rather than a test per row: a test and ``continue`` cost the full lists 4 %."""
    return max(cy - 1, 0), min(cy + 2, cells.ncy)


@njit(cache=True, inline="always")
def row_span(cells, cx, yy):
    """[lo, hi) in the cell order of the rows in cells cx - 1 .. cx + 1 (clipped) of grid row
    ``yy``: a grid row's cells are consecutive in the order. Needs -1 <= cx <= ncx."""
    row = yy * cells.ncx
    return cells.start[row + max(cx - 1, 0)], cells.start[row + min(cx + 1, cells.ncx - 1) + 1]


@njit(cache=True, inline="always")
def neighbourhood_room(cells):
    """Buffers (rows, distances) that hold any 3 x 3 neighbourhood of ``cells`` (for ``within``)."""
    most = 0
    for c in range(cells.start.shape[0] - 1):
        most = max(most, cells.start[c + 1] - cells.start[c])
    return np.empty(9 * most, dtype=np.int64), np.empty(9 * most)


@njit(cache=True, inline="always")
def within(cells, y, px, py, reach, rows, dist):
    """How many rows of ``y`` (sorted into ``cells``) lie closer than ``reach`` to (px, py), in
    the 3 x 3 scan's order: their rows and distances are rows[:count] and dist[:count] (buffers
    from ``neighbourhood_room``). A point off the grid has no cells, so none."""
    cx = int(np.floor((px - cells.origin[0]) / cells.cell))
    cy = int(np.floor((py - cells.origin[1]) / cells.cell))
    count = 0
    if cx < -1 or cx > cells.ncx:
        return count
    for yy in range(*rows_around(cells, cy)):
        lo, hi = row_span(cells, cx, yy)
        for a in range(lo, hi):
            j = cells.order[a]
            dx = px - y[j, 0]
            dy = py - y[j, 1]
            r = (dx * dx + dy * dy) ** 0.5
            if r >= reach:
                continue
            rows[count] = j
            dist[count] = r
            count += 1
    return count


@njit(cache=True, inline="always")
def _take_close(nbr, k, x, kind, order, lo, hi, me, n_own, r2max):
    """Write to nbr[k:] (room for hi - lo more) the rows order[lo:hi] closer than sqrt(r2max) to
    row ``me`` = (x, y, is a halo row, is a wall row) that make a pair with at least one owned row
    (< n_own) and at least one fluid row (kind 0); returns the new k."""
    xi, yi, halo_i, wall_i = me
    for b in range(lo, hi):
        j = order[b]
        if (halo_i and j >= n_own) or (wall_i and kind[j] != 0):
            continue
        dx = xi - x[j, 0]
        dy = yi - x[j, 1]
        if dx * dx + dy * dy < r2max:
            nbr[k] = j
            k += 1
    return k


@njit(cache=True)
def build_lists(x, kind, cells, cx, cy, n_own, radius, need):
    """CSR neighbour lists of rows 0..n_own-1 among all rows, in the global order (cells dy, then
    dx, from -1 to +1; within a cell by id): a fluid row lists every row (itself included), a wall
    row its fluid rows only (what the wall passes read: a wall's own neighbours are mostly walls,
    and listing them cost as much as the half lists).

    Only rows with ``need[i]`` get a list (the others an empty one): the pair loops run on half
    lists, and full lists serve only the wall passes (and summation density). One sweep; the buffer
    grows before a row of cells rather than per pair.
    """
    r2max = radius * radius
    counts = np.zeros(n_own + 1, dtype=np.int64)
    nbr = np.empty(64, dtype=np.int32)
    k = 0
    for i in range(n_own):
        if need[i]:
            me = (x[i, 0], x[i, 1], False, kind[i] != 0)
            for yy in range(*rows_around(cells, cy[i])):
                lo, hi = row_span(cells, cx[i], yy)
                nbr = _room(nbr, k, hi - lo)
                k = _take_close(nbr, k, x, kind, cells.order, lo, hi, me, n_own, r2max)
        counts[i + 1] = k
    return counts, nbr[:k].copy()


@njit(cache=True)
def build_half_lists(x, kind, cells, cx, cy, n_own, radius):
    """Half lists for pair loops that visit each pair once (Newton's third law).

    Rows are visited in the global order ``cells.order`` (cell, then id); row order[a] lists the
    rows that come after it in that order, are closer than ``radius``, and make a pair with at
    least one owned row (rows < n_own) and at least one fluid row (kind 0: wall-wall pairs add
    nothing to any equation). A sum over pairs in this order adds each particle's contributions
    in a sequence fixed by the global order alone, so it too is the same on any number of ranks.
    Returns (hstart, hnbr): the pairs of the a-th visited row are hnbr[hstart[a]:hstart[a + 1]].

    Rows after position a lie in a's own cell after it, or in cells of a larger index: the next
    cell of the same row (dx = +1) and the three cells of the row above (dy = +1, dx = -1, 0, +1),
    which are contiguous in the order; the cells before it hold rows that come earlier. So only
    those three segments of the order are scanned, in that order (the order of a full 3 x 3 scan
    with the earlier rows left out, so the lists are the same), in one sweep whose buffer grows
    before a segment rather than per pair (7x faster than a two-sweep count-then-fill scan of all
    nine cells: 0.95 against 6.8 ms for the cavity at resolution 100).
    """
    n = x.shape[0]
    order, start = cells.order, cells.start
    r2max = radius * radius
    hstart = np.zeros(n + 1, dtype=np.int64)
    nbr = np.empty(max(64, 16 * n), dtype=np.int32)
    k = 0
    for a in range(n):
        i = order[a]
        me = (x[i, 0], x[i, 1], i >= n_own, kind[i] != 0)
        xx, yy = cx[i], cy[i]
        c = yy * cells.ncx + xx
        for seg in range(3):
            if seg == 0:
                lo, hi = a + 1, start[c + 1]
            elif seg == 1:
                if xx + 1 >= cells.ncx:
                    continue
                lo, hi = start[c + 1], start[c + 2]
            else:
                if yy + 1 >= cells.ncy:
                    continue
                lo, hi = row_span(cells, xx, yy + 1)
            nbr = _room(nbr, k, hi - lo)
            k = _take_close(nbr, k, x, kind, order, lo, hi, me, n_own, r2max)
        hstart[a + 1] = k
    return hstart, nbr[:k].copy()


class Grid:
    """The global cell grid: origin, cell side and shape. Plain data, the same on every rank."""

    def __init__(self, lower, upper, cell):
        self.origin = np.asarray(lower, dtype=np.float64)
        self.cell = float(cell)
        span = np.asarray(upper, dtype=np.float64) - self.origin
        self.shape = tuple(int(np.ceil(s / cell)) + 1 for s in span)

    def sort(self, x, ids=None):
        """(cells, cx, cy): the rows of x (N, 2) sorted into the grid by (cell, id), ids 0..N-1 by
        default, and each row's cell coordinates (clamped into the grid)."""
        n = x.shape[0]
        ids = np.arange(n, dtype=np.int64) if ids is None else ids
        cx = np.empty(n, dtype=np.int64)
        cy = np.empty(n, dtype=np.int64)
        ncx, ncy = self.shape
        cell_of(x, n, self.origin, self.cell, ncx, ncy, cx, cy)
        order, start = sort_into_cells(cx, cy, ids, ncx, ncy)
        return Cells(self.origin, self.cell, ncx, ncy, order, start), cx, cy

    def lists(self, x, ids, kind, n_own, radius, full_for_fluid=False):
        """Neighbour lists of the first n_own rows of x (all rows are candidates):
        (start, nbr) full lists of the walls (and of the fluid too with ``full_for_fluid``), and
        (order, hstart, hnbr) half lists (``build_half_lists``)."""
        cells, cx, cy = self.sort(x, ids)
        need = (kind[:n_own] != 0) | full_for_fluid
        full = build_lists(x, kind, cells, cx, cy, n_own, radius, need)
        half = build_half_lists(x, kind, cells, cx, cy, n_own, radius)
        return full, (cells.order, *half)

    def cell_order(self, x, ids):
        """Rows sorted by (cell, id): a storage order with good memory locality."""
        return self.sort(x, ids)[0].order


@njit(cache=True)
def max_displacement(x, x_built, n):
    """Largest distance any of the first n rows moved since the lists were built."""
    d2 = 0.0
    for i in range(n):
        dx = x[i, 0] - x_built[i, 0]
        dy = x[i, 1] - x_built[i, 1]
        if dx * dx + dy * dy > d2:
            d2 = dx * dx + dy * dy
    return d2 ** 0.5

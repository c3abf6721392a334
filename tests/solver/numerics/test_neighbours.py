"""Cell lists and Verlet lists (solver/numerics/neighbours.py), checked against a brute-force O(N^2) search.

What the lists promise (module and function docstrings):
  * full lists (``build_lists``): for every owned row i with ``need[i]``, every row j (owned or
    halo, self included) with |x_i - x_j| < radius, a wall row's fluid rows only; rows without
    ``need`` get an empty list;
  * half lists (``build_half_lists``): every pair closer than radius exactly once, and only pairs
    with at least one owned row (< n_own) and at least one fluid row (kind 0);
  * the global order: a row's neighbours come cell by cell (dy, then dx, from -1 to +1) and by
    global id within a cell; the half lists visit rows by (cell, id). So the lists, read as ids,
    do not depend on how the rows are stored.
Distances in the brute force are computed with the same formula (dx*dx + dy*dy < r^2) as the
lists, so the comparison is exact: random positions make ties at r = radius improbable, and a
list that drops or adds a single pair fails.
"""
from collections import Counter

import numpy as np
import pytest

from solver.numerics.neighbours import Grid, cell_of, max_displacement, neighbourhood_room, sort_into_cells, within

FLUID, WALL = 0, 1


# --- brute force -------------------------------------------------------------------------------
def d2_matrix(x):
    dx = x[:, None, 0] - x[None, :, 0]
    dy = x[:, None, 1] - x[None, :, 1]
    return dx * dx + dy * dy


def cells(grid, x):
    """Cell coordinates as the grid defines them (floor of (x - origin)/cell, clamped)."""
    c = np.floor((x - grid.origin) / grid.cell).astype(np.int64)
    return np.clip(c[:, 0], 0, grid.shape[0] - 1), np.clip(c[:, 1], 0, grid.shape[1] - 1)


def list_key(grid, x, ids, i, j):
    """Sort key of neighbour j in row i's list: (cell dy, cell dx, id)."""
    cx, cy = cells(grid, x)
    return (cy[j] - cy[i], cx[j] - cx[i], ids[j])


def brute_full(grid, x, ids, kind, n_own, radius, need):
    """Row i's full list (rows, in the promised global order) for every owned row."""
    d2 = d2_matrix(x)
    out = []
    for i in range(n_own):
        if not need[i]:
            out.append([])
            continue
        js = [j for j in range(len(x)) if d2[i, j] < radius * radius
              and (kind[i] == FLUID or kind[j] == FLUID)]
        out.append(sorted(js, key=lambda j: list_key(grid, x, ids, i, j)))
    return out


def eligible(i, j, kind, n_own):
    return (i < n_own or j < n_own) and (kind[i] == FLUID or kind[j] == FLUID)


def brute_pairs(x, kind, n_own, radius):
    """Unordered pairs {i, j}, i != j, closer than radius, with an owned and a fluid member."""
    d2 = d2_matrix(x)
    n = len(x)
    return {frozenset((i, j)) for i in range(n) for j in range(i + 1, n)
            if d2[i, j] < radius * radius and eligible(i, j, kind, n_own)}


def unpack_full(full, n_own):
    start, nbr = full
    return [list(nbr[start[i]:start[i + 1]]) for i in range(n_own)]


def unpack_half(half):
    """[(row, [partners...]) for each visited row, in visiting order]."""
    order, hstart, hnbr = half
    return [(int(order[a]), list(hnbr[hstart[a]:hstart[a + 1]])) for a in range(len(order))]


# --- particle sets -------------------------------------------------------------------------------
def random_set(seed, n=260, n_own=180, wall_fraction=0.3, box=1.0):
    """Random positions in a box, kinds random, distinct random ids; rows >= n_own are halo rows."""
    rng = np.random.RandomState(seed)
    x = rng.uniform(0.0, box, (n, 2))
    kind = np.where(rng.uniform(size=n) < wall_fraction, WALL, FLUID).astype(np.int8)
    ids = rng.choice(10 * n, n, replace=False).astype(np.int64)
    return x, ids, kind, n_own


def grid_for(x, radius, cell_factor=1.0):
    """The grid the model builds: the box padded by the radius, cells of side >= radius."""
    return Grid(x.min(axis=0) - radius, x.max(axis=0) + radius, cell_factor * radius)


def with_images(x, ids, kind, period, band):
    """Owned rows plus periodic images, as halo.PeriodicImages builds them along x, and along y
    (and the corners) too when ``period[1]`` is given: image = owner's x + shift, same id."""
    lx, ly = period
    src, shifts = [], []
    for sx in (-1, 0, 1):
        for sy in ((-1, 0, 1) if ly is not None else (0,)):
            if sx == 0 and sy == 0:
                continue
            keep = np.ones(len(x), dtype=bool)
            if sx == 1:
                keep &= x[:, 0] < band
            if sx == -1:
                keep &= x[:, 0] >= lx - band
            if sy == 1:
                keep &= x[:, 1] < band
            if sy == -1:
                keep &= x[:, 1] >= ly - band
            rows = np.flatnonzero(keep)
            src.append(rows)
            shifts.append(np.tile([sx * lx, sy * (ly or 0.0)], (rows.size, 1)))
    src = np.concatenate(src)
    shift = np.concatenate(shifts)
    xi = x[src] + shift
    return (np.concatenate([x, xi]), np.concatenate([ids, ids[src]]),
            np.concatenate([kind, kind[src]]), src, shift)


# --- tests -------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cell_factor", [1.0, 1.7])
@pytest.mark.parametrize("full_for_fluid", [False, True])
def test_full_lists_match_brute_force_in_global_order(seed, cell_factor, full_for_fluid):
    """Each owned row with ``need`` (walls; fluid too with full_for_fluid) lists exactly the rows
    closer than the radius, itself and halo rows included (a wall: the fluid ones only), in the
    order (cell dy, cell dx, id);
    every other owned row has an empty list. Cells larger than the radius must not add pairs."""
    radius = 0.09
    x, ids, kind, n_own = random_set(seed)
    grid = grid_for(x, radius, cell_factor)
    full, _ = grid.lists(x, ids, kind, n_own, radius, full_for_fluid)
    need = (kind[:n_own] != FLUID) | full_for_fluid
    got = unpack_full(full, n_own)
    want = brute_full(grid, x, ids, kind, n_own, radius, need)
    assert got == want
    assert full[0].shape == (n_own + 1,)
    assert sum(len(g) for g in got) > 3 * need.sum()  # the set is dense enough to mean something


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cell_factor", [1.0, 1.7])
def test_half_lists_hold_each_eligible_pair_exactly_once(seed, cell_factor):
    """Half lists: every pair closer than the radius with at least one owned row and at least one
    fluid row appears exactly once; no other pair appears (no self pairs, no halo-halo or
    wall-wall pairs). Every row, halo rows included, is visited once."""
    radius = 0.09
    x, ids, kind, n_own = random_set(seed)
    grid = grid_for(x, radius, cell_factor)
    _, half = grid.lists(x, ids, kind, n_own, radius)
    order = half[0]
    assert sorted(order) == list(range(len(x)))
    pairs = Counter(frozenset((i, int(j))) for i, js in unpack_half(half) for j in js)
    assert all(len(p) == 2 for p in pairs)  # no self pair
    assert max(pairs.values()) == 1  # no pair twice
    want = brute_pairs(x, kind, n_own, radius)
    assert set(pairs) == want
    # the excluded kinds of pair do occur in this set, so the exclusions are being exercised
    d2 = d2_matrix(x)
    close = d2 < radius * radius
    halo_halo = close[n_own:, n_own:].sum() - (len(x) - n_own)
    walls = np.flatnonzero(kind == WALL)
    wall_wall = close[np.ix_(walls, walls)].sum() - walls.size
    assert halo_halo > 0 and wall_wall > 0


def test_rows_outside_the_grid_keep_all_their_pairs():
    """Rows outside the grid are clamped into its edge cells. Clamping never moves two rows more
    than one cell apart if they were at most one apart, so rows that left the grid (a particle
    escaping the box) still find every neighbour: full and half lists equal the brute force."""
    radius = 0.09
    x, ids, kind, n_own = random_set(7)
    grid = Grid((0.3, 0.25), (0.7, 0.6), radius)  # covers the middle of the cloud only
    full, half = grid.lists(x, ids, kind, n_own, radius, True)
    cx, cy = cells(grid, x)
    assert np.mean((cx == 0) | (cx == grid.shape[0] - 1) | (cy == 0) | (cy == grid.shape[1] - 1)) > 0.5
    want = brute_full(grid, x, ids, kind, n_own, radius, np.ones(n_own, dtype=bool))
    assert unpack_full(full, n_own) == want  # in the global order of the clamped cells
    pairs = Counter(frozenset((i, int(j))) for i, js in unpack_half(half) for j in js)
    assert set(pairs) == brute_pairs(x, kind, n_own, radius) and max(pairs.values()) == 1


@pytest.mark.parametrize("seed", [0, 3])
def test_half_lists_follow_global_order(seed):
    """Rows are visited by (cell index cy*ncx + cx, id), and a visited row's partners are rows
    later in that order, listed by (cell dy, cell dx, id)."""
    radius = 0.09
    x, ids, kind, n_own = random_set(seed)
    grid = grid_for(x, radius)
    _, half = grid.lists(x, ids, kind, n_own, radius)
    cx, cy = cells(grid, x)
    cell = cy * grid.shape[0] + cx
    want_order = sorted(range(len(x)), key=lambda i: (cell[i], ids[i]))
    assert list(half[0]) == want_order
    pos = {row: a for a, row in enumerate(want_order)}
    d2 = d2_matrix(x)
    for i, js in unpack_half(half):
        want = [j for j in range(len(x)) if pos[j] > pos[i] and d2[i, j] < radius * radius
                and eligible(i, j, kind, n_own)]
        assert js == sorted(want, key=lambda j: list_key(grid, x, ids, i, j))


@pytest.mark.parametrize("seed", [0, 1])
def test_lists_read_as_ids_do_not_depend_on_storage_order(seed):
    """Permute the owned rows and, separately, the halo rows: every owned particle's full list and
    the half lists (visiting order and partners), read as global ids, are identical."""
    radius = 0.09
    x, ids, kind, n_own = random_set(seed)
    grid = grid_for(x, radius)
    rng = np.random.RandomState(100 + seed)
    perm = np.concatenate([rng.permutation(n_own), n_own + rng.permutation(len(x) - n_own)])
    assert not np.array_equal(perm, np.arange(len(x)))

    def as_ids(x, ids, kind):
        full, half = grid.lists(x, ids, kind, n_own, radius, True)
        fl = {int(ids[i]): [int(ids[j]) for j in js] for i, js in enumerate(unpack_full(full, n_own))}
        hl = [(int(ids[i]), [int(ids[j]) for j in js]) for i, js in unpack_half(half)]
        return fl, hl

    assert as_ids(x, ids, kind) == as_ids(x[perm], ids[perm], kind[perm])


def periodic_truth(x, ids, period, radius):
    """For each owned row i: the Counter of (id_j, sx, sy) with |x_i - (x_j + s L)| < radius over
    all owned j and image shifts s in {-1, 0, 1}^2 (self included, with s = 0)."""
    lx, ly = period
    out = []
    for i in range(len(x)):
        c = Counter()
        for sx in (-1, 0, 1):
            for sy in ((-1, 0, 1) if ly is not None else (0,)):
                xj = x + np.array([sx * lx, sy * (ly or 0.0)])  # as the images are built
                dx = x[i, 0] - xj[:, 0]
                dy = x[i, 1] - xj[:, 1]
                for j in np.flatnonzero(dx * dx + dy * dy < radius * radius):
                    c[(int(ids[j]), sx, sy)] += 1
        out.append(c)
    return out


def shift_of(xa, xb, period):
    """Which image shift separates a halo copy at xa from its owner at xb."""
    lx, ly = period
    return int(round((xa[0] - xb[0]) / lx)), (int(round((xa[1] - xb[1]) / ly)) if ly else 0)


@pytest.mark.parametrize("period", [(1.0, None), (1.0, 0.8)])
@pytest.mark.parametrize("seed", [0, 1])
def test_periodic_images_give_exactly_the_periodic_pairs(period, seed):
    """With periodic images (copies shifted by +-L in x, and in y with the corners when doubly
    periodic) in a band of one radius, the full list of every owned particle holds exactly its
    neighbours in the periodic system: each (partner id, image shift) closer than the radius
    once (a wall: its fluid partners); and across the half lists each owned particle meets each of its periodic partners
    exactly once (wall-wall partners excepted)."""
    radius = 0.12
    lx, ly = period
    rng = np.random.RandomState(seed)
    n = 160
    x = rng.uniform(0.0, 1.0, (n, 2)) * [lx, ly or 0.8]
    ids = rng.choice(10 * n, n, replace=False).astype(np.int64)
    kind = np.where(rng.uniform(size=n) < 0.25, WALL, FLUID).astype(np.int8)
    xa, ida, ka, src, _ = with_images(x, ids, kind, period, radius)
    assert len(xa) > n  # there are images
    grid = grid_for(xa, radius)
    full, half = grid.lists(xa, ida, ka, n, radius, True)
    truth = periodic_truth(x, ids, period, radius)
    owner = np.concatenate([np.arange(n), src])  # owned row of every row

    def partner(j):
        """Row j as a periodic partner: (id, shift of row j from its owner)."""
        s = shift_of(xa[j], x[owner[j]], period) if j >= n else (0, 0)
        return (int(ida[j]), *s)

    kind_of = dict(zip(ids.tolist(), kind.tolist()))
    for i, js in enumerate(unpack_full(full, n)):  # a wall lists its fluid partners only
        assert Counter(partner(j) for j in js) == Counter(
            {k: c for k, c in truth[i].items() if kind[i] == FLUID or kind_of[k[0]] == FLUID})
    # half lists: each entry serves its owned end(s); shifts are relative to the owned end
    met = [Counter() for _ in range(n)]
    for i, js in unpack_half(half):
        for j in js:
            j = int(j)
            if i < n:
                met[i][partner(j)] += 1
            if j < n:
                met[j][partner(i)] += 1
    for i in range(n):
        # no self pair and no wall-wall pair in the half lists
        want = Counter({k: c for k, c in truth[i].items() if k != (int(ids[i]), 0, 0)
                        and (kind[i] == FLUID or kind_of[k[0]] == FLUID)})
        assert met[i] == want
    assert any(s != (0, 0) for c in truth for (_, *s) in c)  # periodic pairs were tested


def test_sort_into_cells_is_csr_by_cell_then_id():
    """order lists the rows cell by cell (cell index cy*ncx + cx) and by id inside a cell; start is
    the CSR offset of each cell (start[0] = 0, start[-1] = n, start[c+1] - start[c] = rows in c),
    empty cells included."""
    rng = np.random.RandomState(11)
    ncx, ncy, n = 7, 5, 120
    cx = rng.randint(0, ncx, n).astype(np.int64)
    cy = rng.randint(0, ncy - 1, n).astype(np.int64)  # the top row of cells stays empty
    ids = rng.choice(100000, n, replace=False).astype(np.int64)
    order, start = sort_into_cells(cx, cy, ids, ncx, ncy)
    cell = cy * ncx + cx
    assert start.shape == (ncx * ncy + 1,)
    np.testing.assert_array_equal(np.diff(start), np.bincount(cell, minlength=ncx * ncy))
    assert start[0] == 0 and start[-1] == n
    np.testing.assert_array_equal(order, np.lexsort((ids, cell)))
    for c in range(ncx * ncy):
        rows = order[start[c]:start[c + 1]]
        assert np.all(cell[rows] == c)
    assert np.all(start[(ncy - 1) * ncx:] == n)


def test_sort_into_cells_of_no_rows():
    """No rows: an empty order and all-zero offsets."""
    e = np.zeros(0, dtype=np.int64)
    order, start = sort_into_cells(e, e, e, 3, 2)
    assert order.shape == (0,)
    np.testing.assert_array_equal(start, np.zeros(7))


def test_cell_of_floors_and_clamps():
    """Cell coordinates are floor((x - origin)/cell), clamped into [0, nc - 1] for rows outside."""
    x = np.array([[0.05, 0.05], [0.25, 0.15], [-3.0, 0.39], [9.0, -1.0], [0.2, 0.2]])
    cx = np.empty(5, dtype=np.int64)
    cy = np.empty(5, dtype=np.int64)
    cell_of(x, 4, np.array([0.0, 0.0]), 0.1, 4, 3, cx, cy)  # the last row is not asked for
    np.testing.assert_array_equal(cx[:4], [0, 2, 0, 3])
    np.testing.assert_array_equal(cy[:4], [0, 1, 2, 0])


@pytest.mark.parametrize("seed", [0, 1])
def test_within_finds_the_rows_in_reach_of_any_point_in_the_scan_order(seed):
    """``within`` (the interpolation sums' 3 x 3 scan): the rows closer than the reach to a point,
    by (cell dy, cell dx, id) from the point's cell, each with its distance; none for a point more
    than a cell off the grid, and the rows of the edge cells for one just off it."""
    x, ids, _, _ = random_set(seed)
    radius = 0.11
    grid = Grid((0.2, 0.1), (0.8, 0.9), radius)  # the rows outside sit in the edge cells
    cells, cx, cy = grid.sort(x, ids)
    rows, dist = neighbourhood_room(cells)
    points = np.vstack([np.random.RandomState(seed).uniform(-0.2, 1.2, (200, 2)),
                        [[0.2 - 0.5 * radius, 0.5], [5.0, 5.0], [-5.0, 0.5]]])
    met_edge = False
    for px, py in points:
        count = within(cells, x, px, py, radius, rows, dist)
        pcx, pcy = np.floor((np.array([px, py]) - grid.origin) / grid.cell).astype(int)
        near = (np.abs(cx - pcx) <= 1) & (np.abs(cy - pcy) <= 1)
        d = np.sqrt((px - x[:, 0]) ** 2 + (py - x[:, 1]) ** 2)
        want = sorted(np.flatnonzero(near & (d < radius)), key=lambda j: (cy[j], cx[j], ids[j]))
        np.testing.assert_array_equal(rows[:count], want)
        np.testing.assert_array_equal(dist[:count], d[want])
        met_edge |= pcx == -1 and count > 0
    assert met_edge
    assert within(cells, x, 5.0, 5.0, 10.0, rows, dist) == 0


def test_max_displacement_is_the_largest_move_of_the_first_n_rows():
    """The largest |x - x_built| over the first n rows; rows after n (halo) are ignored, and
    unmoved particles give exactly 0."""
    rng = np.random.RandomState(4)
    x_built = rng.uniform(size=(50, 2))
    assert max_displacement(x_built.copy(), x_built, 50) == 0.0
    x = x_built + rng.normal(scale=1e-3, size=x_built.shape)
    x[44] += [3e-3, -4e-3]  # the largest move is on the last row that counts
    x[45:] += 10.0  # rows that must not count
    d = x[:45] - x_built[:45]
    want = np.sqrt((d * d).sum(axis=1)).max()
    # the same sum of squares and one square root: equal to a few ulps
    assert max_displacement(x, x_built, 45) == pytest.approx(want, rel=1e-15)
    assert want == pytest.approx(np.hypot(*(x[44] - x_built[44])), rel=1e-15)
    assert max_displacement(x, x_built, 50) > 10.0

"""Halo rows on one process: periodic images (solver/numerics/halo.py) and the MPI strips' halo plan
(solver/parallel/strips.py, Strips.plan_halo: no MPI needed), checked against brute force on a
doubly periodic domain (images along x, along y and at the corners)."""
import itertools

import numpy as np
import pytest

from solver.contract.domain import Domain
from solver.numerics.halo import PeriodicImages, gather_rows, image_rows, image_shifts, scatter_rows
from solver.parallel.strips import BAND_MARGIN, Strips
from solver.contract.particles import FLUID, Particles

LX, LY = 1.0, 0.6
BAND = 0.1


def doubly_periodic(x0=0.0, y0=0.0):
    return Domain(lower=(x0, y0), upper=(x0 + LX, y0 + LY), fluid_lower=(x0, y0),
                  fluid_upper=(x0 + LX, y0 + LY), periodic=(True, True))


def periodic_x():
    return Domain(lower=(0.0, -0.1), upper=(LX, LY + 0.1), fluid_lower=(0.0, 0.0),
                  fluid_upper=(LX, LY), periodic=(True, False))


def positions(domain, n=600, seed=0):
    """Random points in the period, plus the corners and edges exactly."""
    rng = np.random.default_rng(seed)
    lo = np.array(domain.fluid_lower, dtype=float)
    span = np.array(domain.fluid_upper, dtype=float) - lo
    x = lo + rng.uniform(0.0, 1.0, (n, 2)) * span
    top = np.nextafter(lo + span, lo)  # the largest values inside [lo, lo + span)
    corners = np.array([[lo[0], lo[1]], [top[0], lo[1]], [lo[0], top[1]], [top[0], top[1]],
                        [lo[0] + 0.5 * BAND, lo[1]], [top[0] - 0.5 * BAND, top[1]]])
    return np.concatenate([x, corners])


def brute_images(x, domain, band, window=None):
    """{(row, shift)}: every image x + s (s over the 8 shifts and 0) inside the box widened by band
    (along x: ``window`` widened by band, when given)."""
    out = set()
    periods = [domain.period(d) for d in range(2)]
    choices = [(0.0,) if L is None else (0.0, L, -L) for L in periods]
    xlo, xhi = (domain.fluid_lower[0], domain.fluid_upper[0]) if window is None else window
    ylo, yhi = domain.fluid_lower[1], domain.fluid_upper[1]
    for i, (a, b) in enumerate(x):
        for sx, sy in itertools.product(*choices):
            ax = a + sx if sx else a
            by = b + sy if sy else b
            if not (xlo - band <= ax < xhi + band):
                continue
            if sy and not (ylo - band <= by < yhi + band):
                continue
            out.add((i, (sx, sy)))
    return out


def test_image_shifts_in_a_fixed_order():
    assert image_shifts(doubly_periodic()) == [
        (0.0, LY), (0.0, -LY), (LX, 0.0), (LX, LY), (LX, -LY), (-LX, 0.0), (-LX, LY), (-LX, -LY)]
    assert image_shifts(periodic_x()) == [(LX, 0.0), (-LX, 0.0)]
    closed = Domain((0.0, 0.0), (1.0, 1.0), (0.0, 0.0), (1.0, 1.0))
    assert image_shifts(closed) == []


@pytest.mark.parametrize("origin", [(0.0, 0.0), (-0.3, 0.25)])
def test_doubly_periodic_images_are_exactly_those_within_the_band(origin):
    domain = doubly_periodic(*origin)
    x = positions(domain)
    halo = PeriodicImages(domain)
    n_halo = halo.select(x, BAND)
    got = [(int(i), tuple(float(c) for c in s)) for i, s in zip(halo.src, halo.shift)]
    assert len(got) == n_halo == len(set(got))  # unique per (row, shift)
    expected = {(i, s) for i, s in brute_images(x, domain, BAND) if s != (0.0, 0.0)}
    assert set(got) == expected
    corners = [(i, s) for i, s in got if s[0] and s[1]]
    assert corners  # corner images exist ...
    for i, (sx, sy) in corners:  # ... for rows near a corner only, with both shifts
        a, b = x[i] - np.array(domain.fluid_lower)
        assert (a < BAND) == (sx > 0) and (b < BAND) == (sy > 0)
        assert min(a, LX - a) < BAND and min(b, LY - b) < BAND
    for corner_row in range(len(x) - 6, len(x) - 2):  # the four exact corners: 3 images each
        assert sum(1 for i, _ in got if i == corner_row) == 3


def test_image_positions_are_the_owner_plus_the_shift_bitwise():
    domain = doubly_periodic(-0.3, 0.25)
    x = positions(domain)
    halo = PeriodicImages(domain)
    n_halo = halo.select(x, BAND)
    full = np.concatenate([x, np.zeros((n_halo, 2))])
    halo.refresh({"x": full}, len(x), ("x",))
    images = full[len(x):]
    assert np.array_equal(images, x[halo.src] + halo.shift)
    assert np.array_equal(images[:, 0], x[halo.src, 0] + halo.shift[:, 0])


def minimum_image_pairs(x, domain, radius):
    """{(i, j)}: pairs closer than radius in the periodic metric (i != j)."""
    d = x[:, None, :] - x[None, :, :]
    for axis in range(2):
        L = domain.period(axis)
        if L is not None:
            d[..., axis] -= L * np.round(d[..., axis] / L)
    r2 = (d ** 2).sum(-1)
    i, j = np.nonzero(r2 < radius * radius * (1 - 1e-9))
    return {(a, b) for a, b in zip(i, j) if a != b}


def test_owned_and_image_rows_hold_every_neighbour():
    domain = doubly_periodic()
    x = positions(domain, n=300, seed=4)
    halo = PeriodicImages(domain)
    n_halo = halo.select(x, BAND)
    full = np.concatenate([x, np.zeros((n_halo, 2))])
    halo.refresh({"x": full}, len(x), ("x",))
    owner = np.concatenate([np.arange(len(x)), halo.src])
    found = set()
    for i in range(len(x)):
        r2 = ((full - x[i]) ** 2).sum(-1)
        found |= {(i, int(owner[k])) for k in np.flatnonzero(r2 < BAND * BAND) if owner[k] != i}
    assert found == minimum_image_pairs(x, domain, BAND)


# --- the strips' halo plan (no MPI: a stand-in communicator) ------------------------------------------
class Comm:
    """What Strips asks of a communicator before any message: its size and rank; with one rank,
    Alltoall is a copy."""

    def __init__(self, size, rank):
        self.size, self.rank = size, rank

    def Get_size(self):
        return self.size

    def Get_rank(self):
        return self.rank

    def Alltoall(self, send, recv):
        assert self.size == 1
        recv[:] = send


def strips(domain, size, x, radius=BAND):
    """One Strips per rank with the same balanced borders, and each rank's owned rows."""
    ranks = [Strips(Comm(size, r), domain, radius) for r in range(size)]
    for s in ranks:
        s.part.start(s.part.histogram(x[:, 0]))
    owner = ranks[0].part.owner_of(x[:, 0])
    return ranks, owner


@pytest.mark.parametrize("size", [1, 2, 3, 5])
@pytest.mark.parametrize("make", [doubly_periodic, periodic_x])
def test_strips_send_each_strip_exactly_the_images_within_its_band(make, size):
    """What every rank sends to strip d, with its shifts, is the brute-force set of images within
    the (widened) band of d's interval along x and of the period along a shifted y, once per
    (particle, shift), without d's own unshifted rows; d's own wrap-around images included."""
    domain = make()
    x = positions(domain, n=800, seed=size)
    radius = 0.19  # 5 strips at most
    band = 0.5 * radius
    ranks, owner = strips(domain, size, x, radius)
    reach = band * (1.0 + BAND_MARGIN)
    received = {d: [] for d in range(size)}
    for r, s in enumerate(ranks):
        rows = np.flatnonzero(owner == r)
        src, shift, counts = s.plan_halo(x[rows], band)
        assert counts.sum() == src.size == shift.shape[0]
        offsets = np.concatenate([[0], np.cumsum(counts)])
        for d in range(size):
            part = slice(offsets[d], offsets[d + 1])
            received[d] += [(int(rows[i]), tuple(float(c) for c in sh))
                            for i, sh in zip(src[part], shift[part])]
    for d in range(size):
        got = received[d]
        assert len(got) == len(set(got))  # once per (particle, shift)
        window = ranks[0].part.interval(d)
        expected = {(i, s) for i, s in brute_images(x, domain, reach, window)
                    if not (s == (0.0, 0.0) and owner[i] == d)}
        assert set(got) == expected, d
        if domain.periodic[1]:
            assert any(s[1] != 0.0 and owner[i] == d for i, s in got)  # images of its own along y
        if size == 1:
            assert any(s[0] != 0.0 for _, s in got)  # one strip wraps onto itself along x


@pytest.mark.parametrize("size", [1, 2, 3])
def test_every_strip_sees_every_neighbour_of_its_particles(size):
    domain = doubly_periodic()
    x = positions(domain, n=400, seed=7)
    radius = LX / 4.0
    ranks, owner = strips(domain, size, x, radius)
    band = 0.9 * radius
    plans = [s.plan_halo(x[np.flatnonzero(owner == r)], band) for r, s in enumerate(ranks)]
    pairs = minimum_image_pairs(x, domain, band)
    for d in range(size):
        mine = np.flatnonzero(owner == d)
        rows, pos = [mine], [x[mine]]
        for r, (src, shift, counts) in enumerate(plans):
            rows_r = np.flatnonzero(owner == r)
            offsets = np.concatenate([[0], np.cumsum(counts)])
            part = slice(offsets[d], offsets[d + 1])
            rows.append(rows_r[src[part]])
            pos.append(x[rows_r[src[part]]] + shift[part])
        rows, pos = np.concatenate(rows), np.concatenate(pos)
        found = set()
        for i in mine:
            r2 = ((pos - x[i]) ** 2).sum(-1)
            found |= {(int(i), int(j)) for j in rows[r2 < band * band] if j != i}
        assert found == {(i, j) for i, j in pairs if owner[i] == d}


def test_one_strip_gives_the_single_process_images_bitwise():
    """A Strips of one rank (no MPI: its exchange is a copy) makes the images of PeriodicImages,
    at bitwise the same positions; its band is only widened by BAND_MARGIN."""
    domain = doubly_periodic(-0.3, 0.25)
    x = positions(domain, seed=3)
    s = Strips(Comm(1, 0), domain, BAND)
    own = Particles.lattice(x, np.full(len(x), FLUID), np.zeros_like(x), 1000.0, 1.0, 0.01)
    own = s.migrate(own)  # the first migration only sets the borders: no message
    assert len(own) == len(x)
    n_halo = s.select(own.x, BAND)
    full = np.concatenate([own.x, np.zeros((n_halo, 2))])
    s.refresh({"x": full}, len(x), ("x",))
    single = PeriodicImages(domain)
    n_single = single.select(x, BAND)
    ref = np.concatenate([x, np.zeros((n_single, 2))])
    single.refresh({"x": ref}, len(x), ("x",))
    a = {(int(i), tuple(sh), tuple(p)) for i, sh, p in zip(s.src, s.recv_shift, full[len(x):])}
    b = {(int(i), tuple(sh), tuple(p)) for i, sh, p in zip(single.src, single.shift, ref[len(x):])}
    assert b <= a  # the same images at the same positions, bit for bit ...
    assert all(min(abs(p[0] - domain.fluid_lower[0] + BAND), abs(p[0] - domain.fluid_upper[0] - BAND),
                   abs(p[1] - domain.fluid_lower[1] + BAND), abs(p[1] - domain.fluid_upper[1] - BAND))
               < 1e-6 * BAND for _, _, p in a - b)  # ... and maybe a few on the band's edge


def test_image_rows_of_a_strip_window():
    domain = doubly_periodic()
    x = np.array([[0.05, 0.3], [0.5, 0.02], [0.95, 0.58], [0.5, 0.3]])
    # strip [0.4, 0.6) of x: rows near it along x, and with y shifted into the y band
    assert list(image_rows(x, domain, 0.1, (0.0, 0.0), x_window=(0.4, 0.6))) == [1, 3]
    assert list(image_rows(x, domain, 0.1, (0.0, LY), x_window=(0.4, 0.6))) == [1]
    assert list(image_rows(x, domain, 0.1, (-LX, -LY), x_window=(-np.inf, 0.1))) == [2]
    assert list(image_rows(x, domain, 0.1, (LX, 0.0))) == [0]


def test_compiled_row_copies_are_the_numpy_copies_bit_for_bit():
    """gather_rows/scatter_rows (the MPI refresh's copies): ids, kinds and values exact through the
    float64 buffer, and an image's position is the owner's plus the shift along periodic axes
    only (the sum PeriodicImages computes)."""
    rng = np.random.default_rng(5)
    n, n_halo = 50, 12
    ids = np.concatenate([rng.choice(2**53, n, replace=False), np.zeros(n_halo, dtype=np.int64)])
    kind = np.concatenate([rng.integers(0, 3, n).astype(np.int8), np.zeros(n_halo, dtype=np.int8)])
    x = np.concatenate([rng.normal(size=(n, 2)), np.zeros((n_halo, 2))])
    x[0] = (-0.0, 1e-300)
    src = rng.integers(0, n, n_halo)
    src[0] = 0
    shift = rng.normal(size=(n_halo, 2))
    buf = np.empty((n_halo, 4))
    assert gather_rows(x, src, buf, gather_rows(kind, src, buf, gather_rows(ids, src, buf, 0))) == 4
    c = scatter_rows(buf, 0, ids, n)
    c = scatter_rows(buf, c, kind, n)
    axes = np.array([True, False])
    assert scatter_rows(buf, c, x, n, shift, axes) == 4
    assert (ids[n:] == ids[src]).all() and (kind[n:] == kind[src]).all()
    want = x[src].copy()
    want[:, 0] += shift[:, 0]
    assert want.tobytes() == x[n:].tobytes()  # y: the owner's, -0.0 kept; x: owner + shift

"""The partition into strips (solver/parallel/partition.py): pure numpy, no MPI, no mpiexec."""
import numpy as np
import pytest

from solver.contract.domain import Domain
from solver.contract.errors import ParameterError
from solver.parallel.partition import (BINS_PER_RADIUS, THRESHOLD, Partition, balanced, bin_grid,
                                       clamped, imbalance, loads, max_ranks, migration_plan)

RADIUS = 0.05


def closed(width=2.0):
    """A box with walls: the strips divide the whole box [-0.1, width + 0.1]."""
    return Domain(lower=(-0.1, -0.1), upper=(width + 0.1, 1.1), fluid_lower=(0.0, 0.0),
                  fluid_upper=(width, 1.0))


def periodic_x(period=2.0):
    return Domain(lower=(0.0, -0.1), upper=(period, 1.1), fluid_lower=(0.0, 0.0),
                  fluid_upper=(period, 1.0), periodic=(True, False))


def doubly_periodic(period=2.0):
    return Domain(lower=(0.0, 0.0), upper=(period, 1.0), fluid_lower=(0.0, 0.0),
                  fluid_upper=(period, 1.0), periodic=(True, True))


def started(domain, size, x, fractions=None):
    part = Partition(domain, RADIUS, size)
    part.start(part.histogram(x), fractions)
    return part


def test_the_bin_grid_covers_the_x_extent():
    lo, hi, width, nbins = bin_grid(closed(), RADIUS)
    assert (lo, hi) == (-0.1, 2.1) and width == RADIUS / BINS_PER_RADIUS
    assert nbins == int(2.2 // width) and lo + nbins * width <= hi < lo + (nbins + 1) * width
    lo, hi, _, _ = bin_grid(periodic_x(), RADIUS)
    assert (lo, hi) == (0.0, 2.0)  # one period


@pytest.mark.parametrize("domain", [closed(), periodic_x(), doubly_periodic(), closed(0.3)])
def test_max_ranks_is_the_number_of_strips_one_radius_wide(domain):
    lo, hi = domain.x_extent()
    _, _, _, nbins = bin_grid(domain, RADIUS)
    most = max_ranks(domain, RADIUS)
    assert most == max(1, nbins // BINS_PER_RADIUS)
    # the bins (floor of a float division: an extent of exactly k radii may count one bin less)
    # fill the extent, and the strips the bins
    width = bin_grid(domain, RADIUS)[2]
    assert nbins * width <= hi - lo < (nbins + 2) * width
    assert most * BINS_PER_RADIUS <= nbins < (most + 1) * BINS_PER_RADIUS
    # the most ranks fit, every strip at least a radius wide, even with all particles in one bin
    part = started(domain, most, np.full(100, lo + 0.01))
    edges = [lo, *part.borders(), lo + part.nbins * part.bin]
    assert np.all(np.diff(edges) >= RADIUS - 1e-12)
    with pytest.raises(ParameterError, match=rf"too many MPI ranks: {most + 1}.*at most {most} rank\(s\) "
                                             r"for this case: every strip must be at least the neighbour "
                                             r"radius 0\.05 m wide"):
        Partition(domain, RADIUS, most + 1)


def test_ownership_is_a_function_of_x_alone():
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.1, 2.1, 5000)
    part = started(closed(), 5, x)
    owners = part.owner_of(x)
    # the same x gives the same owner whatever else is passed with it, in any order
    perm = rng.permutation(x.size)
    assert np.array_equal(part.owner_of(x[perm]), owners[perm])
    assert all(part.owner_of(x[i:i + 1])[0] == owners[i] for i in range(0, x.size, 97))
    # and another rank's copy of the partition agrees
    twin = Partition(closed(), RADIUS, 5)
    twin.cuts = part.cuts.copy()
    assert np.array_equal(twin.owner_of(x), owners)
    # owners rise with x; each x lies in its owner's interval (outer ends open on a closed x)
    order = np.argsort(x)
    assert np.all(np.diff(owners[order]) >= 0)
    for d in range(5):
        left, right = part.interval(d)
        inside = x[owners == d]
        assert np.all((inside >= left - 1e-12) & (inside < right + 1e-12))
    assert part.interval(0)[0] == -np.inf and part.interval(4)[1] == np.inf
    # beyond the extent: the outer strips
    assert list(part.owner_of(np.array([-5.0, 5.0]))) == [0, 4]


def test_periodic_strips_tile_the_period():
    x = np.random.default_rng(1).uniform(0.0, 2.0, 3000)
    part = started(periodic_x(), 4, x)
    ends = [part.interval(d) for d in range(4)]
    assert ends[0][0] == 0.0 and ends[-1][1] == 2.0
    assert all(ends[d][1] == ends[d + 1][0] for d in range(3))


@pytest.mark.parametrize("size", [2, 3, 5, 8])
def test_balanced_borders_equalise_the_counts_within_a_bin(size):
    rng = np.random.default_rng(size)
    # lumpy: a dense cluster on a sparse background
    x = np.concatenate([rng.uniform(-0.1, 2.1, 4000), rng.normal(0.7, 0.15, 6000)])
    part = Partition(closed(), RADIUS, size)
    hist = part.histogram(x)
    counts = part.start(hist)
    assert counts.sum() == x.size
    # each border at the bin edge nearest its quantile: off by at most half a bin's count, so a
    # strip (two borders) by at most one bin's
    assert np.all(np.abs(counts - x.size / size) <= hist.max())
    wanted = np.cumsum(hist)
    for k, j in enumerate(part.cuts, start=1):
        target = x.size * k / size
        best = np.min(np.abs(np.concatenate([[0], wanted]) - target))
        assert abs(wanted[j - 1] - target) == best
    assert imbalance(counts) < THRESHOLD


def test_the_minimum_strip_width_is_kept_whatever_the_load():
    part = Partition(closed(), RADIUS, 4)
    hist = np.zeros(part.nbins, dtype=np.int64)
    hist[3] = 1000  # every particle in one bin near the left end
    counts = part.start(hist)
    widths = np.diff([0, *part.cuts, part.nbins])
    assert np.all(widths >= BINS_PER_RADIUS)
    assert list(part.cuts) == [16, 32, 48]  # pushed right, one radius apart
    assert list(counts) == [1000, 0, 0, 0]
    # near the right end: the nearest edges to the quantiles 1/4 and 1/2 are 0 (pushed right), to
    # 3/4 the bin's own edge (pushed left)
    hist[:] = 0
    hist[-2] = 1000
    part.start(hist)
    assert list(part.cuts) == [16, 32, part.nbins - 16]
    assert np.all(np.diff([0, *part.cuts, part.nbins]) >= BINS_PER_RADIUS)
    # forced borders too
    assert list(clamped([0, 1, 2], part.nbins, 4)) == [16, 32, 48]
    assert list(clamped([10**6] * 3, part.nbins, 4)) == [part.nbins - 48, part.nbins - 32, part.nbins - 16]


def test_forced_borders_are_fractions_of_the_extent():
    x = np.random.default_rng(2).uniform(-0.1, 2.1, 2000)
    part = started(closed(), 3, x, fractions=[0.25, 0.5])
    assert list(part.cuts) == [round(0.25 * part.nbins), round(0.5 * part.nbins)]


def test_rebalancing_only_above_the_threshold():
    part = Partition(closed(), RADIUS, 2)
    nb = part.nbins

    def hist_with(extra):  # one particle per bin, ``extra`` more in the first bin
        hist = np.ones(nb, dtype=np.int64)
        hist[0] += extra
        return hist

    def imbalance_with(extra):
        return imbalance(loads(hist_with(extra), np.array([nb // 2])))

    over = next(e for e in range(1, nb) if imbalance_with(e) > THRESHOLD)
    assert 0 < imbalance_with(over - 1) <= THRESHOLD
    part.cuts = np.array([nb // 2])
    new, moved = part.rebalance(hist_with(over - 1))  # at or under the threshold: the borders stay
    assert not moved and list(part.cuts) == [nb // 2]
    assert np.array_equal(new, loads(hist_with(over - 1), part.cuts))
    new, moved = part.rebalance(hist_with(over))  # over it: they move, to a lower imbalance
    assert moved and part.cuts[0] < nb // 2
    assert imbalance(new) < imbalance_with(over) and np.array_equal(new, loads(hist_with(over), part.cuts))
    assert new.sum() == nb + over


def test_rebalancing_keeps_borders_that_cannot_improve():
    part = Partition(closed(), RADIUS, 3)
    hist = np.zeros(part.nbins, dtype=np.int64)
    hist[0] = 100  # one bin: no borders do better than the clamped ones
    part.start(hist)
    cuts = part.cuts.copy()
    new, moved = part.rebalance(hist)
    assert imbalance(new) > THRESHOLD and not moved and np.array_equal(part.cuts, cuts)


@pytest.mark.parametrize("domain", [closed(), periodic_x()])
def test_the_migration_plan_sends_each_particle_to_its_strip_and_keeps_the_rest(domain):
    rng = np.random.default_rng(3)
    size = 4
    lo, hi = domain.x_extent()
    part = started(domain, size, rng.uniform(lo, hi, 4000))
    for rank in range(size):
        x = rng.uniform(lo, hi, 1500)  # what rank holds after particles moved
        stay, leave, send_counts = part.plan(x, rank)
        owners = part.owner_of(x)
        assert np.array_equal(stay, np.flatnonzero(owners == rank))  # kept, in row order
        assert np.array_equal(np.sort(np.concatenate([stay, leave])), np.arange(x.size))
        assert send_counts[rank] == 0 and send_counts.sum() == leave.size
        assert np.array_equal(send_counts, np.bincount(owners[leave], minlength=size))
        # grouped by destination, row order kept within a group
        offsets = np.concatenate([[0], np.cumsum(send_counts)])
        for d in range(size):
            group = leave[offsets[d]:offsets[d + 1]]
            assert np.all(owners[group] == d) and np.all(np.diff(group) > 0)


def test_migration_plan_on_plain_arrays():
    stay, leave, counts = migration_plan(np.array([2, 0, 1, 1, 0, 2]), 1, 3)
    assert list(stay) == [2, 3] and list(leave) == [1, 4, 0, 5] and list(counts) == [2, 0, 2]


def test_loads_and_balanced_on_plain_arrays():
    hist = np.array([5, 0, 0, 5, 5, 5])
    assert list(loads(hist, np.array([2, 4]))) == [5, 5, 10]
    assert imbalance(np.array([5, 5, 10])) == pytest.approx(0.5)
    assert imbalance(np.zeros(3, dtype=np.int64)) == 0.0
    assert list(balanced(np.ones(128, dtype=np.int64), 2)) == [64]  # the median edge
    # a tie (edges 21 and 31 are both 1 from the median 2): the lowest edge
    hist = np.zeros(64, dtype=np.int64)
    hist[[20, 30, 40]] = [1, 2, 1]
    assert list(balanced(hist, 2)) == [21]

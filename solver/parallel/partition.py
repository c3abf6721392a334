"""The partition of the x extent into strips, one per rank: pure numpy, no MPI.

Borders lie on a fixed global grid of bins, BINS_PER_RADIUS bins per neighbour-list radius, and a
particle belongs to the strip that holds its bin, so every rank computes the same owner for the same
x. Each strip is at least one radius (BINS_PER_RADIUS bins) wide; a case with more ranks than that
allows is refused (ParameterError, which says how many ranks the case can use).

Load balance: from the global histogram of x over the bins every rank computes the same load per
strip; when max/mean - 1 exceeds THRESHOLD the borders move to the bin edges nearest the equal-count
quantiles (kept only if that lowers the imbalance). The migration plan says which owned rows stay and
which leave, to which rank, grouped by destination. :class:`Partition` holds the borders of one
decomposition; the module's functions are the same rules on plain arrays. solver/parallel/strips.py
does the communication.
"""
import numpy as np

from solver.contract.errors import ParameterError

THRESHOLD = 0.10        # rebalance when the largest strip holds more than (1 + THRESHOLD) x the mean
BINS_PER_RADIUS = 16    # border grid: bins per neighbour-list radius (the narrowest strip)


def bin_grid(domain, radius):
    """(lo, hi, bin width, number of bins) of the x extent that the strips divide."""
    lo, hi = domain.x_extent()
    width = float(radius) / BINS_PER_RADIUS
    return lo, hi, width, max(1, int((hi - lo) // width))  # the last bin reaches hi


def max_ranks(domain, radius):
    """The largest number of strips: every strip at least one neighbour radius wide."""
    nbins = bin_grid(domain, radius)[3]
    return max(1, nbins // BINS_PER_RADIUS)


def check_ranks(size, domain, radius):
    """Raise ParameterError when ``size`` strips do not fit (a strip narrower than the radius)."""
    most = max_ranks(domain, radius)
    if size > most:
        lo, hi = domain.x_extent()
        raise ParameterError(
            "ranks", size,
            f"at most {most} rank(s) for this case: every strip must be at least the neighbour "
            f"radius {float(radius):.4g} m wide and the x extent is {hi - lo:.4g} m",
            "too many MPI ranks:")
    return most


# --- the rules on plain arrays ---------------------------------------------------------------------
def bins_of(x, lo, width, nbins):
    """Bin index of each x (clipped into the grid: the outer bins reach past the extent)."""
    b = np.floor((x - lo) / width)
    return np.clip(b, 0, nbins - 1).astype(np.int64)


def owner(bins, cuts):
    """The strip of each bin: strip k holds bins cuts[k-1] <= b < cuts[k]."""
    return np.searchsorted(cuts, bins, side="right")


def loads(hist, cuts):
    """Particles per strip from a histogram over the bins."""
    edges = np.concatenate([[0], cuts, [len(hist)]]).astype(np.int64)
    cum = np.concatenate([[0], np.cumsum(hist)])
    return cum[edges[1:]] - cum[edges[:-1]]


def imbalance(counts):
    """max/mean - 1 of the loads (0 without particles)."""
    counts = np.asarray(counts)
    mean = counts.sum() / len(counts)
    return float(counts.max() / mean - 1.0) if mean > 0 else 0.0


def clamped(wanted, nbins, size):
    """Bin indices of the interior borders, each strip at least BINS_PER_RADIUS bins wide."""
    cuts, prev, w = [], 0, BINS_PER_RADIUS
    for k, j in enumerate(wanted, start=1):
        j = min(max(int(j), prev + w), nbins - w * (size - k))
        cuts.append(j)
        prev = j
    return np.array(cuts, dtype=np.int64)


def balanced(hist, size):
    """Borders at the bin edges nearest the equal-count quantiles of the histogram (ties: the
    lowest edge), clamped to the minimum strip width."""
    cum = np.concatenate([[0], np.cumsum(hist)])
    total = cum[-1]
    wanted = [int(np.argmin(np.abs(cum - total * k / size))) for k in range(1, size)]
    return clamped(wanted, len(hist), size)


def migration_plan(dest, rank, size):
    """(stay, leave, send_counts) for owned rows whose owners are ``dest``: the rows that stay, the
    rows that leave grouped by destination rank (stable: in row order within a destination), and
    how many go to each rank (0 to ``rank`` itself)."""
    dest = np.asarray(dest)
    stay = np.flatnonzero(dest == rank)
    leave = np.flatnonzero(dest != rank)
    leave = leave[np.argsort(dest[leave], kind="stable")]
    send_counts = np.bincount(dest[leave], minlength=size).astype(np.int64)
    return stay, leave, send_counts


# --- one decomposition -----------------------------------------------------------------------------
class Partition:
    """The strips of ``size`` ranks over a domain's x extent, for a neighbour radius (no MPI).

    ``cuts`` (the interior borders as bin indices) is None until :meth:`start` sets it.
    """

    def __init__(self, domain, radius, size):
        self.size = int(size)
        self.radius = float(radius)
        self.periodic = bool(domain.periodic[0])
        self.lo, self.hi, self.bin, self.nbins = bin_grid(domain, radius)
        self.max_ranks = check_ranks(self.size, domain, radius)
        self.cuts = None

    def bins(self, x):
        """Bin of each x (the x coordinates, shape (n,))."""
        return bins_of(x, self.lo, self.bin, self.nbins)

    def histogram(self, x):
        return np.bincount(self.bins(x), minlength=self.nbins).astype(np.int64)

    def owner(self, bins, cuts=None):
        return owner(bins, self.cuts if cuts is None else cuts)

    def owner_of(self, x):
        """The rank that owns each x."""
        return self.owner(self.bins(x))

    def loads(self, hist, cuts=None):
        return loads(hist, self.cuts if cuts is None else cuts)

    imbalance = staticmethod(imbalance)

    def clamped(self, wanted):
        return clamped(wanted, self.nbins, self.size)

    def balanced(self, hist):
        return balanced(hist, self.size)

    def start(self, hist, fractions=None):
        """Set the first borders: balanced for the histogram, or at the given fractions of the x
        extent (rounded to bins, clamped). Returns the loads."""
        if fractions is not None:
            self.cuts = self.clamped([round(f * self.nbins) for f in fractions])
        else:
            self.cuts = self.balanced(hist)
        return self.loads(hist)

    def rebalance(self, hist):
        """(loads, moved): the loads after moving the borders, which happens only when the
        imbalance exceeds THRESHOLD and the balanced borders lower it."""
        current = self.loads(hist)
        if self.imbalance(current) > THRESHOLD:
            cuts = self.balanced(hist)
            new = self.loads(hist, cuts)
            if self.imbalance(new) < self.imbalance(current):
                self.cuts = cuts
                return new, True
        return current, False

    def borders(self):
        """The interior borders in x (m)."""
        return [self.lo + int(j) * self.bin for j in self.cuts]

    def interval(self, d):
        """The x interval [left, right) of strip d; the outer ends are open unless x is periodic."""
        inner = self.borders()
        left = inner[d - 1] if d > 0 else (self.lo if self.periodic else -np.inf)
        right = inner[d] if d < self.size - 1 else (self.hi if self.periodic else np.inf)
        return left, right

    def plan(self, x, rank):
        """The migration plan of rank ``rank``'s owned rows at x coordinates ``x``:
        (stay, leave, send_counts), see :func:`migration_plan`."""
        return migration_plan(self.owner_of(x), rank, self.size)

"""What every pair loop shares: the records it takes and the preamble of a pair.

A pair loop (rates.py, prepass.py, transport_pass.py, density_passes.py, wall_pass.py) is compiled by
a cached factory from a hashable options record (which terms, kernel id, constant h, ...: closure
constants, so that the compiler drops the branches of the terms that are off) and called with
records of arrays and of scalars: ``Rows`` (the particle columns), ``HalfLists`` or ``FullLists``
(the neighbour lists), the loop's own outputs and its constants. Numba takes namedtuples of arrays
as arguments and caches the loops compiled for them.

``pair_geometry`` is a pair's preamble, written once: r_ab, |r_ab|^2, h_ab = (h_a + h_b)/2 and
whether b is within the support 2 h_ab of a. The kernel factor F_ab = (1/r) dW/dr that follows it
is kernels.gradient_factor. Pairs beyond the support are skipped (they would add exactly 0).
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from solver.numerics.kernels import gradient_factor

# Fused multiply-adds and reciprocals, but no reassociation: sums keep their order, so results stay
# bitwise the same on any number of ranks (every rank runs the same machine code). With numpy's
# error model a division by zero gives inf (caught by the state check) instead of a test per division.
PAIR_MATH = {"contract", "arcp", "nsz"}


class Rows(NamedTuple):
    """The per-row arrays the pair loops read (rows 0..n_own-1 owned, then halo rows)."""
    x: np.ndarray       # (rows, 2) positions
    v: np.ndarray       # (rows, 2) velocities
    v_visc: np.ndarray  # (rows, 2) the viscous term's velocities (walls: prescribed or extrapolated)
    rho: np.ndarray     # (rows,) densities
    p: np.ndarray       # (rows,) pressures
    m: np.ndarray       # (rows,) masses
    h: np.ndarray       # (rows,) smoothing lengths
    kind: np.ndarray    # (rows,) int8: 0 fluid, else wall


class HalfLists(NamedTuple):
    """Each pair once, in the global order of neighbours.build_half_lists: row ``order[a]`` with
    ``nbr[start[a]:start[a + 1]]``."""
    order: np.ndarray
    start: np.ndarray
    nbr: np.ndarray
    n_own: int


class FullLists(NamedTuple):
    """Every neighbour of each owned row ``i``: ``nbr[start[i]:start[i + 1]]``."""
    start: np.ndarray
    nbr: np.ndarray
    n_own: int


def rows_of(p, v_visc):
    """The ``Rows`` of solver.contract.particles.Particles ``p`` with the viscous-term velocities ``v_visc``."""
    return Rows(p.x, p.v, v_visc, p.rho, p.p, p.m, p.h, p.kind)


def half_lists(model):
    return HalfLists(model.order, model.hstart, model.hnbr, model.n_own)


def full_lists(model):
    return FullLists(model.nbr_start, model.nbr, model.n_own)


@njit(cache=True, inline="always")
def pair_geometry(xi, yi, hi, xj, yj, hj, support, const_h, h_const):
    """(dx, dy, r^2, h_ab, inside) of the pair (i, j): r_ab = x_i - x_j, h_ab = (h_i + h_j)/2
    (``h_const`` when ``const_h``: every row's h, the same number), inside = r < support h_ab
    (a NaN position counts as inside, so that the state check sees it)."""
    dx = xi - xj
    dy = yi - yj
    r2 = dx * dx + dy * dy
    hij = h_const if const_h else 0.5 * (hi + hj)
    rs = support * hij
    return dx, dy, r2, hij, not (r2 >= rs * rs)


@njit(cache=True, inline="always")
def row(index, kind, k):
    """(index[k], whether that row is fluid): unsigned, so that no access through it tests for a
    negative index's wraparound."""
    i = np.uint32(index[k])
    return i, kind[i] == 0


@njit(cache=True, inline="always")
def pair_factor(x, h, i, j, kernel, s, support, const_h, h_const):
    """(inside, dx, dy, F_ab, grad_i W_ij) of the pair (i, j) of the rows' positions ``x`` and
    smoothing lengths ``h``: ``pair_geometry``, then F_ab = (1/r) dW/dr (kernels.gradient_factor)
    and grad_i W_ij = F_ab r_ij for a pair within the support other than the particle itself
    (inside); else F_ab = 0."""
    dx, dy, r2, hij, inside = pair_geometry(x[i, 0], x[i, 1], h[i], x[j, 0], x[j, 1], h[j], support,
                                            const_h, h_const)
    if not inside or r2 == 0.0:
        return False, dx, dy, 0.0, 0.0, 0.0
    f = gradient_factor(kernel, s, 1.0 / hij, r2)
    return True, dx, dy, f, f * dx, f * dy


@njit(cache=True, inline="always")
def add_to_both(out, i, j, col, to_i, to_j):
    """out[i, col] += to_i; out[j, col] += to_j: a pair's contributions to its two rows."""
    out[i, col] += to_i
    out[j, col] += to_j


@njit(cache=True)
def constant(h):
    """Whether every row has the same smoothing length (the pair loops' fast path)."""
    for j in range(h.shape[0]):
        if h[j] != h[0]:
            return False
    return True


def bound_call(dispatcher, *args):
    """``dispatcher(*args)`` as a call without arguments that, from its second call on, runs the
    machine code the first call chose: a bound pass passes the same records on every call, which
    numba's dispatcher would type again field by field (a few microseconds a record, a tenth of a
    small run's pass). With more than one compiled signature the dispatcher keeps choosing."""
    entry = None

    def call():
        nonlocal entry
        if entry is not None:
            return entry(*args)
        out = dispatcher(*args)
        if len(dispatcher.signatures) == 1:
            entry = dispatcher.overloads[dispatcher.signatures[0]].entry_point
        return out

    return call

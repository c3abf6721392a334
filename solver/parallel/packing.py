"""Particle rows as float64 message buffers (pure numpy, no MPI): ``pack`` puts the fields of
some rows of a Particles side by side in one (n, k) array (ids and kinds are exact in float64),
``unpack`` makes a Particles of such a buffer, ``offsets`` turns counts per rank into displacements
for the v-collectives (Alltoallv, Gatherv) of solver/parallel/strips.py."""
from dataclasses import fields

import numpy as np

from solver.contract.particles import Particles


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


def offsets(counts, total=False):
    """Each rank's first row in a buffer of ``counts`` rows per rank (and the end, ``total``)."""
    off = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return off if total else off[:-1]

"""The writer of particles.vtkhdf, the snapshots as points for ParaView (solver/io/vtkhdf.py)."""
from solver.io import vtkhdf

VTKHDF = vtkhdf.NAME


class VtkhdfWriter:
    """One VTKHDF step per snapshot, published only once the particle file is written."""

    name = "vtkhdf"

    def __init__(self, out_dir, attrs):
        self.path, self.attrs, self.count = out_dir / VTKHDF, dict(attrs), 0

    def restore(self, keep):
        """An earlier run's file removed (a resumed run rewrites it from the kept snapshots)."""
        self.path.unlink(missing_ok=True)
        self.count = 0

    def write(self, snap, after=None):
        """The snapshot's step (a generator of the snapshot pass); ``after``: a one_pass.Ended
        request for the consumer whose failure leaves the step out (None: none)."""
        if self.count == 0:
            vtkhdf.create(self.path, snap.count, self.attrs)
        yield from vtkhdf.append(self.path, snap, after)
        self.count += 1

    def finish(self):
        return [self.path]

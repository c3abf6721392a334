"""The writer of particles.h5 and its snapshot files particles/NNNNNN.h5 (solver/io/particle_files.py)."""
from solver.io.particle_files import INDEX, ParticleFiles


class ParticlesWriter:
    """Every particle at every output time: one file per snapshot, joined by the index."""

    name = "particles"

    def __init__(self, out_dir, attrs):
        self.files = ParticleFiles(out_dir, attrs)
        self.index = self.files.dir / INDEX

    @property
    def count(self):
        return self.files.count

    def path(self, index):
        return self.files.path(index)

    def restore(self, keep):
        """A fresh folder (``keep`` = 0: an earlier run's snapshots removed) or a resumed run's
        first ``keep`` snapshots (later ones removed)."""
        self.files.start(keep)

    def write(self, snap):
        """The snapshot's file, then the index (a generator of the snapshot pass); its path."""
        index = yield from self.files.append(snap)
        return self.files.path(index)

    def finish(self):
        return [self.index]

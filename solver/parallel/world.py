"""The MPI world, without the strips: numpy-free and numba-free, so that what only needs the rank
count or mpi4py's constants (the snapshot pieces, the run entry) does not load the halo's numba.

mpi4py is imported lazily, in :func:`mpi`; importing this module does not start MPI.
"""
import os


def mpi():
    """mpi4py's MPI module: imported on first use, since importing it initialises MPI."""
    from mpi4py import MPI

    return MPI


def world_from_environment():
    """(rank, size) from the launcher's environment, without importing MPI (1 process: (0, 1))."""
    for rank_key, size_key in (("PMI_RANK", "PMI_SIZE"), ("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE")):
        if size_key in os.environ:
            return int(os.environ.get(rank_key, "0")), int(os.environ[size_key])
    return 0, 1

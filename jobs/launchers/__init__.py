"""Backends that start, watch and stop solver runs: ``local`` (mpiexec here), ``slurm`` (sbatch)."""

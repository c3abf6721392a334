"""The run's writers: one object per output file, each held by the simulation beside its callbacks.

A writer has a ``name``, a ``schedule`` (solver/schedules.py; None: it writes at the end only) with
``at_start`` and ``at_end`` (as ``Simulation.add_callback`` takes them), and

- ``write(sim)``: what it does when its schedule is due (collective under MPI: every rank calls it);
- ``restore(state)``: a resumed run continues from the checkpoint's ``state`` (solver/checkpoint.py);
- ``checkpoint_state()``: its share of that state (a dict; the checkpoint writer collects them);
- ``finish(end)``: at the end of the run (``end``: :class:`solver.writers.run_end.RunEnd`).

The writers, in the order the run adds them (``solver/run.py``): the density range
(``density_range.py``), the snapshot files (``snapshot_pass.py``: particles.h5, particles.vtkhdf,
fields.nc and profiles.nc in one pass over each snapshot's pieces, ``solver/one_pass.py``), the
checkpoint (``checkpoint_h5.py``), the summary and figures (``summary_json.py``) and the progress
(``progress_json.py``). The state check is an ordinary callback of every step (solver/checks.py).
"""

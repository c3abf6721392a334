"""`wcsph run --resume DIR`: the run configuration and checkpoint to continue a run from.

A run is resumed with exactly the parameters it was started with (those in its checkpoint); naming
the case or giving parameters is allowed only where they agree with them. A finished run (its
summary says so) and a damaged checkpoint are refused with a message (solver.io.checkpoint).
``continuing`` (`wcsph run --resumable`) compares a configuration already loaded or resolved with
the checkpoint, and resolves nothing again.
"""
import json
import os
from pathlib import Path

from solver.io import checkpoint
from solver.cases.registry import get_case
from solver.contract.config import resolve
from solver.contract.errors import ParameterError


def load(directory, case=None, overrides=None, ranks=1):
    """(RunConfig, (arrays, state)) to resume the run in ``directory`` (`wcsph run --resume`): the
    configuration resolved from the parameters in its checkpoint, which ``overrides`` may only repeat."""
    directory = Path(directory)
    arrays, state = _unfinished(directory)
    stored = get_case(state["case_source"] if state["case_source"].endswith(".py") else state["case"])
    if case is not None and get_case(case).name != stored.name:
        raise ParameterError("case", case, f"{stored.name!r}, the case of the run in {directory}",
                             "cannot resume with another case:")
    run = resolve(stored, state["parameters"], ranks)
    for key, value in (overrides or {}).items():
        if key not in run.params or run.params[key] != value:
            raise ParameterError(key, value, f"{run.params.get(key)!r}, the run's own value (a run "
                                 "resumes with the parameters it started with)",
                                 "cannot resume with another value:")
    _check_same_run(directory, run, arrays, state)  # e.g. a case whose defaults changed since
    return run, (arrays, state)


def continuing(directory, run):
    """The checkpoint to go on from when ``directory`` holds an unfinished run of ``run``'s very
    parameters (``wcsph run --resumable``), else None (a fresh start). Says which on stdout (rank 0)."""
    directory = Path(directory)
    say = os.environ.get("PMI_RANK", "0") == "0"
    if not (directory / checkpoint.NAME).exists():
        return None
    try:
        arrays, state = _unfinished(directory)
        _check_same_run(directory, run, arrays, state)
    except ParameterError as exc:
        if say:
            print(f"wcsph: not resuming from {directory / checkpoint.NAME}: {exc}; starting over",
                  flush=True)
        return None
    if say:
        print(f"wcsph: resuming from the checkpoint at t = {state['time']:.6g} s (step {state['step']}, "
              f"{state['snapshots']} snapshots kept)", flush=True)
    return arrays, state


def _unfinished(directory):
    """(arrays, state) of the checkpoint in ``directory``; CheckpointError for a run that finished
    (its summary says so) or a missing or damaged checkpoint."""
    summary = directory / "summary.json"
    if summary.exists():
        done = json.loads(summary.read_text())
        if done.get("state") == "succeeded":
            raise checkpoint.CheckpointError(
                directory, f"the run finished (t = {done.get('time'):.6g} s, stopped by "
                           f"{done.get('stopped_by')}); nothing to resume in",
                "a run that was stopped before its end")
    return checkpoint.read(directory)


def _check_same_run(directory, run, arrays, state):
    """CheckpointError unless the checkpoint is of ``run``: its case, parameters and particle count."""
    if state["case"] != run.case_name:
        raise checkpoint.CheckpointError(directory, f"a checkpoint of case {state['case']!r} in")
    if dict(run.params) != state["parameters"]:
        changed = sorted(k for k in run.params if run.params[k] != state["parameters"].get(k))
        raise checkpoint.CheckpointError(directory, f"parameters {changed} differ from the checkpoint's in")
    if len(arrays["id"]) != run.particles:
        raise checkpoint.CheckpointError(directory, "a checkpoint of another particle count in")

"""What a validation check is, as a case declares it (``VALIDATION`` at the end of its module), and
how its figure is judged against its target.

A check names one or more set-ups (parameter overrides of the case, a rank count), a figure computed
from the finished runs (:class:`RunOutput`: summary.json, profiles.nc, the output folder), the
reference value with its source, and a :class:`Target`: how the figure compares with the reference
and to what tolerance. `wcsph validate` (solver/validation/runner.py) runs the set-ups and judges.

Comparisons (``Target.compare``), applied to every component of a figure that is a pair or a list:
- ``"max"``: figure <= tolerance (an error already measured against the reference);
- ``"abs"``: |figure - reference| <= tolerance;
- ``"rel"``: |figure - reference| <= tolerance |reference|;
- ``"range"``: reference[0] <= figure <= reference[1] (tolerance unused);
- ``"falls"``: the figure is a sequence (one value per set-up, coarse to fine) and falls strictly.
``every=True``: the figure is one value (or pair) per snapshot, and each must meet the target; the
report shows the worst.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

COMPARISONS = ("max", "abs", "rel", "range", "falls")


@dataclass(frozen=True)
class Target:
    compare: str
    tolerance: float = 0.0
    every: bool = False

    def __post_init__(self):
        if self.compare not in COMPARISONS:
            raise ValueError(f"Target.compare {self.compare!r}: one of {', '.join(COMPARISONS)}")

    def describe(self) -> str:
        tol = f"{self.tolerance:g}"
        text = {"max": f"<= {tol}", "abs": f"within {tol}", "rel": f"within {100 * self.tolerance:g} %",
                "range": "inside the range", "falls": "falls with resolution"}[self.compare]
        return text + (", every snapshot" if self.every else "")


@dataclass(frozen=True)
class Setup:
    """One run: parameter overrides of the case and a rank count (None: `--ranks` of the command)."""

    overrides: tuple = ()
    ranks: int | None = None

    @staticmethod
    def of(overrides: dict | None = None, ranks: int | None = None) -> "Setup":
        return Setup(tuple(sorted((overrides or {}).items())), ranks)

    def describe(self) -> str:
        text = ", ".join(f"{k}={_show(v)}" for k, v in self.overrides)
        return text or "defaults"


@dataclass(frozen=True)
class Check:
    """One row of the report. ``figure(*runs)`` gets one :class:`RunOutput` per set-up and returns a
    number, a pair, or (``every`` / ``falls``) a list of them. ``plots``: the PNG names of the
    runs' output that belong to the check (copied into the report as figures/CASE-CHECK-NAME.png)."""

    name: str
    setups: tuple
    figure: Callable[..., Any]
    figure_doc: str
    reference: Any
    source: str
    target: Target
    quick: bool = False
    plots: tuple = ()
    case: str = ""   # filled in by Case.validation()

    def describe_setups(self) -> str:
        """One set-up as ``k=v, ...``; several as their common values and the varying ones joined
        by / (``resolution=20/40/80, t_end=1``)."""
        if len(self.setups) == 1:
            return self.setups[0].describe()
        dicts = [dict(s.overrides) for s in self.setups]
        keys = sorted({k for d in dicts for k in d})
        parts = []
        for k in keys:
            values = [_show(d.get(k, "default")) for d in dicts]
            parts.append(f"{k}={values[0]}" if len(set(values)) == 1 else f"{k}={'/'.join(values)}")
        return ", ".join(parts)


def _show(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def declare(name, figure, figure_doc, reference, source, target, setup=None, setups=None, ranks=None,
            quick=False, plots=()):
    """A Check from plain values: ``setup`` (one dict of overrides) or ``setups`` (several); ``ranks``
    fixes the rank count of its runs (None: `wcsph validate --ranks`)."""
    dicts = setups if setups is not None else [setup or {}]
    return Check(name, tuple(Setup.of(d, ranks) for d in dicts), figure, figure_doc, reference, source,
                 target, quick, tuple(plots))


@dataclass
class RunOutput:
    """A finished (or failed) run of one set-up: where it wrote, its exit status and wall time."""

    out: Path
    returncode: int
    wall_seconds: float
    message: str = ""

    @cached_property
    def summary(self) -> dict:
        return json.loads((self.out / "summary.json").read_text())

    @property
    def figures(self) -> dict:
        return self.summary["figures"]

    def profiles(self):
        import xarray as xr  # heavy: only the checks that read profiles.nc load it

        with xr.open_dataset(self.out / "profiles.nc", engine="h5netcdf") as ds:
            return ds.load()

    @property
    def succeeded(self) -> bool:
        return self.returncode == 0 and (self.out / "summary.json").is_file() \
            and self.summary.get("state") == "succeeded"


@dataclass
class Verdict:
    passed: bool
    figure: Any          # what the report shows (the worst snapshot's with ``every``)
    detail: str = ""


def _components(value) -> list[float]:
    if isinstance(value, (list, tuple)):
        return [float(v) for v in value]
    return [float(value)]


def _meets(target: Target, value, reference) -> bool:
    values = _components(value)
    if any(math.isnan(v) for v in values):
        return False
    if target.compare == "max":
        return all(v <= target.tolerance for v in values)
    if target.compare == "range":
        low, high = reference
        return all(low <= v <= high for v in values)
    refs = _components(reference)
    if len(refs) == 1:
        refs = refs * len(values)
    if target.compare == "abs":
        return all(abs(v - r) <= target.tolerance for v, r in zip(values, refs))
    return all(abs(v - r) <= target.tolerance * abs(r) for v, r in zip(values, refs))  # "rel"


def _badness(target: Target, value, reference) -> float:
    """How far a snapshot's value is from passing (to pick the worst one to show)."""
    values = _components(value)
    if target.compare == "max":
        return max(values)
    if target.compare == "range":
        low, high = reference
        return max(max(low - v, v - high) for v in values)
    refs = _components(reference)
    refs = refs * len(values) if len(refs) == 1 else refs
    return max(abs(v - r) for v, r in zip(values, refs))


def judge(target: Target, value, reference) -> Verdict:
    """Whether ``value`` (the figure) meets ``target`` against ``reference``."""
    if target.compare == "falls":
        values = _components(value)
        return Verdict(all(a > b for a, b in zip(values, values[1:])), value)
    if target.every:
        values = list(value)
        if not values:
            return Verdict(False, None, "no snapshot to judge")
        failing = [v for v in values if not _meets(target, v, reference)]
        worst = max(values, key=lambda v: _badness(target, v, reference))
        detail = f"{len(failing)} of {len(values)} snapshots miss it" if failing else \
            f"all {len(values)} snapshots"
        return Verdict(not failing, worst, detail)
    return Verdict(_meets(target, value, reference), value)


def format_value(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(format_value(v) for v in value) + ")"
    return f"{float(value):.5g}"

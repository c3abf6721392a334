"""The one flat table of runtime parameters, and its checks.

Every parameter has a type, a unit, a default, an allowed range (or set of choices) and a one-line doc.
A case may override defaults (``solver/cases/<case>.py: DEFAULTS``) and declares which case-only
parameters it takes. ``resolve`` is the single gate: the CLI, TOML files and the job service all go
through it, so the rules and messages are the same everywhere. Unknown keys and out-of-range values
raise :class:`ParameterError` before anything runs.

This module imports nothing heavy (no numba, no mpi4py): the job service uses it directly.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

AUTO = "auto"


class ParameterError(ValueError):
    """A parameter was unknown, of the wrong type, or out of range.

    ``key``, ``value`` and ``allowed`` say which, with what, and what would have been accepted.
    """

    def __init__(self, key: str, value: Any, allowed: str, problem: str = "invalid value"):
        self.key, self.value, self.allowed, self.problem = key, value, allowed, problem
        super().__init__(f"parameter '{key}': {problem} {value!r}; allowed: {allowed}")


@dataclass(frozen=True)
class Param:
    name: str
    type: type
    default: Any
    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[str, ...] = ()
    auto: bool = False  # accepts the string "auto": computed from the others at start-up
    cases: tuple[str, ...] = ()  # empty: every case

    def allowed(self) -> str:
        if self.choices:
            text = "one of " + ", ".join(self.choices)
        elif self.type is bool:
            text = "true or false"
        else:
            lo = "-inf" if self.low is None else _fmt(self.low)
            hi = "inf" if self.high is None else _fmt(self.high)
            left = "(" if (self.low_open or self.low is None) else "["
            right = ")" if self.high is None else "]"
            text = f"{self.type.__name__} in {left}{lo}, {hi}{right}"
        return text + (" or 'auto'" if self.auto else "")

    def check(self, value: Any) -> Any:
        """Return ``value`` as this parameter's type, or raise ParameterError."""
        if self.auto and value == AUTO:
            return AUTO
        value = self._typed(value)
        if self.choices and value not in self.choices:
            raise ParameterError(self.name, value, self.allowed())
        if self.type in (int, float):
            if not math.isfinite(value):
                raise ParameterError(self.name, value, self.allowed())
            if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
                raise ParameterError(self.name, value, self.allowed(), "out of range:")
            if self.high is not None and value > self.high:
                raise ParameterError(self.name, value, self.allowed(), "out of range:")
        return value

    def _typed(self, value: Any) -> Any:
        wrong = ParameterError(self.name, value, self.allowed(), f"expected {self.type.__name__}, got")
        if isinstance(value, bool) and self.type is not bool:
            raise wrong
        if self.type is float and isinstance(value, (int, float)):
            return float(value)
        if isinstance(value, self.type):
            return value
        raise wrong

    def parse(self, text: str) -> Any:
        """Convert a command-line string (``--set key=text``) to this parameter's type."""
        text = text.strip()
        if self.auto and text == AUTO:
            return AUTO
        try:
            if self.type is bool:
                lowered = text.lower()
                if lowered not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError
                return lowered in ("true", "1", "yes")
            if self.type is int:
                as_float = float(text)
                if as_float != int(as_float):
                    raise ValueError
                return int(as_float)
            return self.type(text)
        except ValueError:
            raise ParameterError(self.name, text, self.allowed(),
                                 f"expected {self.type.__name__}, got") from None

    def describe(self) -> dict:
        return {"name": self.name, "type": self.type.__name__, "unit": self.unit,
                "default": self.default, "allowed": self.allowed(), "doc": self.doc,
                "low": self.low, "high": self.high, "choices": list(self.choices)}


def _fmt(x: float) -> str:
    return f"{x:g}"


_INF = None
TABLE: tuple[Param, ...] = (
    # physics and geometry
    Param("length", float, 1e-3, "m", "side of the cavity / width of the channel", 0.0, _INF, True),
    Param("nu", float, 1e-6, "m^2/s", "kinematic viscosity", 0.0, _INF, True),
    Param("rho0", float, 1000.0, "kg/m^3", "reference density of the fluid", 0.0, _INF, True),
    Param("lid_velocity", float, 1e-3, "m/s", "velocity of the lid along +x", cases=("cavity",)),
    Param("body_force", float, 2e-4, "m/s^2", "body force per unit mass along +x",
          cases=("poiseuille",)),
    # resolution and run length
    Param("resolution", int, 40, "1", "fluid particles across `length`", 4, 2000),
    Param("periodic_particles", int, 20, "1", "fluid particles along the periodic x direction",
          4, 100000, cases=("poiseuille",)),
    Param("t_end", float, 1.0, "s", "simulated time to run to", 0.0, _INF, True),
    Param("output_interval", float, 0.1, "s", "simulated time between snapshots", 0.0, _INF, True),
    Param("max_steps", int, 0, "1", "stop after this many steps (0: no limit)", 0, 10**9),
    Param("fields_resolution", int, 0, "1",
          "grid points across `length` in fields.nc (0: same as `resolution`)", 0, 2000),
    # numerics
    Param("sound_speed", float, AUTO, "m/s",
          "numerical sound speed c0; auto: the largest of Morris et al. (1997)'s criteria",
          0.0, _INF, True, auto=True),
    Param("cfl", float, 0.25, "1", "Courant number C_cfl of the acoustic time-step limit",
          0.0, 1.0, True),
    Param("kernel", str, "cubic_spline", "", "smoothing kernel",
          choices=("cubic_spline", "wendland_c2")),
    Param("h_over_dx", float, 1.3, "1", "smoothing length h0 over particle spacing dx", 0.8, 3.0),
    Param("density", str, "continuity", "", "density from the continuity equation or summation",
          choices=("continuity", "summation")),
    Param("viscosity", str, "laminar", "", "laminar (Morris 1997), artificial (Monaghan 1992) or both",
          choices=("laminar", "artificial", "both")),
    Param("alpha", float, 0.1, "1", "artificial viscosity coefficient (viscosity=artificial|both)",
          0.0, 10.0),
    Param("boundary", str, "dynamic", "", "dynamic boundary particles or a repulsive wall",
          choices=("dynamic", "repulsive")),
    Param("wall_velocity", str, "extrapolated", "",
          "wall velocity in the viscous term: extrapolated from the fluid or the prescribed one",
          choices=("extrapolated", "prescribed")),
    Param("wall_pressure", str, "continuity", "",
          "wall density: continuity (dynamic boundary) or extrapolated from the fluid (Adami 2012)",
          choices=("continuity", "extrapolated")),
    Param("shifting", float, 0.0, "1",
          "particle-shifting coefficient A (Skillen et al. 2013: dr = -A h |v| dt grad C); 0: off", 0.0, 1e5),
    Param("variable_h", bool, False, "", "per-particle h = h0 (rho0/rho)^(1/d) (paper eq. 6)"),
    Param("integrator", str, "midpoint", "",
          "second-order integrator: midpoint predictor-corrector (two force evaluations per step)",
          choices=("midpoint",)),
)

BY_NAME: dict[str, Param] = {p.name: p for p in TABLE}


def case_table(case: str) -> list[Param]:
    """The parameters of ``case`` with the case's own defaults."""
    from solver.cases import get_case

    module = get_case(case)
    rows = []
    for p in TABLE:
        if p.cases and case not in p.cases:
            continue
        if p.name in module.DEFAULTS:
            p = Param(**{**p.__dict__, "default": module.DEFAULTS[p.name]})
        rows.append(p)
    return rows


def resolve(case: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Check ``overrides`` (typed values) against ``case``'s table and return every parameter.

    Raises ParameterError for an unknown key (naming the keys the case does take), a wrong type or
    an out-of-range value. 'auto' values stay 'auto' here; the solver fills them in (see
    ``solver.setup``) and writes the resolved numbers into every output file.
    """
    rows = {p.name: p for p in case_table(case)}
    values = {name: p.default for name, p in rows.items()}
    for key, value in (overrides or {}).items():
        if key not in rows:
            raise ParameterError(key, value, "one of " + ", ".join(sorted(rows)), "unknown parameter;")
        values[key] = rows[key].check(value)
    _check_consistency(values)
    return values


def _check_consistency(values: dict[str, Any]) -> None:
    if values["output_interval"] > values["t_end"]:
        raise ParameterError("output_interval", values["output_interval"],
                             f"at most t_end = {values['t_end']:g} s")


def parse_assignments(case: str, assignments: list[str]) -> dict[str, Any]:
    """Turn ``["key=value", ...]`` from the command line into typed overrides."""
    rows = {p.name: p for p in case_table(case)}
    out: dict[str, Any] = {}
    for item in assignments:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep:
            raise ParameterError(item, item, "KEY=VALUE", "expected KEY=VALUE, got")
        if key not in rows:
            raise ParameterError(key, text, "one of " + ", ".join(sorted(rows)), "unknown parameter;")
        out[key] = rows[key].parse(text)
    return out


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a flat TOML table of parameters (a ``[parameters]`` table is also accepted)."""
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    if "parameters" in data and isinstance(data["parameters"], dict):
        data = data["parameters"]
    nested = [k for k, v in data.items() if isinstance(v, dict)]
    if nested:
        raise ParameterError(nested[0], data[nested[0]], "a flat table of KEY = VALUE",
                             "nested table not allowed:")
    return data


def format_table(case: str) -> str:
    """The table as `wcsph params CASE` prints it."""
    rows = case_table(case)
    head = ("name", "type", "unit", "default", "allowed", "doc")
    lines = [[p.name, p.type.__name__, p.unit or "-", f"{p.default}", p.allowed(), p.doc] for p in rows]
    widths = [max(len(str(r[i])) for r in [head, *lines]) for i in range(5)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {}"
    return "\n".join(fmt.format(*r) for r in [head, *lines])

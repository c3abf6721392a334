"""The benchmark cases. A case is a plain module with ``NAME``, ``DEFAULTS`` (overrides of the
parameter table), ``scales(params)`` (velocity, length and force scales for the sound-speed rule),
``layout(params, dx, layers)`` (the particles and the domain) and its reference data and figures."""
from importlib import import_module

CASE_NAMES = ("cavity", "poiseuille")


def get_case(name):
    if name not in CASE_NAMES:
        from solver.params import ParameterError

        raise ParameterError("case", name, "one of " + ", ".join(CASE_NAMES), "unknown case")
    return import_module(f"solver.cases.{name}")

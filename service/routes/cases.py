"""GET /cases: every case and its parameters (type, unit, default, range, doc), from the solver's table."""
from fastapi import APIRouter, HTTPException

from solver.cases import CASE_NAMES, get_case
from solver.params import case_table

router = APIRouter(prefix="/cases", tags=["cases"])


def describe(name: str) -> dict:
    doc = (get_case(name).__doc__ or "").strip().splitlines()
    return {"name": name, "doc": doc[0] if doc else "",
            "parameters": [p.describe() for p in case_table(name)]}


@router.get("")
def list_cases() -> dict:
    return {"cases": [describe(name) for name in CASE_NAMES]}


@router.get("/{name}")
def one_case(name: str) -> dict:
    if name not in CASE_NAMES:
        raise HTTPException(404, f"unknown case {name!r}; cases: {', '.join(CASE_NAMES)}")
    return describe(name)

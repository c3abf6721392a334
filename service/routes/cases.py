"""GET /cases: every registered case and its parameters (type, unit, default, range, doc), from the
solver's own table. Only registered cases (built-ins, WCSPH_CASES, the `wcsph.cases` entry points)."""
from fastapi import APIRouter, HTTPException

from solver.cases.registry import all_cases, get_case, names
from service.problems import responses
from solver.contract.errors import CaseError

router = APIRouter(prefix="/cases", tags=["cases"])


@router.get("")
def list_cases() -> dict:
    return {"cases": [case.describe() for case in all_cases()]}


@router.get("/{name}", responses=responses(404))
def one_case(name: str) -> dict:
    if name not in names():
        raise HTTPException(404, f"unknown case {name!r}; cases: {', '.join(names())}")
    try:
        return get_case(name, files=False).describe()
    except CaseError as exc:  # an operator's module that does not load
        raise HTTPException(500, str(exc)) from None

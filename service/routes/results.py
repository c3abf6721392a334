"""GET /jobs/{id}/results (the list) and GET /jobs/{id}/results/{name} (one file, NetCDF subsettable).

Only names on the whitelist below are ever served: the solver's outputs and its PNG plots. A name is
matched against it before any path is built, and the file must be a regular file directly in the
job's results folder (no links), so a request cannot reach anything else.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi.responses import FileResponse
from starlette.background import BackgroundTask

from jobs.job import Job
from jobs.store import Store
from service.deps import get_job, get_store
from service.netcdf_subset import SubsetError, subset_netcdf

router = APIRouter(prefix="/jobs", tags=["results"])

RESULT_NAME = re.compile(r"^(particles\.h5|fields\.nc|profiles\.nc|summary\.json|progress\.json"
                         r"|[A-Za-z0-9][A-Za-z0-9_-]{0,100}\.png)$")
MEDIA_TYPES = {".h5": "application/x-hdf5", ".nc": "application/x-netcdf",
               ".png": "image/png", ".json": "application/json"}


def result_files(results: Path) -> list[os.DirEntry]:
    try:
        entries = list(os.scandir(results))
    except FileNotFoundError:
        return []
    return sorted((e for e in entries if RESULT_NAME.fullmatch(e.name)
                   and e.is_file(follow_symlinks=False)), key=lambda e: e.name)


@router.get("/{job_id}/results", summary="The job's result files (so far)")
def list_results(job: Job = Depends(get_job), store: Store = Depends(get_store)) -> dict:
    entries = result_files(store.folder(job.id).results)
    return {"files": [{"name": e.name, "url": f"/jobs/{job.id}/results/{e.name}",
                       "size": e.stat(follow_symlinks=False).st_size} for e in entries]}


@router.get("/{job_id}/results/{name}", summary="Download one result file",
            response_class=FileResponse,
            responses={200: {"content": {t: {} for t in MEDIA_TYPES.values()}}})
def download(name: str, job: Job = Depends(get_job), store: Store = Depends(get_store),
             vars: str | None = Query(None, description="NetCDF only: comma-separated variables"),
             t0: float | None = Query(None, description="NetCDF only: first time, s"),
             t1: float | None = Query(None, description="NetCDF only: last time, s")) -> FileResponse:
    if not RESULT_NAME.fullmatch(name):
        raise HTTPException(404, f"no result named {name!r}: results are particles.h5, fields.nc, "
                                 "profiles.nc, summary.json, progress.json and *.png plots")
    path = store.folder(job.id).results / name
    if not path.is_file() or path.is_symlink():
        raise HTTPException(404, f"job {job.id} has no {name} (yet)")
    media_type = MEDIA_TYPES[path.suffix]
    subsetting = vars is not None or t0 is not None or t1 is not None
    if not subsetting:
        return FileResponse(path, media_type=media_type, filename=name)
    if path.suffix != ".nc":
        raise HTTPException(422, "vars, t0 and t1 apply to NetCDF results (*.nc) only")
    try:
        subset = subset_netcdf(path, _variables(vars), t0, t1)
    except SubsetError as exc:
        raise HTTPException(422, str(exc)) from None
    return FileResponse(subset, media_type=media_type, filename=name,
                        background=BackgroundTask(os.unlink, subset))


def _variables(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [v.strip() for v in text.split(",") if v.strip()]
    if not names:
        raise HTTPException(422, "vars: give at least one variable name")
    return names

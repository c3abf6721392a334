"""GET /jobs/{id}/events: Server-Sent Events with the job's progress and state changes.

Event ``state``: {id, state, reason, exit_code}; event ``progress``: the job's progress.json plus
``fraction``. The stream ends after the job's terminal ``state`` event; a comment line every 15 s
keeps proxies from closing an idle stream.
"""
from __future__ import annotations

import asyncio
import json
import time

from fastapi import APIRouter, Depends
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from jobs.job import Job
from jobs.progress import read_progress
from jobs.store import Store
from service.deps import get_job, get_store

router = APIRouter(prefix="/jobs", tags=["events"])

POLL_SECONDS = 0.25
KEEPALIVE_SECONDS = 15.0


@router.get("/{job_id}/events", summary="Progress and state changes as Server-Sent Events",
            response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {}}}})
async def events(job: Job = Depends(get_job), store: Store = Depends(get_store)) -> StreamingResponse:
    return StreamingResponse(stream(job.id, store), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


async def stream(job_id: str, store: Store):
    last_state = last_progress = None
    last_sent = time.monotonic()
    while True:
        job = await run_in_threadpool(store.get, job_id)
        progress = await run_in_threadpool(read_progress, store.folder(job_id).progress)
        out = []
        if job.state != last_state:
            out.append(_event("state", {"id": job.id, "state": job.state.value, "reason": job.reason,
                                        "exit_code": job.exit_code}))
        if progress is not None and progress != last_progress:
            out.append(_event("progress", {"id": job.id, **progress.to_dict()}))
        if job.state.terminal:
            out.reverse()  # the final progress first: the terminal state is the last event
        if not out and time.monotonic() - last_sent > KEEPALIVE_SECONDS:
            out.append(": keep-alive\n\n")
        for chunk in out:
            yield chunk
            last_sent = time.monotonic()
        last_state, last_progress = job.state, progress
        if job.state.terminal:
            return
        await asyncio.sleep(POLL_SECONDS)


def _event(name: str, data: dict) -> str:
    return f"event: {name}\ndata: {json.dumps(data)}\n\n"

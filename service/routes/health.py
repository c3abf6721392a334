"""GET /health: always open (no token), for load balancers and container health checks."""
from fastapi import APIRouter, Depends

from jobs.queue import JobQueue
from service.deps import get_queue

router = APIRouter(tags=["health"])


@router.get("/health")
def health(queue: JobQueue = Depends(get_queue)) -> dict:
    return {"status": "ok", "running": queue.running_count(), "max_concurrent": queue.max_concurrent}

"""Routes for operators and orchestrators: liveness ``/healthz``, readiness ``/readyz`` and
the Prometheus ``/metrics`` (always open: no token)."""

from __future__ import annotations

from fastapi import APIRouter, status
from fastapi.responses import JSONResponse, Response

from services import schemas as s
from services.api.deps import MetricsDep, PlansDep, StorageDep

router = APIRouter(tags=["operations"])


@router.get("/healthz")
async def healthz() -> dict:
    """Liveness: the process serves requests (on the event loop itself: no thread, no
    database, nothing a running plan holds)."""
    return {"status": "ok"}


@router.get("/readyz", response_model=s.ReadyResponse,
            responses={503: {"model": s.ReadyResponse, "description": "a dependency is not ready"}})
def readyz(storage: StorageDep, runner: PlansDep) -> JSONResponse:
    """Readiness: the database answers and the simulation backend can run a batch (a Ray
    cluster answers at its address, or the policy is fallback-local)."""
    checks = {"database": storage.ping(), "backend": bool(runner.executor.ready())}
    ready = all(checks.values())
    body = s.ReadyResponse(ready=ready, checks=checks)
    return JSONResponse(body.model_dump(), status_code=status.HTTP_200_OK if ready else status.HTTP_503_SERVICE_UNAVAILABLE)


@router.get("/metrics", response_class=Response)
def metrics(m: MetricsDep) -> Response:
    """Prometheus text exposition."""
    return Response(m.exposition(), media_type=m.content_type)

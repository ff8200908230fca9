"""Routes of plans (SPEC §8): ``POST /v1/plans``, ``GET /v1/plans/{plan_id}`` and a table's
latest suggestions, ``GET /v1/tables/{table_id}/suggestions``."""

from __future__ import annotations

import asyncio
import uuid
from typing import Annotated

from fastapi import APIRouter, Depends, Header, HTTPException, status
from fastapi import Path as PathParam
from fastapi.encoders import jsonable_encoder
from fastapi.responses import JSONResponse, Response
from starlette.concurrency import run_in_threadpool

from services import schemas as s
from services.api.deps import V1, BackendDep, PlansDep, SettingsDep, StorageDep
from services.api.errors import retry
from services.auth import require_read, require_write
from services.convert import game_from_wire, plan_status_out
from services.opponents import opponent_model
from services.plans import PlanBusy
from services.storage import PLAN_DONE, PLAN_RUNNING, StoredPlan

router = APIRouter(prefix=V1, tags=["plans"])
PLAN_ID_PATTERN = r"^[0-9a-f]{32}$"
BACKEND_RETRY_AFTER_S = 5  # Retry-After of a 503 while the simulation backend is not ready
TableId = Annotated[str, PathParam(pattern=s.ID_PATTERN, description="the physical table (robot)")]


@router.post(
    "/plans",
    response_model=s.PlanOut,
    dependencies=[Depends(require_write)],
    responses={
        202: {"model": s.PlanStatusOut, "description": "accepted, still running: poll the Location"},
        429: {"description": "every plan slot is busy: retry after Retry-After seconds"},
        500: {"model": s.PlanStatusOut, "description": "the planner failed"},
        503: {"description": "the simulation backend is not ready: retry after Retry-After seconds"},
    },
)
async def create_plan(
    body: s.PlanRequest,
    settings: SettingsDep,
    storage: StorageDep,
    backend: BackendDep,
    runner: PlansDep,
    prefer: Annotated[str | None, Header(description="`respond-async`: answer 202 at once")] = None,
) -> Response:
    """Plan the robot's stroke for a table state (SPEC §8).

    Quick plans answer 200 with the plan: those whose ``options.time_budget_s`` is at
    most the service's ``sync_plan_max_s`` (15 s by default).  Longer ones, or any with
    ``Prefer: respond-async``, answer 202 with the plan id and a Location to poll; so
    does a quick plan still running ``plan_grace_s`` past its budget.  With every plan
    slot busy: 429 and Retry-After.  Every accepted plan is stored."""
    game = game_from_wire(body.state, settings.table)  # 422 before anything runs
    if not await run_in_threadpool(backend.ready):
        return retry(status.HTTP_503_SERVICE_UNAVAILABLE, "the simulation backend is not ready", BACKEND_RETRY_AFTER_S)
    human = await run_in_threadpool(opponent_model, storage, body.options.opponent_id)
    plan_id = uuid.uuid4().hex
    try:
        future = await run_in_threadpool(runner.submit, plan_id, body, game, human)
    except PlanBusy as busy:
        return retry(status.HTTP_429_TOO_MANY_REQUESTS, str(busy), busy.retry_after)
    budget = body.options.time_budget_s
    if budget <= settings.sync_plan_max_s and "respond-async" not in (prefer or "").lower():
        try:
            stored = await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(future)), budget + settings.plan_grace_s)
        except TimeoutError:
            pass
        else:
            return _plan_answer(stored)
    pending = await run_in_threadpool(storage.get_plan, plan_id)
    return _plan_answer(pending, location=f"{V1}/plans/{plan_id}", retry_after=max(1, min(5, round(budget / 4))))


@router.get(
    "/plans/{plan_id}",
    response_model=s.PlanOut,
    dependencies=[Depends(require_read)],
    responses={202: {"model": s.PlanStatusOut, "description": "still running"},
               500: {"model": s.PlanStatusOut, "description": "the plan failed"}},
)
def get_plan(plan_id: Annotated[str, PathParam(pattern=PLAN_ID_PATTERN)], storage: StorageDep) -> Response:
    """A plan: 200 with the plan once done, 202 while running, 500 if it failed."""
    stored = storage.get_plan(plan_id)
    if stored is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no plan {plan_id!r}")
    return _plan_answer(stored, location=f"{V1}/plans/{plan_id}")


@router.get("/tables/{table_id}/suggestions", response_model=s.SuggestionsOut, dependencies=[Depends(require_read)])
def table_suggestions(table_id: TableId, storage: StorageDep) -> s.SuggestionsOut:
    """The latest finished plan of a table and its ranked alternatives (best Q first)."""
    stored = storage.latest_plan(table_id)
    if stored is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no finished plan for table {table_id!r}")
    plan = s.PlanOut.model_validate(stored.response, strict=False)
    return s.SuggestionsOut(table_id=table_id, plan_id=plan.plan_id, created_at=plan.created_at,
                            chosen=plan.suggestions[0], suggestions=plan.suggestions)


def _plan_answer(stored: StoredPlan, location: str | None = None, retry_after: int = 1) -> JSONResponse:
    """200 with the plan when done; 202 (Retry-After, Location) while running; 500 if failed."""
    if stored.status == PLAN_DONE:
        return JSONResponse(stored.response)
    body = jsonable_encoder(plan_status_out(stored))
    if stored.status == PLAN_RUNNING:
        headers = {"Retry-After": str(retry_after)} | ({"Location": location} if location else {})
        return JSONResponse(body, status_code=status.HTTP_202_ACCEPTED, headers=headers)
    return JSONResponse(body, status_code=status.HTTP_500_INTERNAL_SERVER_ERROR)

"""The planning service: ``create_app(settings)`` builds the FastAPI app (SPEC §8 on the
wire; GitHub issue 6).

The lifespan owns what lives as long as the process: the SQLite repository and the
simulation backend (and, with the bridge, the Zenoh session).  Nothing happens at import.

Routes: the versioned API under /v1, probes (/healthz, /readyz), /metrics, the OpenAPI
page at /docs, and the operator dashboard at / (static files from services/dashboard/).
"""

from __future__ import annotations

import asyncio
import uuid
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Annotated

from fastapi import Depends, FastAPI, Header, HTTPException, Query, Request, status
from fastapi import Path as PathParam
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from physics import rack, simulate
from physics.table import Table
from planner.human_model import HumanModel
from services import schemas as s
from services.auth import require_read, require_write
from services.metrics import Metrics, MetricsMiddleware
from services.opponents import NothingToFit, fit_opponent
from services.plans import PlanBusy, PlanRunner, plan_status_out
from services.settings import Settings
from services.storage import (
    PLAN_DONE,
    PLAN_RUNNING,
    ObservationConflict,
    Storage,
    StoredObservation,
    StoredPlan,
)
from workers.backend import SimulationBackend
from workers.select import make_backend

V1 = "/v1"  # the API version prefix
READ = [Depends(require_read)]
WRITE = [Depends(require_write)]
DASHBOARD_DIR = Path(__file__).resolve().parent / "dashboard"
OpponentId = Annotated[str, PathParam(pattern=s.ID_PATTERN, description="the human player's id")]
TableId = Annotated[str, PathParam(pattern=s.ID_PATTERN, description="the physical table (robot)")]
PLAN_ID_PATTERN = r"^[0-9a-f]{32}$"
BACKEND_RETRY_AFTER_S = 5  # Retry-After of a 503 while the simulation backend is not ready


def backend_for(settings: Settings) -> SimulationBackend:
    """The simulation backend the settings ask for (workers.select: one place decides)."""
    return make_backend(settings.backend, address=settings.ray_address, num_cpus=settings.ray_num_cpus,
                        policy=settings.backend_policy)


def create_app(settings: Settings) -> FastAPI:
    """The service for ``settings``; the database opens when the app starts (lifespan)."""
    metrics = Metrics()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        backend = backend_for(settings)
        storage = Storage.open(settings.database_path)
        storage.fail_unfinished_plans()  # left running by a process that was stopped
        plans = PlanRunner(settings.max_concurrent_plans, storage, metrics, backend)
        app.state.storage, app.state.backend, app.state.plans = storage, backend, plans
        try:
            yield
        finally:
            plans.close(settings.shutdown_grace_s)
            backend.close()
            storage.close()

    app = FastAPI(
        title="robopool",
        summary="Planning service for a pool-playing robot facing a human at eight-ball",
        version="0.1.0",
        lifespan=lifespan,
        docs_url="/docs",
    )
    app.state.settings = settings
    app.state.metrics = metrics
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    app.add_middleware(MetricsMiddleware, metrics=metrics)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(s.FieldError, _field_error)
    _add_api(app)
    _add_operations(app)
    _add_dashboard(app)
    return app


def app_from_env() -> FastAPI:
    """Factory for ``uvicorn --factory services.app:app_from_env``: settings from ROBOPOOL_*."""
    return create_app(Settings())


# ---------------------------------------------------------------- /v1


def _storage(request: Request) -> Storage:
    return request.app.state.storage


def _settings(request: Request) -> Settings:
    return request.app.state.settings


StorageDep = Annotated[Storage, Depends(_storage)]
SettingsDep = Annotated[Settings, Depends(_settings)]


def _add_api(app: FastAPI) -> None:
    """The /v1 routes (declared with their full paths, so route templates are exact labels)."""

    @app.post(V1 + "/simulate", response_model=s.SimulateResponse, tags=["simulation"], dependencies=READ)
    def simulate_stroke(body: s.SimulateRequest, request: Request, settings: SettingsDep) -> s.SimulateResponse:
        """Simulate one stroke on a table state: what it pocketed, what it hit, where the
        balls stop, the events, and the balls' sampled paths for drawing."""
        table, state = s.table_state_from(body.state, settings.table)
        stroke = s.stroke_from(body.stroke)
        result = simulate(table, state, stroke, record=True)
        request.app.state.metrics.simulations.inc()
        return s.simulate_out(table, state, result, body.trajectory_dt)

    @app.get(V1 + "/rack", response_model=s.GameStateIn, tags=["simulation"], dependencies=READ)
    def random_rack(
        settings: SettingsDep,
        seed: Annotated[int, Query(ge=0, le=2**32 - 1, description="rack seed: same seed, same rack")] = 0,
        table: Annotated[str | None, Query(description="table preset; default: the service's")] = None,
    ) -> s.GameStateIn:
        """A legal random eight-ball rack, the cue ball behind the head string, ready to break."""
        t = _preset(table or settings.table)
        return s.game_state_out(t, rack(t, seed=seed), groups=["open", "open"], to_move=0, is_break=True)

    @app.get(V1 + "/geometry", response_model=s.GeometryResponse, tags=["simulation"], dependencies=READ)
    def table_geometry(
        settings: SettingsDep,
        table: Annotated[str | None, Query(description="table preset; default: the service's")] = None,
    ) -> s.GeometryResponse:
        """Cushions, jaws and pockets of a table preset (what the dashboard draws)."""
        return s.geometry_out(_preset(table or settings.table))

    @app.post(
        V1 + "/opponents/{opponent_id}/observations",
        response_model=s.ObservationOut,
        status_code=status.HTTP_201_CREATED,
        tags=["opponents"],
        dependencies=WRITE,
        responses={200: {"model": s.ObservationOut, "description": "already stored (same id, same body)"},
                   409: {"description": "the observation id already holds a different body"}},
    )
    def add_observation(
        opponent_id: OpponentId, body: s.ObservationIn, storage: StorageDep, settings: SettingsDep
    ) -> JSONResponse:
        """Record a human stroke seen at the table.  Idempotent by ``observation_id``: the
        same id with the same body answers 200 with the stored record; with a different
        body, 409.  Acknowledged means committed to disk."""
        s.observation_check(body, settings.table)
        try:
            stored, created = storage.put_observation(opponent_id, body.observation_id, body.model_dump(mode="json"))
        except ObservationConflict as err:
            raise HTTPException(
                status.HTTP_409_CONFLICT,
                f"observation {body.observation_id!r} of opponent {opponent_id!r} already exists with a different body",
            ) from err
        code = status.HTTP_201_CREATED if created else status.HTTP_200_OK
        return JSONResponse(jsonable_encoder(_observation_out(stored)), status_code=code)

    @app.get(V1 + "/opponents/{opponent_id}/observations/{observation_id}", response_model=s.ObservationOut, tags=["opponents"], dependencies=READ)
    def get_observation(opponent_id: OpponentId, observation_id: str, storage: StorageDep) -> s.ObservationOut:
        """One stored observation."""
        stored = storage.get_observation(opponent_id, observation_id)
        if stored is None:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no observation {observation_id!r} for opponent {opponent_id!r}")
        return _observation_out(stored)

    @app.get(V1 + "/opponents/{opponent_id}", response_model=s.OpponentOut, tags=["opponents"], dependencies=READ)
    def get_opponent(opponent_id: OpponentId, storage: StorageDep) -> s.OpponentOut:
        """The opponent's fitted human model, or the shipped default model (SPEC §7) while
        none is fitted; with the number of observations stored for the opponent."""
        n = storage.count_observations(opponent_id)
        fitted = storage.get_opponent_model(opponent_id)
        if fitted is None:
            return s.OpponentOut(opponent_id=opponent_id, source="default", fitted_at=None, n_observations=n,
                                 model=s.human_model_out(HumanModel()))
        return s.OpponentOut(opponent_id=opponent_id, source="fitted", fitted_at=fitted.fitted_at, n_observations=n,
                             model=fitted.model["model"], fit=fitted.model.get("fit"))



    @app.post(
        V1 + "/opponents/{opponent_id}/fit",
        response_model=s.OpponentOut,
        tags=["opponents"],
        dependencies=WRITE,
        responses={422: {"description": "no stored observation of the opponent is a pot"}},
    )
    def fit_opponent_model(opponent_id: OpponentId, request: Request, storage: StorageDep, settings: SettingsDep) -> s.OpponentOut:
        """Fit the opponent's human model (fp and γh, SPEC §7) from every observation stored
        for them, store it, and use it in the plans that name this opponent from now on.
        The answer carries the fit's report: strokes used, Pearson's r per difficulty
        measure, the γh likelihood curve."""
        observations = storage.list_observations(opponent_id)
        try:
            model, report = fit_opponent(opponent_id, observations, request.app.state.backend, settings.table)
        except NothingToFit as err:
            raise s.FieldError(("path", "opponent_id"), str(err)) from None
        stored = storage.save_opponent_model(opponent_id, {"model": s.human_model_out(model).model_dump(), "fit": report})
        return s.OpponentOut(opponent_id=opponent_id, source="fitted", fitted_at=stored.fitted_at,
                             n_observations=len(observations), model=stored.model["model"], fit=report)

    _add_plans(app)


def _add_plans(app: FastAPI) -> None:
    """POST /v1/plans, GET /v1/plans/{plan_id}, GET /v1/tables/{table_id}/suggestions."""

    @app.post(
        V1 + "/plans",
        response_model=s.PlanResponse,
        tags=["plans"],
        dependencies=WRITE,
        responses={
            202: {"model": s.PlanStatusOut, "description": "accepted, still running: poll the Location"},
            429: {"description": "every plan slot is busy: retry after Retry-After seconds"},
            500: {"model": s.PlanStatusOut, "description": "the planner failed"},
            503: {"description": "the simulation backend is not ready: retry after Retry-After seconds"},
        },
    )
    async def create_plan(
        body: s.PlanRequest,
        request: Request,
        prefer: Annotated[str | None, Header(description="`respond-async`: answer 202 at once")] = None,
    ) -> Response:
        """Plan the robot's stroke for a table state (SPEC §8).

        Quick plans answer 200 with the plan: those whose ``options.time_budget_s`` is at
        most the service's ``sync_plan_max_s`` (15 s by default).  Longer ones, or any with
        ``Prefer: respond-async``, answer 202 with the plan id and a Location to poll; so
        does a quick plan still running ``plan_grace_s`` past its budget.  With every plan
        slot busy: 429 and Retry-After.  Every accepted plan is stored."""
        settings: Settings = request.app.state.settings
        runner: PlanRunner = request.app.state.plans
        game = s.game_input_from(body.state, settings.table)  # 422 before anything runs
        if not await run_in_threadpool(request.app.state.backend.ready):
            return _retry(status.HTTP_503_SERVICE_UNAVAILABLE, "the simulation backend is not ready", BACKEND_RETRY_AFTER_S)
        human = await run_in_threadpool(opponent_model, request.app.state.storage, body.options.opponent_id)
        plan_id = uuid.uuid4().hex
        try:
            future = await run_in_threadpool(runner.submit, plan_id, body, game, human)
        except PlanBusy as busy:
            return _retry(status.HTTP_429_TOO_MANY_REQUESTS, str(busy), busy.retry_after)
        budget = body.options.time_budget_s
        if budget <= settings.sync_plan_max_s and "respond-async" not in (prefer or "").lower():
            try:
                stored = await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(future)), budget + settings.plan_grace_s)
            except TimeoutError:
                pass
            else:
                return _plan_answer(stored)
        pending = await run_in_threadpool(request.app.state.storage.get_plan, plan_id)
        return _plan_answer(pending, location=f"{V1}/plans/{plan_id}", retry_after=max(1, min(5, round(budget / 4))))

    @app.get(
        V1 + "/plans/{plan_id}",
        response_model=s.PlanResponse,
        tags=["plans"],
        dependencies=READ,
        responses={202: {"model": s.PlanStatusOut, "description": "still running"},
                   500: {"model": s.PlanStatusOut, "description": "the plan failed"}},
    )
    def get_plan(plan_id: Annotated[str, PathParam(pattern=PLAN_ID_PATTERN)], storage: StorageDep) -> Response:
        """A plan: 200 with the plan once done, 202 while running, 500 if it failed."""
        stored = storage.get_plan(plan_id)
        if stored is None:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no plan {plan_id!r}")
        return _plan_answer(stored, location=f"{V1}/plans/{plan_id}")

    @app.get(V1 + "/tables/{table_id}/suggestions", response_model=s.SuggestionsOut, tags=["plans"], dependencies=READ)
    def table_suggestions(table_id: TableId, storage: StorageDep) -> s.SuggestionsOut:
        """The latest finished plan of a table and its ranked alternatives (best Q first)."""
        stored = storage.latest_plan(table_id)
        if stored is None:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no finished plan for table {table_id!r}")
        plan = s.PlanResponse.model_validate(stored.response, strict=False)
        return s.SuggestionsOut(table_id=table_id, plan_id=plan.plan_id, created_at=plan.created_at,
                                chosen=plan.suggestions[0], suggestions=plan.suggestions)


def opponent_model(storage: Storage, opponent_id: str | None) -> HumanModel:
    """The human model a plan uses for ``opponent_id``: its fitted model, else the default."""
    fitted = None if opponent_id is None else storage.get_opponent_model(opponent_id)
    if fitted is None:
        return HumanModel()
    return s.human_model_from(s.HumanModelWire.model_validate(fitted.model["model"]))


def _plan_answer(stored: StoredPlan, location: str | None = None, retry_after: int = 1) -> JSONResponse:
    """200 with the plan when done; 202 (Retry-After, Location) while running; 500 if failed."""
    if stored.status == PLAN_DONE:
        return JSONResponse(stored.response)
    body = jsonable_encoder(plan_status_out(stored))
    if stored.status == PLAN_RUNNING:
        headers = {"Retry-After": str(retry_after)} | ({"Location": location} if location else {})
        return JSONResponse(body, status_code=status.HTTP_202_ACCEPTED, headers=headers)
    return JSONResponse(body, status_code=status.HTTP_500_INTERNAL_SERVER_ERROR)


def _retry(code: int, detail: str, seconds: int) -> JSONResponse:
    return JSONResponse({"detail": detail}, status_code=code, headers={"Retry-After": str(seconds)})


def _observation_out(stored: StoredObservation) -> s.ObservationOut:
    return s.ObservationOut(
        opponent_id=stored.opponent_id,
        observation_id=stored.observation_id,
        received_at=stored.received_at,
        observation=s.ObservationIn.model_validate(stored.body),
    )


def _preset(name: str) -> Table:
    try:
        return Table.preset(name)
    except ValueError as err:
        raise s.FieldError(("query", "table"), str(err)) from None


# ---------------------------------------------------------------- probes, metrics, dashboard


def _add_operations(app: FastAPI) -> None:
    @app.get("/healthz", tags=["operations"])
    def healthz() -> dict:
        """Liveness: the process serves requests."""
        return {"status": "ok"}

    @app.get("/readyz", response_model=s.ReadyResponse, tags=["operations"],
             responses={503: {"model": s.ReadyResponse, "description": "a dependency is not ready"}})
    def readyz(request: Request) -> JSONResponse:
        """Readiness: the database answers and the simulation backend can run a batch."""
        checks = {"database": request.app.state.storage.ping(), "backend": bool(request.app.state.backend.ready())}
        ready = all(checks.values())
        body = s.ReadyResponse(ready=ready, checks=checks)
        return JSONResponse(body.model_dump(), status_code=status.HTTP_200_OK if ready else status.HTTP_503_SERVICE_UNAVAILABLE)

    @app.get("/metrics", tags=["operations"], response_class=Response)
    def metrics(request: Request) -> Response:
        """Prometheus text exposition."""
        m: Metrics = request.app.state.metrics
        return Response(m.exposition(), media_type=m.content_type)


def _add_dashboard(app: FastAPI) -> None:
    @app.get("/", include_in_schema=False)
    def dashboard() -> FileResponse:
        return FileResponse(DASHBOARD_DIR / "index.html")

    app.mount("/dashboard", StaticFiles(directory=DASHBOARD_DIR), name="dashboard")


# ---------------------------------------------------------------- errors and limits


def _error_item(err: dict) -> dict:
    """An error entry without the offending input (it may be large, or NaN, which JSON
    cannot carry)."""
    return {"type": err["type"], "loc": list(err["loc"]), "msg": err["msg"]}


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    return JSONResponse({"detail": [_error_item(e) for e in exc.errors()]}, status_code=422)


async def _field_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, s.FieldError)
    loc = list(exc.loc) if exc.loc and exc.loc[0] in ("query", "path") else ["body", *exc.loc]
    return JSONResponse({"detail": [{"type": "value_error", "loc": loc, "msg": exc.msg}]}, status_code=422)


class BodyLimitMiddleware:
    """Refuse request bodies above ``max_bytes`` with 413: at once from Content-Length, or
    while reading a chunked body (the endpoint then never sees it)."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            await JSONResponse({"detail": self._message()}, status_code=413)(scope, receive, send)
            return
        seen = 0

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    raise HTTPException(413, self._message())
            return message

        await self.app(scope, limited_receive, send)

    def _message(self) -> str:
        return f"request body larger than {self.max_bytes} bytes (ROBOPOOL_MAX_BODY_BYTES)"

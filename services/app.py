"""The planning service: ``create_app(settings)`` builds the FastAPI app (SPEC §8 on the
wire; GitHub issue 6).

The lifespan owns what lives as long as the process: the SQLite repository and the
simulation backend (and, with the bridge, the Zenoh session).  Nothing happens at import.

Routes (``services.api``, one router per resource): the versioned API under /v1, probes
(/healthz, /readyz), /metrics, the OpenAPI page at /docs, and the operator dashboard at /.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from planner.simulation import SimulationBackend
from services.api import operations, opponents, plans, simulation
from services.api.dashboard import add_dashboard
from services.api.errors import BodyLimitMiddleware, add_error_handlers
from services.metrics import Metrics, MetricsMiddleware
from services.plans import PlanRunner
from services.settings import Settings
from services.storage import Storage
from workers import make_backend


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
        runner = PlanRunner(settings.max_concurrent_plans, storage, metrics, backend)
        app.state.storage, app.state.backend, app.state.plans = storage, backend, runner
        try:
            yield
        finally:
            runner.close(settings.shutdown_grace_s)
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
    add_error_handlers(app)
    for router in (simulation.router, opponents.router, plans.router, operations.router):
        app.include_router(router)
    add_dashboard(app)
    return app


def app_from_env() -> FastAPI:
    """Factory for ``uvicorn --factory services.app:app_from_env``: settings from ROBOPOOL_*."""
    return create_app(Settings())

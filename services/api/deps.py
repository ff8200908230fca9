"""The typed FastAPI dependencies of the routes: what the app's lifespan owns (settings,
storage, simulation backend, plan runner, metrics), read from ``app.state`` in one place.

``create_app`` sets ``app.state.settings`` and ``.metrics`` when it builds the app and the
lifespan sets ``.storage``, ``.backend`` and ``.plans`` when it starts; a test may replace
any of them on ``app.state`` and every route sees the replacement.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from planner.simulation import SimulationBackend
from services.metrics import Metrics
from services.plans import PlanRunner
from services.settings import Settings
from services.storage import Storage

V1 = "/v1"  # the API version prefix


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_storage(request: Request) -> Storage:
    return request.app.state.storage


def get_backend(request: Request) -> SimulationBackend:
    return request.app.state.backend


def get_plans(request: Request) -> PlanRunner:
    return request.app.state.plans


def get_metrics(request: Request) -> Metrics:
    return request.app.state.metrics


SettingsDep = Annotated[Settings, Depends(get_settings)]
StorageDep = Annotated[Storage, Depends(get_storage)]
BackendDep = Annotated[SimulationBackend, Depends(get_backend)]
PlansDep = Annotated[PlanRunner, Depends(get_plans)]
MetricsDep = Annotated[Metrics, Depends(get_metrics)]

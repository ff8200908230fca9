"""The typed FastAPI dependencies of the routes: what the app's lifespan owns (settings,
storage, plan runner — and through it where plans and fits run —, opponents' models, metrics,
plan events),
read from ``app.state`` in one place.

``create_app`` sets ``app.state.settings``, ``.metrics`` and ``.events`` when it builds the
app and the lifespan sets ``.storage``, ``.plans`` and ``.opponents`` when it starts; a test may replace
any of them on ``app.state`` and every route sees the replacement.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from services.events import PlanEvents
from services.metrics import Metrics
from services.online import OpponentModels
from services.plans import PlanRunner
from services.settings import Settings
from services.storage import Storage

V1 = "/v1"  # the API version prefix


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_storage(request: Request) -> Storage:
    return request.app.state.storage


def get_plans(request: Request) -> PlanRunner:
    return request.app.state.plans


def get_opponents(request: Request) -> OpponentModels:
    return request.app.state.opponents


def get_metrics(request: Request) -> Metrics:
    return request.app.state.metrics


def get_events(request: Request) -> PlanEvents:
    return request.app.state.events


SettingsDep = Annotated[Settings, Depends(get_settings)]
StorageDep = Annotated[Storage, Depends(get_storage)]
PlansDep = Annotated[PlanRunner, Depends(get_plans)]
OpponentsDep = Annotated[OpponentModels, Depends(get_opponents)]
MetricsDep = Annotated[Metrics, Depends(get_metrics)]
EventsDep = Annotated[PlanEvents, Depends(get_events)]

"""Routes of the simulation resources: ``POST /v1/simulate`` (one stroke),
``GET /v1/rack`` (a random rack) and ``GET /v1/geometry`` (a table for drawing)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Query

from physics import Table, rack, simulate
from services import schemas as s
from services.api.deps import V1, MetricsDep, SettingsDep
from services.api.errors import ERRORS, READ_ERRORS
from services.auth import limit_simulations, require_read
from services.convert import balls_out, geometry_out, simulate_out, stroke_from, table_state_from

router = APIRouter(prefix=V1, tags=["simulation"], dependencies=[Depends(require_read)], responses=READ_ERRORS)
SIMULATE_EXAMPLE = {"state": {"balls": [{"id": 0, "x": 0.5, "y": 0.56}, {"id": 1, "x": 1.5, "y": 0.56}]},
                    "stroke": {"angle": 0.0, "impulse": 0.3}}
TableQuery = Annotated[str | None, Query(description="table preset; default: the service's")]


@router.post(
    "/simulate", response_model=s.SimulateResponse, dependencies=[Depends(limit_simulations)],
    openapi_extra={"requestBody": {"content": {"application/json": {"example": SIMULATE_EXAMPLE}}}},
    responses={k: ERRORS[k] for k in (400, 413, 422, 429)},
)
def simulate_stroke(body: s.SimulateRequest, settings: SettingsDep, metrics: MetricsDep) -> s.SimulateResponse:
    """Simulate one stroke on a table state: what it pocketed, what it hit, where the
    balls stop, the events, and the balls' sampled paths for drawing."""
    table, balls = table_state_from(body.state, settings.table)
    stroke = stroke_from(body.stroke)
    result = simulate(table, balls, stroke, record=True)
    metrics.simulations.inc()
    return simulate_out(table, balls, result, body.trajectory_dt)


@router.get("/rack", response_model=s.GameStateIn, responses={422: ERRORS[422]})
def random_rack(
    settings: SettingsDep,
    seed: Annotated[int, Query(ge=0, le=2**32 - 1, description="rack seed: same seed, same rack")] = 0,
    table: TableQuery = None,
) -> s.GameStateIn:
    """A legal random eight-ball rack, the cue ball behind the head string, ready to break."""
    t = _preset(table or settings.table)
    return s.GameStateIn(table=t.name, balls=balls_out(rack(t, seed=seed)), groups=["open", "open"], to_move=0,
                         is_break=True)


@router.get("/geometry", response_model=s.GeometryResponse, responses={422: ERRORS[422]})
def table_geometry(settings: SettingsDep, table: TableQuery = None) -> s.GeometryResponse:
    """Cushions, jaws and pockets of a table preset (what the dashboard draws)."""
    return geometry_out(_preset(table or settings.table))


def _preset(name: str) -> Table:
    try:
        return Table.preset(name)
    except ValueError as err:
        raise s.FieldError(("query", "table"), str(err)) from None

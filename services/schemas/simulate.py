"""Wire forms of the simulation resources: one simulated stroke (``POST /v1/simulate``)
and a table's geometry for drawing (``GET /v1/geometry``)."""

from __future__ import annotations

from pydantic import BaseModel, Field

from services.schemas.common import Wire
from services.schemas.state import Ball, StrokeIn, TableIn

TRAJECTORY_MAX_SAMPLES = 2000  # the sampling step grows for longer shots


class SimulateRequest(Wire):
    state: TableIn
    stroke: StrokeIn
    trajectory_dt: float = Field(
        0.02, ge=0.005, le=0.5,
        description=f"s between trajectory samples (grows so a shot has at most {TRAJECTORY_MAX_SAMPLES})",
    )


class Pocketed(BaseModel):
    ball: int
    pocket: int = Field(description="0 (0,0) corner, 1 bottom side, 2 (L,0), 3 (L,W), 4 top side, 5 (0,W)")


class EventOut(BaseModel):
    t: float = Field(description="s after the stroke")
    kind: str = Field(description="stroke, ball, cushion, jaw, pocket, slide-roll, roll-stop, spin-stop, ...")
    balls: list[int]
    other: int | None = Field(description="cushion, jaw or pocket index of a rail event")


class BallPath(BaseModel):
    id: int
    points: list[list[float]] = Field(description="[x, y] at times[k], k < len(points); shorter if pocketed")


class Trajectory(BaseModel):
    dt: float
    times: list[float]
    balls: list[BallPath]


class SimulateResponse(BaseModel):
    table: str
    pocketed: list[Pocketed] = Field(description="in pocketing order")
    first_contact: int | None = Field(description="first ball the cue ball hit")
    cushion_before_contact: list[int]
    cushion_after_contact: list[int]
    final: list[Ball] = Field(description="balls at rest on the table")
    n_events: int
    capped: bool = Field(description="the event cap ended the shot")
    duration_s: float
    events: list[EventOut]
    trajectory: Trajectory


class Segment(BaseModel):
    x1: float
    y1: float
    x2: float
    y2: float


class Circle(BaseModel):
    x: float
    y: float
    r: float


class GeometryResponse(BaseModel):
    """Everything the dashboard needs to draw a table (m, kg)."""

    table: str
    length: float
    width: float
    ball_radius: float
    ball_mass: float
    head_string_x: float
    foot_spot: list[float]
    cushions: list[Segment] = Field(description="cushion nose lines, in physics' cushion order")
    jaws: list[Circle] = Field(description="jaw tip arcs")
    pockets: list[Circle] = Field(description="pocket circles, ids 0–5")

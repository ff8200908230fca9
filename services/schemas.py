"""Wire schemas of the REST API (and, later, of the Zenoh bridge's JSON payloads), with the
explicit converters to and from the domain types (STYLE principle 8: pydantic only here).

Conventions on the wire: SI units and radians, as inside (SPEC §1); a table state is a
list of balls ``{"id", "x", "y"}`` in metres in the table frame; ids 0 (cue) to 15.
Pydantic checks types, ranges, ids and the consistency of groups; the geometric checks
(overlaps, off the table, in a pocket or a jaw) are physics' own ``validate_state``, run by
the converters, which raise ``FieldError`` naming the field; the app turns both kinds of
error into a 422 of the same shape: ``{"detail": [{"type", "loc", "msg"}, ...]}``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import datetime
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from physics import (
    CUE,
    DEFAULT_PARAMS,
    EIGHT,
    Params,
    ShotResult,
    Stroke,
    Table,
    TableState,
    validate_state,
)
from physics.state import MAX_IMPULSE, validate_stroke_values
from physics.table import PRESETS
from planner.human_model import HumanModel

N_BALLS = 16
N_POCKETS = 6
ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"  # safe in URL paths and Zenoh key expressions
ObjectId = Annotated[str, Field(pattern=ID_PATTERN, description="letters, digits, '_', '.', '-'; at most 64")]
GroupName = Literal["open", "solids", "stripes"]
GROUP_CODES: dict[str, int] = {"open": 0, "solids": 1, "stripes": 2}  # = planner.rules.Group values
OpponentMode = Literal["minimax", "predictive", "rational"]
KinematicMode = Literal["without-repositioning", "with-repositioning", "without-constraints", "deceived"]
TRAJECTORY_MAX_SAMPLES = 2000  # the sampling step grows for longer shots
TRAJECTORY_DECIMALS = 5  # 10 µm: plenty for drawing, a third of the JSON


class Wire(BaseModel):
    """Base of every request model: strict types (no "0.5" for a number, no 1 for true),
    unknown fields rejected, NaN and infinities rejected."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False)


class FieldError(ValueError):
    """A domain check failed on a validated request; ``loc`` is the field's path in the
    body, e.g. ``("state", "balls", 3)``."""

    def __init__(self, loc: tuple[str | int, ...], msg: str) -> None:
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


# ---------------------------------------------------------------- table and game states


class Ball(Wire):
    """One ball on the table: id and centre position (m)."""

    id: int = Field(description="0 cue, 1–7 solids, 8 black, 9–15 stripes")
    x: float = Field(description="m along the table length from the origin corner")
    y: float = Field(description="m along the width")

    @field_validator("id")
    @classmethod
    def _known_id(cls, value: int) -> int:
        if not 0 <= value < N_BALLS:
            raise PydanticCustomError("ball_id", "unknown ball id {id}: ids are 0 (cue) to 15", {"id": value})
        return value


class TableIn(Wire):
    """The balls on one table.  Balls not listed are off the table (pocketed)."""

    table: str | None = Field(None, description=f"table preset, one of {sorted(PRESETS)}; default: the service's")
    balls: list[Ball] = Field(min_length=1, max_length=N_BALLS)

    @field_validator("table")
    @classmethod
    def _known_table(cls, value: str | None) -> str | None:
        if value is not None and value not in PRESETS:
            raise PydanticCustomError(
                "table_preset", "unknown table preset {name!r}; choose one of {choices}",
                {"name": value, "choices": sorted(PRESETS)},
            )
        return value

    @field_validator("balls")
    @classmethod
    def _unique_ids(cls, balls: list[Ball]) -> list[Ball]:
        seen: dict[int, int] = {}
        for i, ball in enumerate(balls):
            if ball.id in seen:
                raise PydanticCustomError(
                    "duplicate_ball", "ball id {id} appears twice (entries {first} and {second})",
                    {"id": ball.id, "first": seen[ball.id], "second": i},
                )
            seen[ball.id] = i
        return balls


class GameStateIn(TableIn):
    """A game in progress (SPEC §3, §8): balls, each player's group, who moves, ball in hand.

    With ``ball_in_hand`` the cue ball may be missing (the player places it)."""

    groups: list[GroupName] = Field(
        default_factory=lambda: ["open", "open"], min_length=2, max_length=2,
        description="group of player 0 and player 1: both 'open', or one 'solids' and one 'stripes'",
    )
    to_move: Literal[0, 1] = Field(0, description="the player to move")
    ball_in_hand: bool = False
    is_break: bool = Field(False, description="the next stroke is the break")
    strokes: int = Field(0, ge=0, description="strokes played so far (the draw cap counts them)")

    @field_validator("groups")
    @classmethod
    def _consistent_groups(cls, groups: list[str]) -> list[str]:
        a, b = groups
        if (a == "open") != (b == "open"):
            raise PydanticCustomError(
                "impossible_groups",
                "player {p} is 'open' while player {q} has {g!r}: groups are assigned to both players at once",
                {"p": 0 if a == "open" else 1, "q": 1 if a == "open" else 0, "g": b if a == "open" else a},
            )
        if a != "open" and a == b:
            raise PydanticCustomError("impossible_groups", "both players have {g!r}", {"g": a})
        return groups

    @model_validator(mode="after")
    def _game_in_progress(self) -> GameStateIn:
        if self.is_break and self.groups != ["open", "open"]:
            raise PydanticCustomError("impossible_groups", "is_break is true but groups are assigned: the break is played on an open table", {})
        if EIGHT not in {b.id for b in self.balls}:
            raise PydanticCustomError("game_over", "balls: ball 8 is not on the table, so the game is over", {})
        if not self.ball_in_hand and CUE not in {b.id for b in self.balls}:
            raise PydanticCustomError("no_cue_ball", "balls: ball 0 (the cue ball) is missing and ball_in_hand is false", {})
        return self


def table_state_from(
    state: TableIn, default_table: str, where: tuple[str | int, ...] = ("state",), need_cue: bool = True
) -> tuple[Table, TableState]:
    """The domain table and state of a wire state, checked by ``physics.validate_state``
    (off the table, in a pocket or jaw, overlapping).  Raises FieldError at ``where``."""
    table = Table.preset(state.table or default_table)
    ts = TableState.from_positions({b.id: (b.x, b.y) for b in state.balls})
    try:
        validate_state(table, ts, need_cue=need_cue)
    except ValueError as err:
        raise FieldError(_ball_loc(state, where, str(err)), str(err)) from None
    return table, ts


def _ball_loc(state: TableIn, where: tuple[str | int, ...], msg: str) -> tuple[str | int, ...]:
    """Point the error at the ball entry physics named ("ball 3: ...", or the later entry
    of an overlapping pair "balls 3 and 5 overlap ..."), else at the list."""
    m = re.match(r"ball (\d+):|balls (\d+) and (\d+) overlap", msg)
    if m:
        index = {b.id: i for i, b in enumerate(state.balls)}
        named = [index[int(g)] for g in m.groups() if g is not None and int(g) in index]
        if named:
            return (*where, "balls", max(named))
    return (*where, "balls")


@dataclass(frozen=True)
class GameInput:
    """A checked game state in domain types; ``groups`` holds planner.rules.Group values
    (0 open, 1 solids, 2 stripes), so ``GameState(table=gi.state, groups=tuple(map(Group,
    gi.groups)), ...)`` builds the planner's state."""

    table: Table
    state: TableState
    groups: tuple[int, int]
    to_move: int
    ball_in_hand: bool
    is_break: bool
    strokes: int


def game_input_from(state: GameStateIn, default_table: str, where: tuple[str | int, ...] = ("state",)) -> GameInput:
    table, ts = table_state_from(state, default_table, where, need_cue=not state.ball_in_hand)
    a, b = state.groups
    return GameInput(table, ts, (GROUP_CODES[a], GROUP_CODES[b]), state.to_move, state.ball_in_hand, state.is_break, state.strokes)


def game_state_out(table: Table, ts: TableState, **game: Any) -> GameStateIn:
    """A wire game state from domain values (``game``: groups, to_move, ... as on the wire)."""
    return GameStateIn(table=table.name, balls=balls_out(ts), **game)


def balls_out(ts: TableState) -> list[Ball]:
    return [Ball(id=b, x=x, y=y) for b, (x, y) in ts.to_dict().items()]


# ---------------------------------------------------------------- strokes


class StrokeIn(Wire):
    """A cue stroke (SPEC §2.5): direction, impulse and hit offsets."""

    angle: float = Field(description="rad from +x, counter-clockwise")
    impulse: float = Field(gt=0, le=MAX_IMPULSE, description="N·s; cue-ball speed = impulse / 0.170 kg")
    side: float = Field(0.0, description="side offset a, units of R, > 0 right of centre")
    top: float = Field(0.0, description="height offset b, units of R, > 0 above centre")


def stroke_from(stroke: StrokeIn, where: tuple[str | int, ...] = ("stroke",)) -> Stroke:
    """The domain stroke; physics' own checks (e.g. a miscue offset) raise FieldError."""
    path = ".".join(map(str, where))
    try:
        validate_stroke_values(stroke.angle, stroke.impulse, stroke.side, stroke.top, where=path)
    except ValueError as err:
        msg = str(err)
        field = next((f for f in ("angle", "impulse", "side", "top") if msg.startswith(f"{path}.{f}")), None)
        raise FieldError(where if field is None else (*where, field), msg) from None
    return Stroke(stroke.angle, stroke.impulse, stroke.side, stroke.top)


def stroke_out(stroke: Stroke) -> StrokeIn:
    return StrokeIn(angle=stroke.angle, impulse=stroke.impulse, side=stroke.side, top=stroke.top)


# ---------------------------------------------------------------- simulate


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


def simulate_out(table: Table, start: TableState, result: ShotResult, dt: float) -> SimulateResponse:
    """The wire form of a recorded shot, with its trajectory sampled every ``dt`` seconds
    (or coarser, to keep at most TRAJECTORY_MAX_SAMPLES samples)."""
    dt = max(dt, result.duration / (TRAJECTORY_MAX_SAMPLES - 1))
    times, positions = result.trajectory(dt)
    paths = []
    for b in start.on_table:
        track = positions[:, b]
        gone = np.flatnonzero(np.isnan(track[:, 0]))
        end = int(gone[0]) if gone.size else len(times)
        paths.append(BallPath(id=int(b), points=np.round(track[:end], TRAJECTORY_DECIMALS).tolist()))
    return SimulateResponse(
        table=table.name,
        pocketed=[Pocketed(ball=b, pocket=p) for b, p in result.pocketed],
        first_contact=result.first_contact,
        cushion_before_contact=list(result.cushion_hits.before),
        cushion_after_contact=list(result.cushion_hits.after),
        final=balls_out(result.final),
        n_events=result.n_events,
        capped=result.capped,
        duration_s=result.duration,
        events=[EventOut(t=e.time, kind=e.kind, balls=list(e.balls), other=e.other) for e in result.events],
        trajectory=Trajectory(dt=dt, times=np.round(times, 6).tolist(), balls=paths),
    )


# ---------------------------------------------------------------- table geometry (for drawing)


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


def geometry_out(table: Table, params: Params = DEFAULT_PARAMS) -> GeometryResponse:
    geo = table.geometry(params.radius)
    segments = []
    for axis, nose, lo, hi, _sign in geo.cushions:
        if axis == 1:
            segments.append(Segment(x1=lo, y1=nose, x2=hi, y2=nose))
        else:
            segments.append(Segment(x1=nose, y1=lo, x2=nose, y2=hi))
    return GeometryResponse(
        table=table.name, length=table.length, width=table.width,
        ball_radius=params.radius, ball_mass=params.mass,
        head_string_x=table.head_string_x, foot_spot=list(table.foot_spot),
        cushions=segments,
        jaws=[Circle(x=x, y=y, r=r) for x, y, r in geo.jaws],
        pockets=[Circle(x=x, y=y, r=r) for x, y, r in geo.pockets],
    )


# ---------------------------------------------------------------- plans (SPEC §8)


class PlanOptions(Wire):
    """How to plan.  Defaults: the paper's set-up at depth 1 against the minimax opponent."""

    depth: int = Field(1, ge=0, le=3, description="planning depth n of the tree (19)/(20)")
    opponent_id: ObjectId | None = Field(None, description="whose fitted human model to use; none: the default model")
    opponent_mode: OpponentMode = Field("minimax", description="how human nodes choose (SPEC §8)")
    kinematic_mode: KinematicMode = Field("without-repositioning", description="robot reach handling (SPEC §6)")
    time_budget_s: float = Field(10.0, gt=0, le=300, description="wall-clock budget of the plan, s")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="noise stream key: same seed, same plan")


class PlanRequest(Wire):
    table_id: ObjectId = Field("default", description="the physical table (robot) this plan is for")
    state: GameStateIn
    options: PlanOptions = Field(default_factory=PlanOptions)


SuggestionKind = Literal["pot", "safety", "break", "foul"]
PlanStatus = Literal["running", "done", "failed"]


class Suggestion(Wire):
    """One root action of the plan with its value (SPEC §8)."""

    stroke: StrokeIn
    q: float = Field(description="Q of the action, (26)")
    ps: float = Field(ge=0, le=1, description="pocket probability Ps, (10)/(11)")
    kind: SuggestionKind = Field(description="pot; safety (a legal-contact stroke); break; foul (nothing reachable)")
    target_ball: int | None = Field(None, ge=1, le=15, description="object ball aimed at; none unless a pot")
    pocket: int | None = Field(None, ge=0, le=N_POCKETS - 1, description="target pocket")
    cue_ball: list[float] | None = Field(
        None, min_length=2, max_length=2, description="[x, y] where to place the cue ball (ball in hand)"
    )


class PlanStats(Wire):
    nodes: int = Field(ge=0, description="tree nodes expanded")
    simulations: int = Field(ge=0, description="strokes simulated")
    batches: int = Field(ge=0, description="backend calls")
    seconds: float = Field(ge=0, description="wall-clock time of the plan")
    depth: int = Field(ge=0, description="deepest completed search (below options.depth when the time budget ran out)")


class PlanStatusOut(BaseModel):
    """A plan that is not (or not successfully) finished: poll ``GET /v1/plans/{plan_id}``
    while ``status`` is running."""

    plan_id: str
    table_id: str
    status: PlanStatus
    error: str | None = None
    created_at: datetime
    finished_at: datetime | None = None


class PlanResponse(Suggestion):
    """The chosen stroke (this object's Suggestion fields), with the ranked suggestions
    (best Q first; ``suggestions[0]`` is the chosen stroke), the planned state and options,
    and the tree's statistics.  ``foul``: the robot reaches no stroke (the turn is lost);
    ``repositioned``: where ``with-repositioning`` moved the cue ball first."""

    plan_id: str
    table_id: str
    status: Literal["done"] = "done"
    created_at: datetime = Field(strict=False)
    finished_at: datetime = Field(strict=False)
    state: GameStateIn
    options: PlanOptions
    foul: bool = False
    repositioned: list[float] | None = Field(None, min_length=2, max_length=2)
    suggestions: list[Suggestion]
    stats: PlanStats


class SuggestionsOut(BaseModel):
    """The latest finished plan of a table, for operators."""

    table_id: str
    plan_id: str
    created_at: datetime
    chosen: Suggestion
    suggestions: list[Suggestion]


# ---------------------------------------------------------------- opponents


class Outcome(Wire):
    pocketed: list[int] = Field(default_factory=list, description="balls pocketed by the stroke, in order")
    foul: bool

    @field_validator("pocketed")
    @classmethod
    def _pocketed_ids(cls, ids: list[int]) -> list[int]:
        for i, b in enumerate(ids):
            if not 0 <= b < N_BALLS:
                raise PydanticCustomError("ball_id", "unknown ball id {id} at entry {i}: ids are 0 (cue) to 15", {"id": b, "i": i})
        if len(set(ids)) != len(ids):
            raise PydanticCustomError("duplicate_ball", "a ball is listed twice", {})
        return ids


class ObservationIn(Wire):
    """A human stroke seen at the table (SPEC §7 fitting data)."""

    observation_id: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.:-]{0,127}$", description="idempotency key")
    state: GameStateIn = Field(description="the table before the stroke; the human is state.to_move")
    target_ball: int | None = Field(None, ge=1, le=15, description="the ball the human played; none: a safety")
    pocket: int | None = Field(None, ge=0, le=N_POCKETS - 1, description="the pocket the human played at")
    stroke: StrokeIn = Field(description="the executed stroke")
    outcome: Outcome

    @model_validator(mode="after")
    def _target_and_pocket(self) -> ObservationIn:
        if (self.target_ball is None) != (self.pocket is None):
            raise PydanticCustomError("target_pocket", "target_ball and pocket go together: give both or neither", {})
        return self


def observation_check(obs: ObservationIn, default_table: str) -> GameInput:
    """Domain checks of an observation; returns its checked state.  The state is the table
    just before the stroke, so the cue ball is on it even after ball in hand."""
    if CUE not in {b.id for b in obs.state.balls}:
        raise FieldError(("state", "balls"), "ball 0 (the cue ball) must be on the table just before the stroke")
    game = game_input_from(obs.state, default_table)
    on_table = {b.id for b in obs.state.balls}
    if obs.target_ball is not None and obs.target_ball not in on_table:
        raise FieldError(("target_ball",), f"target_ball {obs.target_ball} is not on the table in state")
    stroke_from(obs.stroke)
    for i, b in enumerate(obs.outcome.pocketed):
        if b not in on_table and b != CUE:
            raise FieldError(("outcome", "pocketed", i), f"ball {b} was pocketed but is not on the table in state")
    return game


class ObservationOut(BaseModel):
    opponent_id: str
    observation_id: str
    received_at: datetime
    observation: ObservationIn


class PocketMapWire(Wire):
    """fp of (16)/(17): Ph = clip(slope · difficulty + intercept, 0, 1)."""

    slope: float
    intercept: float
    difficulty: Literal["kappa_h"] = Field("kappa_h", description="the measure fp maps: the planner feeds it κh")


class DifficultyCoeffsWire(Wire):
    """κh of (15): cos(θc)^(c30 + c31 θc) / (d1^c1 · d2^c2)."""

    c1: float
    c2: float
    c30: float
    c31: float


class HumanModelWire(Wire):
    """The human model a plan uses for an opponent (SPEC §7): γh, fp and κh's coefficients
    (the execution noise stays the shipped default)."""

    gamma: float = Field(ge=0, le=1, description="γh (18): the human's discount, how far ahead they look")
    fp: PocketMapWire
    coeffs: DifficultyCoeffsWire


def human_model_out(model: HumanModel) -> HumanModelWire:
    return HumanModelWire.model_validate(model.to_dict())


def human_model_from(wire: HumanModelWire) -> HumanModel:
    """The domain model of a wire (or stored) model; the skill is the default human's."""
    return HumanModel.from_dict(wire.model_dump())


class OpponentOut(BaseModel):
    """An opponent's human model (SPEC §7): fitted, or the shipped defaults."""

    opponent_id: str
    source: Literal["default", "fitted"]
    fitted_at: datetime | None
    n_observations: int
    model: HumanModelWire
    fit: dict[str, Any] | None = Field(None, description="what the fit reported (data used, likelihoods, ...)")


# ---------------------------------------------------------------- health


class ReadyResponse(BaseModel):
    ready: bool
    checks: dict[str, bool]

"""Every wire ↔ domain conversion of the service, in one place (STYLE principle 8).

The one state shape: the domain's ``planner.game.state.GameState`` (its ``to_dict`` is the
CLI's state file, ``{"table", "balls": {"0": [x, y], ...}, "groups", ...}``); the REST API,
the dashboard and the Zenoh bridge carry ``GameStateIn`` (balls as ``[{"id", "x", "y"}]``).
``game_from_wire`` and ``game_to_wire`` are the only converter between the two.

Converters from the wire run the domain's own checks (``physics.validate_state`` and
``validate_stroke_values``: overlaps, off the table, in a pocket or jaw, a miscue offset) and
raise ``FieldError`` naming the field, which the app answers as a 422.
"""

from __future__ import annotations

import re
from datetime import datetime

import numpy as np

from physics import (
    CUE,
    DEFAULT_PARAMS,
    Params,
    ShotResult,
    Stroke,
    Table,
    TableState,
    validate_state,
    validate_stroke_values,
)
from planner.game.state import GameState, Group
from planner.human.model import HumanModel
from planner.search import PlanConfig, PlanResult, Suggestion
from planner.shots.features import StrokeFeatures, played_shot_features
from services import schemas as s
from services.storage import StoredObservation, StoredPlan, utc_now

TRAJECTORY_DECIMALS = 5  # 10 µm: plenty for drawing, a third of the JSON
Loc = tuple[str | int, ...]

# ---------------------------------------------------------------- table and game states


def table_state_from(
    state: s.TableIn, default_table: str, where: Loc = ("state",), need_cue: bool = True
) -> tuple[Table, TableState]:
    """The domain table and balls of a wire state, checked by ``physics.validate_state``
    (off the table, in a pocket or jaw, overlapping).  Raises FieldError at ``where``."""
    table = Table.preset(state.table or default_table)
    balls = TableState.from_positions({b.id: (b.x, b.y) for b in state.balls})
    try:
        validate_state(table, balls, need_cue=need_cue)
    except ValueError as err:
        raise s.FieldError(_ball_loc(state, where, str(err)), str(err)) from None
    return table, balls


def _ball_loc(state: s.TableIn, where: Loc, msg: str) -> Loc:
    """Point the error at the ball entry physics named ("ball 3: ...", or the later entry
    of an overlapping pair "balls 3 and 5 overlap ..."), else at the list."""
    m = re.match(r"ball (\d+):|balls (\d+) and (\d+) overlap", msg)
    if m:
        index = {b.id: i for i, b in enumerate(state.balls)}
        named = [index[int(g)] for g in m.groups() if g is not None and int(g) in index]
        if named:
            return (*where, "balls", max(named))
    return (*where, "balls")


def game_from_wire(state: s.GameStateIn, default_table: str, where: Loc = ("state",)) -> GameState:
    """The planner's game state of a wire state (a game in progress: no winner yet)."""
    table, balls = table_state_from(state, default_table, where, need_cue=not state.ball_in_hand)
    return GameState(
        balls=balls, groups=(Group(s.GROUP_CODES[state.groups[0]]), Group(s.GROUP_CODES[state.groups[1]])),
        to_move=state.to_move, ball_in_hand=state.ball_in_hand, strokes=state.strokes, is_break=state.is_break,
        winner=None, draw=False, table=table,
    )


def game_to_wire(game: GameState) -> s.GameStateIn:
    """The wire form of a game in progress."""
    return s.GameStateIn(
        table=game.table.name, balls=balls_out(game.balls), groups=[g.name.lower() for g in game.groups],
        to_move=game.to_move, ball_in_hand=game.ball_in_hand, is_break=game.is_break, strokes=game.strokes,
    )


def balls_out(balls: TableState) -> list[s.Ball]:
    return [s.Ball(id=b, x=x, y=y) for b, (x, y) in balls.to_dict().items()]


# ---------------------------------------------------------------- strokes


def stroke_from(stroke: s.StrokeIn, where: Loc = ("stroke",)) -> Stroke:
    """The domain stroke; physics' own checks (e.g. a miscue offset) raise FieldError."""
    path = ".".join(map(str, where))
    try:
        validate_stroke_values(stroke.angle, stroke.impulse, stroke.side, stroke.top, where=path)
    except ValueError as err:
        msg = str(err)
        field = next((f for f in ("angle", "impulse", "side", "top") if msg.startswith(f"{path}.{f}")), None)
        raise s.FieldError(where if field is None else (*where, field), msg) from None
    return Stroke(stroke.angle, stroke.impulse, stroke.side, stroke.top)


def stroke_out(stroke: Stroke) -> s.StrokeIn:
    return s.StrokeIn(angle=stroke.angle, impulse=stroke.impulse, side=stroke.side, top=stroke.top)


# ---------------------------------------------------------------- simulation and geometry


def simulate_out(table: Table, start: TableState, result: ShotResult, dt: float) -> s.SimulateResponse:
    """The wire form of a recorded shot, with its trajectory sampled every ``dt`` seconds
    (or coarser, to keep at most TRAJECTORY_MAX_SAMPLES samples)."""
    dt = max(dt, result.duration / (s.TRAJECTORY_MAX_SAMPLES - 1))
    times, positions = result.trajectory(dt)
    paths = []
    for b in start.on_table:
        track = positions[:, b]
        gone = np.flatnonzero(np.isnan(track[:, 0]))
        end = int(gone[0]) if gone.size else len(times)
        paths.append(s.BallPath(id=int(b), points=np.round(track[:end], TRAJECTORY_DECIMALS).tolist()))
    return s.SimulateResponse(
        table=table.name,
        pocketed=[s.Pocketed(ball=b, pocket=p) for b, p in result.pocketed],
        first_contact=result.first_contact,
        cushion_before_contact=list(result.cushion_hits.before),
        cushion_after_contact=list(result.cushion_hits.after),
        final=balls_out(result.final),
        n_events=result.n_events,
        capped=result.capped,
        duration_s=result.duration,
        events=[s.EventOut(t=e.time, kind=e.kind, balls=list(e.balls), other=e.other) for e in result.events],
        trajectory=s.Trajectory(dt=dt, times=np.round(times, 6).tolist(), balls=paths),
    )


def geometry_out(table: Table, params: Params = DEFAULT_PARAMS) -> s.GeometryResponse:
    geo = table.geometry(params.radius)
    segments = []
    for axis, nose, lo, hi, _sign in geo.cushions:
        if axis == 1:
            segments.append(s.Segment(x1=lo, y1=nose, x2=hi, y2=nose))
        else:
            segments.append(s.Segment(x1=nose, y1=lo, x2=nose, y2=hi))
    return s.GeometryResponse(
        table=table.name, length=table.length, width=table.width,
        ball_radius=params.radius, ball_mass=params.mass,
        head_string_x=table.head_string_x, foot_spot=list(table.foot_spot),
        cushions=segments,
        jaws=[s.Circle(x=x, y=y, r=r) for x, y, r in geo.jaws],
        pockets=[s.Circle(x=x, y=y, r=r) for x, y, r in geo.pockets],
    )


# ---------------------------------------------------------------- plans


def plan_config_from(options: s.PlanOptions, human: HumanModel) -> PlanConfig:
    return PlanConfig(
        depth=options.depth, opponent_mode=options.opponent_mode, kinematic_mode=options.kinematic_mode,
        seed=options.seed, time_budget=options.time_budget_s, human=human,
    )


def suggestion_out(sg: Suggestion) -> s.SuggestionOut:
    return s.SuggestionOut(
        stroke=stroke_out(sg.stroke), q=sg.q, ps=sg.ps, target_ball=sg.ball, pocket=sg.pocket, kind=sg.kind,
        cue_ball=None if sg.placement is None else list(sg.placement),
    )


def plan_out(plan_id: str, request: s.PlanRequest, table: str, result: PlanResult, created_at: datetime,
             opponent: s.OpponentModelOut | None = None) -> s.PlanOut:
    """The wire form of a finished plan (``table``: the preset it was planned on;
    ``opponent``: the human model it used and its source)."""
    st = result.stats
    return s.PlanOut(
        **suggestion_out(result.best).model_dump(), plan_id=plan_id, table_id=request.table_id, status="done",
        created_at=created_at, finished_at=utc_now(), state=request.state.model_copy(update={"table": table}),
        options=request.options,
        foul=result.foul, repositioned=None if result.repositioned is None else list(result.repositioned),
        suggestions=[suggestion_out(sg) for sg in result.suggestions],
        stats=s.PlanStats(nodes=st.nodes, simulations=st.simulations, batches=st.batches, seconds=st.seconds,
                          depth=st.depth),
        opponent_model=opponent,
    )


def plan_status_out(stored: StoredPlan) -> s.PlanStatusOut:
    return s.PlanStatusOut(
        plan_id=stored.plan_id, table_id=stored.table_id, status=stored.status, error=stored.error,
        created_at=stored.created_at, finished_at=stored.finished_at,
    )


# ---------------------------------------------------------------- opponents


def observation_game(obs: s.ObservationIn, default_table: str) -> GameState:
    """The checked game state of an observation (the table just before the stroke, so the
    cue ball is on it even after ball in hand); raises FieldError on any domain error."""
    if CUE not in {b.id for b in obs.state.balls}:
        raise s.FieldError(("state", "balls"), "ball 0 (the cue ball) must be on the table just before the stroke")
    game = game_from_wire(obs.state, default_table)
    on_table = {b.id for b in obs.state.balls}
    if obs.target_ball is not None and obs.target_ball not in on_table:
        raise s.FieldError(("target_ball",), f"target_ball {obs.target_ball} is not on the table in state")
    stroke_from(obs.stroke)
    for i, b in enumerate(obs.outcome.pocketed):
        if b not in on_table and b != CUE:
            raise s.FieldError(("outcome", "pocketed", i), f"ball {b} was pocketed but is not on the table in state")
    return game


def observation_features(obs: s.ObservationIn, default_table: str) -> StrokeFeatures | None:
    """The features of an observed pot (``planner.shots.features``: the table before the
    stroke, the stroke as reported); None for a safety or a pot without direct-shot geometry."""
    game = observation_game(obs, default_table)
    if obs.target_ball is None or obs.pocket is None:
        return None
    return played_shot_features(game.table, game.balls, obs.target_ball, obs.pocket, obs.stroke.angle,
                                obs.stroke.impulse)


def features_out(features: StrokeFeatures) -> s.StrokeFeaturesWire:
    row = features.row(0)
    return s.StrokeFeaturesWire(cue=[float(v) for v in features.cue_xy[0]],
                                **(row | {"side_pocket": bool(row["side_pocket"])}))


def with_features(obs: s.ObservationIn, default_table: str) -> s.ObservationIn:
    """``obs`` carrying the features the service computes for it (none for a safety)."""
    features = observation_features(obs, default_table)
    return obs.model_copy(update={"features": None if features is None else features_out(features)})


def observation_out(stored: StoredObservation) -> s.ObservationOut:
    return s.ObservationOut(
        opponent_id=stored.opponent_id,
        observation_id=stored.observation_id,
        received_at=stored.received_at,
        observation=s.ObservationIn.model_validate(stored.body),
    )


def human_model_out(model: HumanModel) -> s.HumanModelWire:
    return s.HumanModelWire.model_validate(model.to_dict())


def human_model_from(wire: s.HumanModelWire) -> HumanModel:
    """The domain model of a wire (or stored) model; the skill is the default human's."""
    return HumanModel.from_dict(wire.model_dump())

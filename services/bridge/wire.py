"""What travels over Zenoh between the robot's processes and the planner (GitHub issue 6):
the key expressions and the JSON messages, with their codec.  How a process joins the
network is ``services.settings.ZenohSettings``.

Keys, one set per physical table (``table_id`` follows ``services.schemas.ID_PATTERN``, so it
never holds ``/``, ``*`` or ``$``):

- ``robopool/{table}/perception/state`` — the camera publishes ``PerceptionState``: the
  game state it sees (``services.schemas.GameStateIn``, the REST API's schema), or the end
  of the game (``GameOver``), numbered by ``seq`` and stamped with ``stamp``.
- ``robopool/{table}/perception/stroke`` — the camera publishes each human stroke it saw as
  an ``services.schemas.ObservationIn`` (the REST API's observation: the table before the
  stroke, the ball and pocket played, the stroke, the outcome); the bridge records it for
  its opponent (``--opponent-id``), so the opponent's model learns during the game.
- ``robopool/{table}/actuation/stroke`` — the bridge publishes ``StrokeCommand`` when the
  robot is to move: the plan (``services.schemas.PlanOut``) for the state ``state_seq``.
- ``robopool/{table}/planner/plan`` — the bridge's queryable: a ``services.schemas.PlanRequest``
  in the query payload, a ``PlanOut`` in the reply, or an ``BridgeErrorsOut`` as the error reply.
- ``robopool/{table}/events`` — the bridge publishes ``BridgeEvent``: what it did, errors
  included.

Freshness: a state message is stale unless its ``seq`` is above the last accepted one and
its ``stamp`` is not older; ``seq`` 0 starts a new stream (a restarted camera), accepted
when its stamp is not older than the last accepted.

Payloads are UTF-8 JSON; the message models are strict (``services.schemas.Wire``): unknown
fields, wrong types, NaN and infinities are refused with errors naming the field.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal, TypeVar

from pydantic import BaseModel, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from services.schemas import ID_PATTERN, GameStateIn, ObjectId, PlanOut, Wire

STATE_KEY = "robopool/{table}/perception/state"
OBSERVATION_KEY = "robopool/{table}/perception/stroke"
STROKE_KEY = "robopool/{table}/actuation/stroke"
PLAN_KEY = "robopool/{table}/planner/plan"
EVENTS_KEY = "robopool/{table}/events"

M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class Keys:
    """The key expressions of one table."""

    table_id: str
    state: str
    stroke: str
    plan: str
    events: str
    observation: str

    @classmethod
    def of(cls, table_id: str) -> Keys:
        if not re.fullmatch(ID_PATTERN, table_id):
            raise ValueError(f"table id {table_id!r}: use letters, digits, '_', '.', '-' (at most 64), no '/'")
        return cls(table_id, *(k.format(table=table_id) for k in (STATE_KEY, STROKE_KEY, PLAN_KEY, EVENTS_KEY, OBSERVATION_KEY)))


# ---------------------------------------------------------------- messages


class GameOver(Wire):
    """The game has ended: ``winner`` (0/1), or ``draw`` at the stroke cap."""

    winner: Literal[0, 1] | None = None
    draw: bool = False
    strokes: int = Field(ge=0, description="strokes played in the game")

    @model_validator(mode="after")
    def _one_result(self) -> GameOver:
        if (self.winner is None) != self.draw:
            raise PydanticCustomError("game_result", "give a winner or draw: true, not both or neither", {})
        return self


class PerceptionState(Wire):
    """What the camera sees: the game in progress (``state``) or its end (``over``)."""

    seq: int = Field(ge=0, description="message number of this publisher, rising; 0 starts a new stream")
    stamp: float = Field(gt=0, description="s since the Unix epoch at which the table was seen")
    state: GameStateIn | None = None
    over: GameOver | None = None

    @model_validator(mode="after")
    def _state_or_over(self) -> PerceptionState:
        if (self.state is None) == (self.over is None):
            raise PydanticCustomError("state_or_over", "give exactly one of state (a game in progress) or over", {})
        return self


class StrokeCommand(Wire):
    """The stroke the robot must execute now: ``plan.stroke``, from ``plan.cue_ball`` when it
    has ball in hand, after moving the cue ball to ``plan.repositioned`` if set; nothing when
    ``plan.foul`` (it reaches no stroke: the turn is lost)."""

    seq: int = Field(ge=0, description="command number of this bridge")
    stamp: float = Field(gt=0, description="s since the Unix epoch at which the command was sent")
    table_id: ObjectId
    state_seq: int = Field(ge=0, description="the perception message this answers")
    plan: PlanOut


class BridgeError(BaseModel):
    """One problem, shaped as the REST API's 422 entries."""

    type: str
    loc: list[str | int] = Field(default_factory=list)
    msg: str


class BridgeErrorsOut(BaseModel):
    """The error reply of the plan queryable (the REST API's error body)."""

    detail: list[BridgeError]


EventKind = Literal[
    "started", "stopped",
    "state_accepted", "state_rejected", "game_over",
    "stroke_published", "plan_superseded", "plan_failed",
    "query_answered", "query_rejected", "query_failed",
    "observation_recorded", "observation_rejected", "observation_ignored",
]


class BridgeEvent(BaseModel):
    """What the bridge did.  ``state_seq``: the perception message concerned; ``errors``: why
    a message was rejected or a plan failed."""

    seq: int = Field(ge=0)
    stamp: float
    table_id: str
    kind: EventKind
    message: str
    state_seq: int | None = None
    plan_id: str | None = None
    seconds: float | None = Field(None, description="planning time of a published stroke or answered query, s")
    errors: list[BridgeError] = Field(default_factory=list)


class MessageError(ValueError):
    """A payload that is not a valid message; ``reason`` is ``malformed`` (not JSON) or
    ``invalid`` (JSON that breaks the schema), ``errors`` names the fields."""

    def __init__(self, reason: str, errors: list[BridgeError]) -> None:
        super().__init__("; ".join(f"{'.'.join(map(str, e.loc)) or '(message)'}: {e.msg}" for e in errors))
        self.reason = reason
        self.errors = errors


def decode(model: type[M], payload: bytes) -> M:
    """The message ``model`` of a payload; raises MessageError."""
    try:
        return model.model_validate_json(payload)
    except ValidationError as err:
        items = validation_items(err)
        malformed = any(e.type == "json_invalid" for e in items)
        raise MessageError("malformed" if malformed else "invalid", items) from None


def validation_items(err: ValidationError) -> list[BridgeError]:
    """Pydantic's errors without the offending input (it may be large)."""
    return [BridgeError(type=e["type"], loc=list(e["loc"]), msg=e["msg"]) for e in err.errors()]


def encode(message: BaseModel) -> bytes:
    return message.model_dump_json().encode()

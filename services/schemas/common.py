"""Wire building blocks shared by every resource: the strict base model, the field error,
ids, and the enumerations of the wire, each derived from the type that owns it.

Conventions on the wire: SI units and radians, as inside (SPEC §1).  Pydantic checks types,
ranges and ids; the domain checks run in ``services.convert``, which raises ``FieldError``
naming the field; the app turns both into a 422 of one shape:
``{"detail": [{"type", "loc", "msg"}, ...]}``.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from physics import PRESETS
from planner.game.state import Group
from planner.robot.reach import KinematicMode
from planner.search import OpponentMode

N_POCKETS = 6
ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"  # safe in URL paths and Zenoh key expressions
ObjectId = Annotated[str, Field(pattern=ID_PATTERN, description="letters, digits, '_', '.', '-'; at most 64")]

GROUP_CODES: dict[str, int] = {g.name.lower(): int(g) for g in Group}  # "open" → 0, "solids" → 1, ...
GroupName = Literal[tuple(GROUP_CODES)]  # type: ignore[valid-type]
OpponentModeName = Literal[tuple(m.value for m in OpponentMode)]  # type: ignore[valid-type]
KinematicModeName = Literal[tuple(m.value for m in KinematicMode)]  # type: ignore[valid-type]
PRESET_NAMES = tuple(sorted(PRESETS))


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


class ReadyResponse(BaseModel):
    """The readiness probe's answer: each dependency's check."""

    ready: bool
    checks: dict[str, bool]


class ErrorItem(BaseModel):
    """One thing wrong with a request: its kind, where (``["body", "state", "balls", 3]``), why."""

    type: str
    loc: list[str | int]
    msg: str


class ErrorsOut(BaseModel):
    """A bad request (400: the body could not be read; 422: it is invalid): every error."""

    detail: list[ErrorItem]

    model_config = ConfigDict(json_schema_extra={"example": {"detail": [
        {"type": "impossible_groups", "loc": ["body", "state", "groups"], "msg": "both players have 'solids'"}]}})


class MessageOut(BaseModel):
    """Any other error (401, 404, 409, 413, 429, 503): what happened, in words."""

    detail: str

    model_config = ConfigDict(json_schema_extra={"example": {"detail": "no plan '0123456789abcdef0123456789abcdef'"}})

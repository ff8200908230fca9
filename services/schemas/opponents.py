"""Wire forms of opponents (SPEC §7): an observed human stroke, and the human model a plan
uses for an opponent (fitted, or the shipped default)."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from physics import N_BALLS
from services.schemas.common import N_POCKETS, Wire
from services.schemas.state import GameStateIn, StrokeIn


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


class StrokeFeaturesWire(Wire):
    """The features of an observed pot (``planner.shots.features``, SPEC §7.4): SI units, radians."""

    cue: list[float] = Field(min_length=2, max_length=2, description="the cue ball [x, y] as struck, m")
    cue_back: float = Field(ge=0, description="m from the cue ball back along the stroke line to the cushion "
                                              "(where the player stands: small, the bridge on the rail; large, a reach)")
    cue_rail: float = Field(description="m from the cue ball to the nearest cushion nose")
    d1: float = Field(ge=0, description="m, cue ball to object ball")
    d2: float = Field(ge=0, description="m, object ball to the pocket's mouth")
    cut: float = Field(ge=0, description="the cut angle θc, rad")
    object_rail: float = Field(description="m from the object ball to the nearest cushion nose")
    side_pocket: bool = Field(description="a side pocket (false: a corner)")
    approach: float = Field(ge=0, description="rad between the object ball's path and the pocket's axis")
    speed: float = Field(ge=0, description="the cue ball's speed off the tip, m/s")


class ObservationIn(Wire):
    """A human stroke seen at the table (SPEC §7 fitting data)."""

    observation_id: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.:-]{0,127}$", description="idempotency key")
    state: GameStateIn = Field(description="the table before the stroke; the human is state.to_move")
    target_ball: int | None = Field(None, ge=1, le=15, description="the ball the human played; none: a safety")
    pocket: int | None = Field(None, ge=0, le=N_POCKETS - 1, description="the pocket the human played at")
    stroke: StrokeIn = Field(description="the executed stroke")
    outcome: Outcome
    features: StrokeFeaturesWire | None = Field(
        None, description="the pot's features; the service computes them from state, stroke, target_ball and pocket "
                          "(any given are replaced); none for a safety")

    @model_validator(mode="after")
    def _target_and_pocket(self) -> ObservationIn:
        if (self.target_ball is None) != (self.pocket is None):
            raise PydanticCustomError("target_pocket", "target_ball and pocket go together: give both or neither", {})
        return self


class ObservationOut(BaseModel):
    opponent_id: str
    observation_id: str
    received_at: datetime
    observation: ObservationIn


class PocketMapWire(Wire):
    """fp of (16)/(17): Ph = clip(slope · difficulty + intercept, 0, ceiling)."""

    slope: float
    intercept: float
    ceiling: float = Field(1.0, gt=0.0, le=1.0,
                           description="the pot rate of the easiest shots: 1 − the fitted lapse rate (1: the paper's cap)")
    difficulty: Literal["kappa_h"] = Field("kappa_h", description="the measure fp maps: the planner feeds it κh")


class DifficultyCoeffsWire(Wire):
    """κh of (15): cos(θc)^(c30 + c31 θc) / (d1^c1 · d2^c2)."""

    c1: float
    c2: float
    c30: float
    c31: float


class WeaknessWire(Wire):
    """Ph × factor for a stroke whose feature lies in [lo, hi) (SPEC §7.4; none: unbounded)."""

    feature: str = Field(description="a stroke feature (see StrokeFeaturesWire)")
    lo: float | None = None
    hi: float | None = None
    factor: float = Field(ge=0, le=10)
    label: str = ""


class HumanModelWire(Wire):
    """The human model a plan uses for an opponent (SPEC §7): γh, fp and κh's coefficients
    (the execution noise stays the shipped default), and the weaknesses found by stroke
    features (none: the geometric model)."""

    gamma: float = Field(ge=0, le=1, description="γh (18): the human's discount, how far ahead they look")
    fp: PocketMapWire
    coeffs: DifficultyCoeffsWire
    weaknesses: list[WeaknessWire] = Field(default_factory=list, description="Ph's multipliers by stroke feature")


ModelSource = Literal["default", "fitted", "online"]


class OpponentModelOut(Wire):
    """The human model a plan used for its opponent (SPEC §7) and where it came from:
    ``default`` (no opponent, or none of their strokes seen), ``fitted`` (the explicit fit,
    while it has seen every stored observation) or ``online`` (learnt from every stored
    observation, the default model as the prior)."""

    opponent_id: str | None = Field(description="options.opponent_id")
    source: ModelSource
    n_observations: int = Field(ge=0, description="observations the model has seen (safeties included)")
    n_pots: int = Field(ge=0, description="pot observations among them: the strokes fp was fitted on")
    model: HumanModelWire


class WeaknessFoundOut(Wire):
    """A weakness the model found in the opponent's strokes (SPEC §7.4), with its evidence."""

    label: str = Field(description="what it is, e.g. 'cue ball on a cushion'")
    factor: float = Field(description="the fitted multiplier of the pot chance where it applies")
    ci95: list[float] = Field(min_length=2, max_length=2, description="its 95 % profile-likelihood interval")
    n: int = Field(ge=0, description="the observed pots it applies to")
    pot_rate: float = Field(ge=0, le=1, description="their observed pot rate")
    summary: str = Field(description="for people: 'cue ball on a cushion: pot chance × 0.52 [0.44, 0.61] (180 strokes)'")


class OpponentOut(BaseModel):
    """An opponent's human model (SPEC §7): the one plans naming them use now — online,
    fitted, or the shipped defaults."""

    opponent_id: str
    source: ModelSource = Field(description="which model plans use now: see OpponentModelOut")
    fitted_at: datetime | None = Field(description="when the last explicit fit ran (none: never)")
    n_observations: int = Field(description="observations stored for the opponent")
    n_pots: int = Field(0, description="pot observations the model has seen")
    model_observations: int = Field(0, description="observations the model has seen: n_observations once the "
                                    "background update has caught up (fitted: all of them; default: 0)")
    model: HumanModelWire
    weaknesses: list[WeaknessFoundOut] = Field(
        default_factory=list, description="the weaknesses the model plans with, found in the opponent's pots by "
                                          "stroke feature, with their evidence (none: the geometric model)")
    fit: dict[str, Any] | None = Field(None, description="what the last explicit fit reported (data used, likelihoods, ...)")

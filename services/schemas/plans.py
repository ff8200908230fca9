"""Wire forms of plans (SPEC §8): the request and its options, a plan's suggestions, the
finished plan, a plan still running or failed, and a table's latest suggestions."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, Field

from services.schemas.common import N_POCKETS, KinematicModeName, ObjectId, OpponentModeName, Wire
from services.schemas.opponents import OpponentModelOut
from services.schemas.state import GameStateIn, StrokeIn

SuggestionKind = Literal["pot", "safety", "break", "foul"]
PlanStatus = Literal["queued", "running", "done", "failed", "cancelled"]


class PlanOptions(Wire):
    """How to plan.  Defaults: the paper's set-up at depth 1 against the minimax opponent."""

    depth: int = Field(1, ge=0, le=3, description="planning depth n of the tree (19)/(20)")
    opponent_id: ObjectId | None = Field(None, description="the human opponent: plans use their current model (online or fitted); none: the default model")
    opponent_mode: OpponentModeName = Field("minimax", description="how human nodes choose (SPEC §8)")
    kinematic_mode: KinematicModeName = Field("without-repositioning", description="robot reach handling (SPEC §6)")
    time_budget_s: float = Field(10.0, gt=0, le=300, description="wall-clock budget of the plan, s")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="noise stream key: same seed, same plan")


class PlanRequest(Wire):
    table_id: ObjectId = Field("default", description="the physical table (robot) this plan is for")
    state: GameStateIn
    options: PlanOptions = Field(default_factory=PlanOptions)


class SuggestionOut(Wire):
    """One root action of the plan with its value (SPEC §8); the wire form of
    ``planner.search.Suggestion`` (``ball`` → ``target_ball``, ``placement`` → ``cue_ball``)."""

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
    while ``status`` is queued or running."""

    plan_id: str
    table_id: str
    status: PlanStatus
    error: str | None = None
    created_at: datetime
    finished_at: datetime | None = None


class PlanOut(Wire):
    """A finished plan: the chosen stroke (the fields of ``suggestions[0]``, flattened at the
    top level), the ranked suggestions (best Q first), the planned state and options, and the
    tree's statistics, and the opponent's model it planned with.  ``foul``: the robot reaches
    no stroke (the turn is lost); ``repositioned``: where ``with-repositioning`` moved the cue ball first."""

    stroke: StrokeIn
    q: float = Field(description="Q of the chosen stroke, (26)")
    ps: float = Field(ge=0, le=1, description="its pocket probability Ps, (10)/(11)")
    kind: SuggestionKind
    target_ball: int | None = Field(None, ge=1, le=15)
    pocket: int | None = Field(None, ge=0, le=N_POCKETS - 1)
    cue_ball: list[float] | None = Field(None, min_length=2, max_length=2)
    plan_id: str
    table_id: str
    status: Literal["done"] = "done"
    created_at: datetime = Field(strict=False)
    finished_at: datetime = Field(strict=False)
    state: GameStateIn
    options: PlanOptions
    foul: bool = False
    repositioned: list[float] | None = Field(None, min_length=2, max_length=2)
    suggestions: list[SuggestionOut]
    stats: PlanStats
    opponent_model: OpponentModelOut | None = Field(
        None, description="the human model the plan used for its opponent: source, observations seen, γh and fp")


class SuggestionsOut(BaseModel):
    """The latest finished plan of a table, for operators."""

    table_id: str
    plan_id: str
    created_at: datetime
    chosen: SuggestionOut
    suggestions: list[SuggestionOut]


class PlanSummaryOut(PlanStatusOut):
    """One plan of a table's history: its status, options and, once done, the chosen
    stroke's kind, target, Q and the depth searched."""

    options: dict = Field(description="the request's PlanOptions")
    kind: SuggestionKind | None = None
    q: float | None = None
    target_ball: int | None = None
    pocket: int | None = None
    depth: int | None = Field(None, description="deepest completed search")


class TableOut(BaseModel):
    """A table (robot) the service has planned for."""

    table_id: str
    plans: int = Field(description="plans stored for it")
    latest_at: datetime = Field(description="when its latest plan was requested")

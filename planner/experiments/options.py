"""What every study is given (SPEC §10): ``StudyOptions`` (games, depths, seeds, table, the
planner's human model, arms) and ``PlanCost`` (the tree's size, the same for every arm)."""


from __future__ import annotations

import math
from dataclasses import dataclass, field

from physics import Table
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS
from planner.search import ActionSet, PlanConfig

# The paper's Fig. 10 (robot hardware): successful strokes at depth 0 and depth 2.
PAPER_FIG10 = {"depth 0": (25, 89), "depth 2": (34, 67)}
RANDOM_STROKES_MAX = 3  # fig6: random legal strokes after the break
STATE_ATTEMPTS = 50  # fig6: re-racks tried when the random strokes end the game
STATE_SEED_OFFSET = 1_000_003  # fig6: rack seed of attempt a is seed + a · this


@dataclass(frozen=True)
class PlanCost:
    """The size of the robot's tree, the same in every arm (PlanConfig's defaults), and its
    action set: the paper's by default, so the reproductions stay comparable (SPEC §8)."""

    samples: int = PlanConfig.samples
    candidates: int = PlanConfig.candidates
    intensities: tuple[float, ...] = PlanConfig.intensities
    safeties: int = PlanConfig.safeties
    placements: int = PlanConfig.placements
    node_budget: int | None = PlanConfig.node_budget  # samples raised at nodes with few actions (None: the set's)
    actions: ActionSet = ActionSet.PAPER

    def config(self, **kwargs) -> PlanConfig:
        """A PlanConfig of this size (validated there); kwargs set the rest."""
        return PlanConfig(samples=self.samples, candidates=self.candidates, intensities=tuple(self.intensities),
                          safeties=self.safeties, placements=self.placements, node_budget=self.node_budget,
                          actions=self.actions, **kwargs)

    def to_dict(self) -> dict:
        return {"samples": self.samples, "candidates": self.candidates, "intensities": list(self.intensities),
                "safeties": self.safeties, "placements": self.placements, "node_budget": self.config().budget,
                **({} if self.actions == ActionSet.PAPER else {"actions": ActionSet(self.actions).value})}


@dataclass(frozen=True)
class StudyOptions:
    """games: games per arm (fig6: table states), None = the study's default; deep_games:
    games of the arms planning at depth ≥ 2 (None = games); depth: the robot's depth in
    fig7 and greedy; max_depth: the deepest search of fig6, fig8, fig10 and modes; seed:
    the first rack seed; table: the table preset; planner_human: the planner's model of
    the human in every arm that plays the model human (None: the default ``HumanModel``,
    e.g. a fitted one from ``human_fit.load_model``; the simulated opponent is unchanged).
    Its γh discounts the human's turns in every mode, so the ``rational`` ("no human
    model") arms take a fitted γh too; its fp and κh reach only ``minimax``/``predictive``;
    arms: run only these arms of a game study (None: all); opponent_model: the ground
    truth of the human-like opponent (fig7h; None: the paper's player one); rational_sigma:
    the "no human model" arm's constant σθ of the human, rad (fig7h; None: the human
    skill's); opponent: whom the modes and fig7p studies' robot plays, "model-human" or a
    persona (``planner.human.personas``, on ``opponent_model`` as its ground truth; fig7p
    takes rail-shy for "model-human"); geometric_human: fig7p's geometric arm's model (the
    fp fitted to the persona's strokes without features).  None of these changes the arms
    of the other studies."""

    games: int | None = None
    deep_games: int | None = None
    depth: int = 1
    max_depth: int = 2
    seed: int = 1
    table: str = "8ft"
    cost: PlanCost = field(default_factory=PlanCost)
    planner_human: HumanModel | None = None
    arms: tuple[str, ...] | None = None
    opponent_model: HumanModel | None = None
    rational_sigma: float | None = None
    opponent: str = "model-human"
    geometric_human: HumanModel | None = None

    def __post_init__(self) -> None:
        if self.opponent not in ("model-human", *PERSONAS):
            raise ValueError(f"StudyOptions.opponent must be 'model-human' or a persona {PERSONAS}, "
                             f"got {self.opponent!r}")
        if self.geometric_human is not None and not isinstance(self.geometric_human, HumanModel):
            raise ValueError(f"StudyOptions.geometric_human must be a HumanModel, got {self.geometric_human!r}")
        if self.opponent_model is not None and not isinstance(self.opponent_model, HumanModel):
            raise ValueError(f"StudyOptions.opponent_model must be a HumanModel, got {self.opponent_model!r}")
        if self.rational_sigma is not None and not (isinstance(self.rational_sigma, float)
                                                    and 0 < self.rational_sigma < 0.5):
            raise ValueError(f"StudyOptions.rational_sigma must be an angle in (0, 0.5) rad, got {self.rational_sigma!r}")
        for name, low in (("games", 1), ("deep_games", 1)):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, int) and value >= low):
                raise ValueError(f"StudyOptions.{name} must be an integer ≥ {low}, got {value!r}")
        for name in ("depth", "max_depth"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 0 <= value <= 3):
                raise ValueError(f"StudyOptions.{name} must be an integer in 0..3, got {value!r}")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"StudyOptions.seed must be an integer ≥ 0, got {self.seed!r}")
        Table.preset(self.table)
        if self.planner_human is not None and not isinstance(self.planner_human, HumanModel):
            raise ValueError(f"StudyOptions.planner_human must be a HumanModel, got {self.planner_human!r}")
        if self.arms is not None and not (isinstance(self.arms, tuple) and self.arms
                                          and all(isinstance(a, str) and a for a in self.arms)):
            raise ValueError(f"StudyOptions.arms must be a non-empty tuple of arm names, got {self.arms!r}")

    def config(self, **kwargs) -> PlanConfig:
        """An arm's PlanConfig: the tree size of ``cost``, the planner's human model
        ``planner_human`` unless the arm sets ``human`` itself, and kwargs."""
        if self.planner_human is not None:
            kwargs.setdefault("human", self.planner_human)
        return self.cost.config(**kwargs)

    def to_dict(self) -> dict:
        out = {"games": self.games, "deep_games": self.deep_games, "depth": self.depth,
               "max_depth": self.max_depth, "seed": self.seed, "table": self.table, "cost": self.cost.to_dict()}
        if self.planner_human is not None:
            out["planner_human"] = self.planner_human.to_dict()
        if self.arms is not None:
            out["arms"] = list(self.arms)
        if self.opponent_model is not None:
            out["opponent_model"] = self.opponent_model.to_dict()
        if self.rational_sigma is not None:
            out["rational_sigma_deg"] = math.degrees(self.rational_sigma)
        if self.opponent != "model-human":
            out["opponent"] = self.opponent
        if self.geometric_human is not None:
            out["geometric_human"] = self.geometric_human.to_dict()
        return out

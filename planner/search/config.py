"""What a plan depends on (SPEC §8, §9 defaults): ``PlanConfig`` and the opponent modes."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from enum import Enum

from physics import DEFAULT_PARAMS, Params
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.human.model import HumanModel
from planner.robot.reach import DEFAULT_PROFILE, KinematicMode, RobotProfile

MAX_BATCH = 1 << 18  # strokes per backend call (results do not depend on it)


class OpponentMode(str, Enum):
    """How the search treats the human's turns (see ``planner.search``'s docstring)."""

    MINIMAX = "minimax"
    PREDICTIVE = "predictive"
    RATIONAL = "rational"


OPPONENT_MODES = tuple(m.value for m in OpponentMode)


class ActionSet(str, Enum):
    """Which strokes a node offers (SPEC §8): the paper's (direct pots, two full-ball
    safeties) or control of the table (spin variants of the root's pots, screened by
    successive halving, and safeties legal by construction, ``planner.shots.safeties``)."""

    PAPER = "paper"
    CONTROL = "control"


class HumanNoise(str, Enum):
    """How the human's noisy samples in the tree are drawn (SPEC §10: each arm's samples
    follow what that arm believes about the human)."""

    MATCHED = "matched"  # a pot's σ* matches its Ph = fp(κh) over its AAD (human judged by Ph)
    SKILL = "skill"  # the human skill's constant σθ (the rational arm's belief; the old way)


#: Simulations a node with few actions is raised to, per action set (``PlanConfig.node_budget``):
#: control's halving keeps 18 rows, and 198 // 18 = 11 samples each (bench/RESULTS.md, the
#: cost screen and its games).
NODE_BUDGET = {ActionSet.PAPER: 300, ActionSet.CONTROL: 198}


@dataclass(frozen=True)
class PlanConfig:
    """Everything a plan depends on (SPEC §8, §9 defaults).

    depth: simulated levels (0 = judge the root's shots by Ps alone).
    candidates: pots kept per node; intensities: factors of each pot's default impulse;
    samples: K noisy executions per (candidate, intensity), raised at a node with few
    candidates to about ``node_budget`` // candidates (0: never raised; None: the action
    set's, ``NODE_BUDGET`` — 300 for the paper's, as its figures ran, 198 for control, whose
    halving leaves fewer rows); safeties: own balls offered
    as legal-contact strokes (two impulses each); placements: ball-in-hand spots tried.
    With the paper's defaults a node costs (8 × 3 + 2 × 2) × 11 ≈ 300 simulations.
    root_simulated_aad: the root's pots aimed and judged by the simulated AAD.
    human_noise: how the human's samples are drawn in the tree (``HumanNoise``).
    actions: the action set (``ActionSet``).  With ``control``: each of the root's pots also
    comes at its middle intensity with each top offset of ``spins`` (draw < 0 < follow, units of R), two-ball
    combinations and one-rail banks join the root's pots where no direct pot reaches ``indirect_below`` (None:
    never); the root keeps
    ``root_safeties`` legal safeties, each screened by ``safety_screen`` noisy plays, other
    nodes 2 × ``safeties`` legal ones (as planned); and when the root has more than ``halving_keep`` rows, all are first played
    ``halving_samples`` times and only the best ``halving_keep`` by that estimate (a third
    of them safeties, when there are) get the full samples.
    """

    depth: int = 1
    opponent_mode: OpponentMode = OpponentMode.MINIMAX
    human_noise: HumanNoise = HumanNoise.MATCHED
    kinematic_mode: KinematicMode = KinematicMode.WITHOUT_REPOSITIONING
    seed: int = 0
    time_budget: float | None = None
    w: float = 4.0
    candidates: int = 8
    intensities: tuple[float, ...] = (0.8, 1.0, 1.3)
    samples: int = 11
    node_budget: int | None = None
    safeties: int = 2
    placements: int = 3
    suggestions: int = 8
    root_simulated_aad: bool = True
    actions: ActionSet = ActionSet.CONTROL
    spins: tuple[float, ...] = (-0.35, 0.35)
    indirect_below: float | None = 0.5
    root_safeties: int = 36
    safety_screen: int = 2
    halving_samples: int = 2
    halving_keep: int = 18
    robot: PlayerSkill = ROBOT_DEFAULT
    human: HumanModel = field(default_factory=HumanModel)
    profile: RobotProfile = DEFAULT_PROFILE
    params: Params = DEFAULT_PARAMS
    max_batch: int = MAX_BATCH

    def __post_init__(self) -> None:
        if not (isinstance(self.depth, int) and 0 <= self.depth <= 4):
            raise ValueError(f"PlanConfig.depth must be an integer in 0..4, got {self.depth!r}")
        try:
            object.__setattr__(self, "human_noise", HumanNoise(self.human_noise))
        except ValueError:
            raise ValueError(f"PlanConfig.human_noise must be one of {[m.value for m in HumanNoise]}, "
                             f"got {self.human_noise!r}") from None
        try:
            object.__setattr__(self, "actions", ActionSet(self.actions))
        except ValueError:
            raise ValueError(f"PlanConfig.actions must be one of {[m.value for m in ActionSet]}, "
                             f"got {self.actions!r}") from None
        try:
            object.__setattr__(self, "opponent_mode", OpponentMode(self.opponent_mode))
        except ValueError:
            raise ValueError(f"PlanConfig.opponent_mode must be one of {OPPONENT_MODES}, "
                             f"got {self.opponent_mode!r}") from None
        try:
            object.__setattr__(self, "kinematic_mode", KinematicMode(self.kinematic_mode))
        except ValueError:
            modes = [m.value for m in KinematicMode]
            raise ValueError(f"PlanConfig.kinematic_mode must be one of {modes}, got {self.kinematic_mode!r}") from None
        if self.time_budget is not None and not (math.isfinite(self.time_budget) and self.time_budget > 0):
            raise ValueError(f"PlanConfig.time_budget must be a positive number of seconds, got {self.time_budget!r}")
        if not (math.isfinite(self.w) and self.w >= 0):
            raise ValueError(f"PlanConfig.w must be a finite number ≥ 0, got {self.w!r}")
        if self.node_budget is not None and not (isinstance(self.node_budget, int) and self.node_budget >= 0):
            raise ValueError(f"PlanConfig.node_budget must be an integer ≥ 0 or None, got {self.node_budget!r}")
        for name, low in (("candidates", 1), ("samples", 1), ("safeties", 0), ("placements", 1),
                          ("suggestions", 1), ("max_batch", 1), ("safety_screen", 0), ("root_safeties", 0), ("halving_samples", 1),
                          ("halving_keep", 1)):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= low):
                raise ValueError(f"PlanConfig.{name} must be an integer ≥ {low}, got {value!r}")
        if not self.intensities or not all(math.isfinite(f) and f > 0 for f in self.intensities):
            raise ValueError(f"PlanConfig.intensities must be positive factors, got {self.intensities!r}")
        if self.indirect_below is not None and not (
                isinstance(self.indirect_below, int | float) and 0.0 <= self.indirect_below <= 1.0):
            raise ValueError(f"PlanConfig.indirect_below must be a probability in [0, 1] or None, "
                             f"got {self.indirect_below!r}")
        if not all(math.isfinite(b) and abs(b) <= 0.5 for b in self.spins):
            raise ValueError(f"PlanConfig.spins must be top offsets within ±0.5 R, got {self.spins!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"PlanConfig.seed must be an integer ≥ 0, got {self.seed!r}")

    def to_dict(self) -> dict:
        """Every knob as JSON: the human model by ``HumanModel.to_dict`` plus its noise, the
        other dataclasses field by field, enumerations by value."""

        def plain(value):
            if isinstance(value, Enum):
                return value.value
            if isinstance(value, tuple | list):
                return [plain(v) for v in value]
            if isinstance(value, dict):
                return {k: plain(v) for k, v in value.items()}
            return value

        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "human":
                value = {**value.to_dict(), "skill": asdict(value.skill)}
            elif is_dataclass(value):
                value = asdict(value)
            out[f.name] = plain(value)
        return out

    @property
    def budget(self) -> int:
        """The node budget in force (``node_budget``, or the action set's)."""
        return NODE_BUDGET[self.actions] if self.node_budget is None else self.node_budget

    @property
    def constrained(self) -> bool:
        """The planner restricts the robot to the angles it can reach."""
        return self.kinematic_mode in (KinematicMode.WITHOUT_REPOSITIONING, KinematicMode.WITH_REPOSITIONING)

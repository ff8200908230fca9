"""Who judges a pot's chance, and how (SPEC §5, §7, §8).

The robot judges by Ps (11) with its σθ, over the angles it can reach when constrained;
the human by Ph = fp(κh) (16) of a human model; in the ``rational`` opponent mode the
human is judged by Ps (11) with the human's σθ.  A ``Judge`` carries that choice to the
candidate shots (``planner.shots.actions``) and to the compiled leaf grid as a kernel
code (``planner.shots.grid``).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from planner.game.skill import PlayerSkill
from planner.robot.reach import DEFAULT_PROFILE, RobotProfile
from planner.shots.grid import ShotGrid, ps_code
from planner.shots.probability import pocket_probability


class JudgeKind(str, Enum):
    ROBOT = "robot"  # Ps (11), the robot's σθ, its reach when constrained
    HUMAN = "human"  # Ph = fp(κh) (16) of the judge's model
    RATIONAL = "rational"  # Ps (11) with the human's σθ


class PotModel(Protocol):
    """A pot-probability model as a judge uses it (``planner.human.model.HumanModel``):
    Ph of the shot's geometry, and ``weighed`` by the stroke's features when it has
    ``weaknesses`` (``planner.shots.features``)."""

    weaknesses: tuple
    per_shot: bool  # some weakness depends on the stroke, not only on the cue ball's position

    def pocket_probability(self, d1, d2, cut) -> np.ndarray: ...

    def weighed(self, ph: np.ndarray, features) -> np.ndarray: ...

    def kernel_code(self) -> np.ndarray: ...

    def grid_probability(self, grid: ShotGrid, table=None, positions: np.ndarray | None = None) -> np.ndarray: ...

    def stance_factor(self, table, cue_xy: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Judge:
    """How one player's pot chances are judged: ``kind``; ``skill`` (σθ for Ps);
    ``model`` (Ph, for HUMAN); ``constrained`` and ``profile`` (the robot's reach)."""

    kind: JudgeKind
    skill: PlayerSkill
    model: PotModel | None = None
    constrained: bool = False
    profile: RobotProfile = DEFAULT_PROFILE

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", JudgeKind(self.kind))
        if self.kind == JudgeKind.HUMAN and self.model is None:
            raise ValueError("Judge: a human judge needs a model (Ph)")

    def kernel_code(self) -> np.ndarray:
        """The measure for ``planner.shots.grid.best_shot``."""
        if self.kind != JudgeKind.HUMAN:
            return ps_code(self.skill.sigma_theta)
        return self.model.kernel_code()

    def grid_probability(self, grid: ShotGrid) -> np.ndarray:
        """Pot probability of every shot of a ShotGrid (N, 16, 6), 0 where not ok."""
        if self.kind == JudgeKind.HUMAN:
            return self.model.grid_probability(grid)
        sigma = self.skill.sigma_theta
        return np.where(grid.ok, pocket_probability(grid.lo, grid.hi, grid.aim, sigma), 0.0)

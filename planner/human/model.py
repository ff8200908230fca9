"""The human as the robot models them (SPEC §7): how well they pot, how they choose —
the model's parameters and their JSON form; the choice itself is ``planner.human.choice``.

- Pocket probability Ph = fp(κh) (16)/(17), κh of (15) (fitted coefficients swappable);
- the choice: the stroke c that maximises the human's own perceived value one stroke
  ahead, Q̃h(c) = Ph(c) · (1 + γh · max_c' Ph(c' | S'_c)), S'_c the table after c is played
  as planned (simulated without noise).  γh = 0 picks the stroke the human perceives as
  easiest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.game.skill import HUMAN_DEFAULT, PlayerSkill
from planner.shots.difficulty import (
    HUMAN_DIFFICULTY_DEFAULT,
    HumanDifficultyCoeffs,
    human_difficulty,
)
from planner.shots.grid import ShotGrid, ph_code
from planner.shots.probability import PLAYER_ONE, PocketProbabilityMap


@dataclass(frozen=True)
class HumanModel:
    """gamma: γh of the choice (and the discount of human turns in the search);
    fp: Ph as a function of κh; coeffs: κh's coefficients; skill: execution noise."""

    gamma: float = HUMAN_DEFAULT.gamma
    fp: PocketProbabilityMap = PLAYER_ONE
    coeffs: HumanDifficultyCoeffs = HUMAN_DIFFICULTY_DEFAULT
    skill: PlayerSkill = field(default=HUMAN_DEFAULT)

    def __post_init__(self) -> None:
        if not (isinstance(self.gamma, int | float) and math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0):
            raise ValueError(f"HumanModel.gamma must lie in [0, 1], got {self.gamma!r}")

    def pocket_probability(self, d1, d2, cut) -> np.ndarray:
        """Ph = fp(κh(d1, d2, θc)) (16), broadcasting."""
        return self.fp(human_difficulty(d1, d2, cut, self.coeffs))

    def kernel_code(self) -> np.ndarray:
        """This Ph as ``planner.shots.grid``'s kernel code (``ph_code``)."""
        c = self.coeffs
        return ph_code(c.c1, c.c2, c.c30, c.c31, self.fp.slope, self.fp.intercept, self.fp.ceiling)

    def grid_probability(self, grid: ShotGrid) -> np.ndarray:
        """Ph of every shot of a ShotGrid (N, 16, 6); 0 where the shot is not ok."""
        with np.errstate(divide="ignore", invalid="ignore"):
            ph = self.pocket_probability(grid.d1, grid.d2, grid.cut)
        return np.where(grid.ok, ph, 0.0)

    def to_dict(self) -> dict:
        c = self.coeffs
        return {
            "gamma": self.gamma,
            "fp": self.fp.to_dict(),
            "coeffs": {"c1": c.c1, "c2": c.c2, "c30": c.c30, "c31": c.c31},
        }

    @classmethod
    def from_dict(cls, data: dict, skill: PlayerSkill = HUMAN_DEFAULT) -> HumanModel:
        """The model of ``to_dict`` (the execution noise is not part of it: ``skill``).
        Raises ModelFieldError naming the field (e.g. ``fp.slope``) and the problem."""
        fp, coeffs = _section(data, "fp"), _section(data, "coeffs")
        gamma = _number(data, "gamma")
        if not 0.0 <= gamma <= 1.0:
            raise ModelFieldError("gamma", f"must lie in [0, 1], got {gamma!r}")
        ceiling = _number(fp, "ceiling", "fp.") if "ceiling" in fp else 1.0
        if not 0.0 < ceiling <= 1.0:
            raise ModelFieldError("fp.ceiling", f"must lie in (0, 1], got {ceiling!r}")
        difficulty = fp.get("difficulty", "kappa_h")
        if difficulty != "kappa_h":
            raise ModelFieldError("fp.difficulty", f"the planner feeds fp with κh, so it must be 'kappa_h', "
                                                   f"got {difficulty!r}")
        return cls(
            gamma=gamma,
            fp=PocketProbabilityMap(_number(fp, "slope", "fp."), _number(fp, "intercept", "fp."), ceiling=ceiling),
            coeffs=HumanDifficultyCoeffs(*(_number(coeffs, k, "coeffs.") for k in ("c1", "c2", "c30", "c31"))),
            skill=skill,
        )


class ModelFieldError(ValueError):
    """A bad field of a human model's dict: ``field`` (dotted path) and ``problem``."""

    def __init__(self, field_: str, problem: str) -> None:
        super().__init__(f"{field_}: {problem}")
        self.field = field_
        self.problem = problem


def _section(data: dict, name: str) -> dict:
    if name not in data:
        raise ModelFieldError(name, "missing")
    if not isinstance(data[name], dict):
        raise ModelFieldError(name, f"expected an object, got {data[name]!r}")
    return data[name]


def _number(obj: dict, key: str, prefix: str = "") -> float:
    if key not in obj:
        raise ModelFieldError(prefix + key, "missing")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ModelFieldError(prefix + key, f"expected a finite number, got {value!r}")
    return float(value)

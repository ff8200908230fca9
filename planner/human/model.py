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
from planner.shots.features import FEATURES, StrokeFeatures, cushion_gap, stroke_features
from planner.shots.grid import ShotGrid, ph_code
from planner.shots.probability import PLAYER_ONE, PocketProbabilityMap

#: Two ball diameters (m): how near a cushion the cue ball must lie for ``rail-shy``.
TWO_DIAMETERS = 4 * 0.028575
#: Features that depend on the cue ball's position only: the leaves apply them per state.
CUE_POSITION_FEATURES = ("cue_rail",)
FACTOR_MAX = 10.0  # a fitted multiplier may exceed 1 (a strength); Ph stays capped at 1


@dataclass(frozen=True)
class Weakness:
    """A weakness (or strength) the geometry of the shot does not show (SPEC §7.4): Ph ×
    ``factor`` for a stroke whose ``feature`` (``planner.shots.features.FEATURES``) lies in
    [lo, hi).  ``label`` names it for people ("cue ball on a cushion")."""

    feature: str
    lo: float
    hi: float
    factor: float
    label: str = ""

    def __post_init__(self) -> None:
        if self.feature not in FEATURES:
            raise ValueError(f"Weakness.feature must be one of {FEATURES}, got {self.feature!r}")
        if not (isinstance(self.factor, int | float) and math.isfinite(self.factor) and 0.0 <= self.factor <= FACTOR_MAX):
            raise ValueError(f"Weakness.factor must lie in [0, {FACTOR_MAX}], got {self.factor!r}")
        if math.isnan(self.lo) or math.isnan(self.hi) or not self.lo < self.hi:
            raise ValueError(f"Weakness bounds must satisfy lo < hi, got [{self.lo!r}, {self.hi!r})")

    def applies(self, values: np.ndarray) -> np.ndarray:
        """(n,) bool: the feature's ``values`` lie in [lo, hi)."""
        return (values >= self.lo) & (values < self.hi)

    def to_dict(self) -> dict:
        out = {"feature": self.feature, "lo": _finite_or_none(self.lo), "hi": _finite_or_none(self.hi),
               "factor": self.factor}
        return out | ({"label": self.label} if self.label else {})

    @classmethod
    def from_dict(cls, data: dict, prefix: str) -> Weakness:
        if not isinstance(data, dict):
            raise ModelFieldError(prefix.rstrip("."), f"expected an object, got {data!r}")
        feature = data.get("feature")
        if feature not in FEATURES:
            raise ModelFieldError(prefix + "feature", f"must be one of {FEATURES}, got {feature!r}")
        lo = -math.inf if data.get("lo") is None else _number(data, "lo", prefix)
        hi = math.inf if data.get("hi") is None else _number(data, "hi", prefix)
        label = data.get("label", "")
        if not isinstance(label, str):
            raise ModelFieldError(prefix + "label", f"expected text, got {label!r}")
        try:
            return cls(feature, lo, hi, _number(data, "factor", prefix), label)
        except ValueError as err:
            if isinstance(err, ModelFieldError):
                raise
            raise ModelFieldError(prefix.rstrip("."), str(err)) from None


def RailWeakness(factor: float = 0.5, distance: float = TWO_DIAMETERS) -> Weakness:
    """The ``rail-shy`` weakness: Ph × ``factor`` whenever the cue ball lies within
    ``distance`` (m, default two ball diameters) of a cushion nose."""
    if not (math.isfinite(distance) and distance > 0):
        raise ValueError(f"RailWeakness.distance must be a positive length (m), got {distance!r}")
    return Weakness("cue_rail", -math.inf, distance, factor, "cue ball on a cushion")


@dataclass(frozen=True)
class HumanModel:
    """gamma: γh of the choice (and the discount of human turns in the search);
    fp: Ph as a function of κh; coeffs: κh's coefficients; skill: execution noise;
    weaknesses: Ph's multipliers by stroke features, Ph = fp(κh) · Π factor over the
    weaknesses that apply (capped at 1), applied to the human's pots at a node and at the
    leaves (per state where they are all ``CUE_POSITION_FEATURES``, else per shot over the
    leaf's whole grid: ``per_shot``); none: the geometric model."""

    gamma: float = HUMAN_DEFAULT.gamma
    fp: PocketProbabilityMap = PLAYER_ONE
    coeffs: HumanDifficultyCoeffs = HUMAN_DIFFICULTY_DEFAULT
    skill: PlayerSkill = field(default=HUMAN_DEFAULT)
    weaknesses: tuple[Weakness, ...] = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.gamma, int | float) and math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0):
            raise ValueError(f"HumanModel.gamma must lie in [0, 1], got {self.gamma!r}")
        object.__setattr__(self, "weaknesses", tuple(self.weaknesses))
        for w in self.weaknesses:
            if not isinstance(w, Weakness):
                raise TypeError(f"HumanModel.weaknesses must hold Weakness entries, got {w!r}")

    @property
    def rail(self) -> Weakness | None:
        """The weakness near the cushions (``cue_rail``), if any."""
        return next((w for w in self.weaknesses if w.feature == "cue_rail"), None)

    def shot_factor(self, features: StrokeFeatures) -> np.ndarray:
        """(n,) the product of the factors of the weaknesses that apply to each stroke."""
        out = np.ones(len(features))
        for w in self.weaknesses:
            out *= np.where(w.applies(features.column(w.feature)), w.factor, 1.0)
        return out

    def weighed(self, ph: np.ndarray, features: StrokeFeatures) -> np.ndarray:
        """Ph of strokes with these features: ``ph`` (their fp(κh)) times their factor, capped at 1."""
        return np.minimum(np.asarray(ph, dtype=np.float64) * self.shot_factor(features), 1.0)

    @property
    def per_shot(self) -> bool:
        """Some weakness depends on the stroke, not only on where the cue ball lies: the
        leaves must weigh it shot by shot (``grid_probability`` with positions)."""
        return any(w.feature not in CUE_POSITION_FEATURES for w in self.weaknesses)

    def stance_factor(self, table, cue_xy: np.ndarray) -> np.ndarray:
        """(n,) the factor on Ph of any stroke played with the cue ball at cue_xy (n, 2):
        the product over the weaknesses of ``CUE_POSITION_FEATURES`` (1 without any)."""
        cue_xy = np.asarray(cue_xy, dtype=np.float64).reshape(-1, 2)
        out = np.ones(len(cue_xy))
        for w in self.weaknesses:
            if w.feature == "cue_rail":
                out *= np.where(w.applies(cushion_gap(table, cue_xy)), w.factor, 1.0)
        return out

    def pocket_probability(self, d1, d2, cut) -> np.ndarray:
        """Ph = fp(κh(d1, d2, θc)) (16), broadcasting."""
        return self.fp(human_difficulty(d1, d2, cut, self.coeffs))

    def kernel_code(self) -> np.ndarray:
        """This Ph as ``planner.shots.grid``'s kernel code (``ph_code``)."""
        c = self.coeffs
        return ph_code(c.c1, c.c2, c.c30, c.c31, self.fp.slope, self.fp.intercept, self.fp.ceiling)

    def grid_probability(self, grid: ShotGrid, table=None, positions: np.ndarray | None = None,
                         impulse: float | None = None) -> np.ndarray:
        """Ph of every shot of a ShotGrid (N, 16, 6); 0 where the shot is not ok.  With
        ``table`` and the grid's ``positions`` (N, 16, 2) the weaknesses apply per shot
        (``grid_factor``)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            ph = self.pocket_probability(grid.d1, grid.d2, grid.cut)
            if self.weaknesses and table is not None and positions is not None:
                ph = np.minimum(ph * self.grid_factor(table, positions, grid, impulse), 1.0)
        return np.where(grid.ok, ph, 0.0)

    def grid_factor(self, table, positions: np.ndarray, grid: ShotGrid, impulse: float | None = None) -> np.ndarray:
        """(N, 16, 6) the weaknesses' factor of every shot of a ShotGrid of the states
        ``positions`` (N, 16, 2), each played at its θaim (the features of
        ``planner.shots.features``; ``speed`` from ``impulse`` when given, else its
        weaknesses do not apply: the grid has no impulse).  Where a shot is not ok the
        factor is 1."""
        shape = grid.aim.shape
        cue = np.broadcast_to(positions[:, None, None, 0, :], (*shape, 2)).reshape(-1, 2)
        obj = np.broadcast_to(positions[:, :, None, :], (*shape, 2)).reshape(-1, 2)
        pocket = np.broadcast_to(np.arange(shape[2]), shape).reshape(-1)
        ok = grid.ok.reshape(-1)
        out = np.ones(ok.size)
        if not ok.any():
            return out.reshape(shape)
        rows = np.flatnonzero(ok)
        f = stroke_features(table, cue[rows], grid.aim.reshape(-1)[rows], 1.0 if impulse is None else impulse,
                            obj[rows], pocket[rows], grid.d1.reshape(-1)[rows], grid.d2.reshape(-1)[rows],
                            grid.cut.reshape(-1)[rows])
        factor = np.ones(len(rows))
        for w in self.weaknesses:
            if w.feature != "speed" or impulse is not None:
                factor *= np.where(w.applies(f.column(w.feature)), w.factor, 1.0)
        out[rows] = factor
        return out.reshape(shape)

    def to_dict(self) -> dict:
        c = self.coeffs
        out = {
            "gamma": self.gamma,
            "fp": self.fp.to_dict(),
            "coeffs": {"c1": c.c1, "c2": c.c2, "c30": c.c30, "c31": c.c31},
        }
        if self.weaknesses:
            out["weaknesses"] = [w.to_dict() for w in self.weaknesses]
        return out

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
        weaknesses = []
        if "rail" in data:  # the form before the weaknesses (one rail-shy entry)
            section = _section(data, "rail")
            try:
                weaknesses.append(RailWeakness(_number(section, "factor", "rail."),
                                               _number(section, "distance", "rail.")))
            except ValueError as err:
                if isinstance(err, ModelFieldError):
                    raise
                raise ModelFieldError("rail", str(err)) from None
        listed = data.get("weaknesses", [])
        if not isinstance(listed, list):
            raise ModelFieldError("weaknesses", f"expected a list, got {listed!r}")
        weaknesses += [Weakness.from_dict(w, f"weaknesses.{i}.") for i, w in enumerate(listed)]
        return cls(
            gamma=gamma,
            fp=PocketProbabilityMap(_number(fp, "slope", "fp."), _number(fp, "intercept", "fp."), ceiling=ceiling),
            coeffs=HumanDifficultyCoeffs(*(_number(coeffs, k, "coeffs.") for k in ("c1", "c2", "c30", "c31"))),
            skill=skill,
            weaknesses=tuple(weaknesses),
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


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None

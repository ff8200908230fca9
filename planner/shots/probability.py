"""Pocket probability (SPEC §5): Ps from the AAD and the player's angle noise, Ph from κh.

- ``pocket_probability``: eq. (11), Ps = Φ((θu − μθ)/σθ) − Φ((θl − μθ)/σθ), vectorised
  over candidates; σp is small against the impulse window, so the impulse integral of
  (10) is taken as 1.
- ``pocket_probability_within``: Ps over [θl, θu] ∩ the robot's admissible angles (a union
  of intervals, SPEC §5/§6); ``pocket_probability_within_rows`` the same for many strokes.
- ``matching_sigma``: the inverse of (11) at a centred aim — the angle noise σ* whose
  Ps over an AAD of half-width h is a given p: 2Φ(h/σ*) − 1 = p (how a human-like player
  whose pot probability is its fp(κh) executes, SPEC §10).
- ``PocketProbabilityMap``: the human's fp of (16)/(17), a linear map of the difficulty
  capped at 1 (and floored at 0); the paper's player one is the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

from planner.robot.reach import circle_set, intersect_one


def pocket_probability(theta_l, theta_u, mu, sigma) -> np.ndarray:
    """Eq. (11): the probability that θ ~ N(μ, σ²) falls in [θl, θu] (radians).

    Broadcasts over arrays; NaN bounds (an empty AAD) give 0.  σ = 0 gives 1 inside and
    0 outside (a noiseless player).
    """
    lo = np.asarray(theta_l, dtype=np.float64)
    hi = np.asarray(theta_u, dtype=np.float64)
    mu = np.asarray(mu, dtype=np.float64)
    sigma = np.asarray(sigma, dtype=np.float64)
    if np.any(sigma < 0):
        raise ValueError("sigma must be ≥ 0")
    with np.errstate(divide="ignore", invalid="ignore"):
        p = ndtr((hi - mu) / sigma) - ndtr((lo - mu) / sigma)
        inside = ((mu >= lo) & (mu <= hi)).astype(np.float64)
    p = np.where(sigma > 0, p, inside)
    return np.where(np.isnan(lo) | np.isnan(hi), 0.0, np.clip(p, 0.0, 1.0))


def pocket_probability_within(
    theta_l: float, theta_u: float, mu: float, sigma: float, admissible: np.ndarray | None
) -> float:
    """Ps of one stroke over [θl, θu] ∩ ``admissible`` ((n, 2) intervals, radians, from
    ``kinematics.admissible_intervals``); ``admissible=None`` means unconstrained.  An
    empty AAD (θu < θl, e.g. a rounding-thin one) gives 0, as (11) does unconstrained."""
    if math.isnan(theta_l) or math.isnan(theta_u) or theta_u < theta_l:
        return 0.0
    if admissible is None:
        return float(pocket_probability(theta_l, theta_u, mu, sigma))
    return float(pocket_probability_within_rows([theta_l], [theta_u], [mu], sigma, admissible)[0])


def pocket_probability_within_rows(theta_l, theta_u, mu, sigma: float, admissible: np.ndarray) -> np.ndarray:
    """(n,) ``pocket_probability_within`` of n strokes over one admissible set: the same
    numbers, with the set prepared once and one vectorised Φ over every piece."""
    lo = np.asarray(theta_l, dtype=np.float64)
    hi = np.asarray(theta_u, dtype=np.float64)
    mu = np.asarray(mu, dtype=np.float64)
    circle = circle_set(admissible)
    owner, pieces = [], []
    for r, (a, b) in enumerate(zip(lo.tolist(), hi.tolist())):
        if math.isnan(a) or math.isnan(b) or b < a:
            continue
        got = intersect_one(a, b, circle)
        owner += [r] * len(got)
        pieces += got
    out = np.zeros(len(lo))
    if not pieces:
        return out
    owner = np.array(owner)
    arr = np.array(pieces)
    p = pocket_probability(arr[:, 0], arr[:, 1], mu[owner], sigma)
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    ends = np.r_[starts[1:], len(owner)]
    for s, e in zip(starts.tolist(), ends.tolist()):
        out[owner[s]] = float(np.sum(p[s:e]))  # np.sum per row: the summation order of the one-row call
    return out


#: Decision: the range σ* is clamped into, rad — 0.01° (p → 1: a near-perfect cue) to 10°
#: (p → 0: a shot the player all but never makes).
MATCHED_SIGMA_RANGE = (math.radians(0.01), math.radians(10.0))


def matching_sigma(half_width, p, sigma_range: tuple[float, float] = MATCHED_SIGMA_RANGE) -> np.ndarray:
    """σ* with 2Φ(h/σ*) − 1 = p: the angle noise (rad) under which an aim at the centre
    of an AAD of half-width ``half_width`` (rad) pots with probability ``p`` (eq. (11)
    inverted), clamped into ``sigma_range``.  Broadcasts; p ≥ 1 gives the low end, p ≤ 0,
    a NaN or non-positive half-width the high end."""
    h = np.asarray(half_width, dtype=np.float64)
    q = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    lo, hi = sigma_range
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = h / ndtri(0.5 * (1.0 + q))
    sigma = np.where(np.isnan(sigma) | ~(h > 0), hi, sigma)
    return np.clip(sigma, lo, hi)


@dataclass(frozen=True)
class PocketProbabilityMap:
    """fp of (16)/(17): P = clip(slope · κ + intercept, 0, ceiling).

    Default: the paper's player one, fp(κh) = 0.36 κh + 0.27, which reaches 1 at
    κh ≈ 2.02.  ``difficulty`` names the measure fp was fitted on ("kappa_h", "kappa" or
    "aad"); the planner feeds it κh.  ``ceiling`` (beyond the paper; default 1, the
    paper's cap): the player's pot rate on the easiest shots, 1 − λ for a fitted lapse
    rate λ (``planner.human.pocket_fit.fit_capped_line_mle``).
    """

    slope: float = 0.36
    intercept: float = 0.27
    difficulty: str = "kappa_h"
    ceiling: float = 1.0

    def __post_init__(self) -> None:
        for name in ("slope", "intercept"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"PocketProbabilityMap.{name} must be a finite number, got {value!r}")
        if not (isinstance(self.ceiling, int | float) and 0.0 < self.ceiling <= 1.0):
            raise ValueError(f"PocketProbabilityMap.ceiling must lie in (0, 1], got {self.ceiling!r}")
        if self.difficulty not in ("kappa_h", "kappa", "aad"):
            raise ValueError(
                f"PocketProbabilityMap.difficulty must be 'kappa_h', 'kappa' or 'aad', got {self.difficulty!r}"
            )

    @property
    def saturation(self) -> float:
        """The difficulty at which fp reaches its ceiling (inf for a non-positive slope)."""
        return (self.ceiling - self.intercept) / self.slope if self.slope > 0 else math.inf

    def __call__(self, difficulty) -> np.ndarray:
        """fp of ``difficulty`` (any shape), clipped to [0, ceiling]; an unknown difficulty (NaN)
        pots with 0, an infinite one (κh of a shot at distance 0) at fp's limit there."""
        d = np.asarray(difficulty, dtype=np.float64)
        with np.errstate(invalid="ignore"):
            p = self.slope * d + self.intercept
        p = np.where(np.isinf(d) & (self.slope == 0.0), self.intercept, p)  # (0 · ∞)
        return np.where(np.isnan(d), 0.0, np.clip(p, 0.0, self.ceiling))

    def to_dict(self) -> dict:
        return {"slope": self.slope, "intercept": self.intercept, "difficulty": self.difficulty,
                "ceiling": self.ceiling}

    @classmethod
    def from_dict(cls, data: dict) -> PocketProbabilityMap:
        return cls(float(data["slope"]), float(data["intercept"]), str(data.get("difficulty", "kappa_h")),
                   float(data.get("ceiling", 1.0)))


PLAYER_ONE = PocketProbabilityMap()

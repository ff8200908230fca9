"""Learning a player's weaknesses from their strokes (SPEC §7.4): Ph = fp(κh) · Π m_k over
the candidate features k that apply to a stroke (``CANDIDATES``: indicator features of
``planner.shots.features``), fitted by maximum likelihood, a feature entering only where
the data support it.

- The model: P(pot) = min(1, fp(κh) · exp(Σ_k β_k x_k)), fp the capped line with a lapse
  rate of ``pocket_fit`` (slope, intercept, λ: fitted jointly with the β), x_k ∈ {0, 1}
  whether candidate k applies, m_k = exp(β_k) its multiplier.
- Selection, forward: at each step every candidate not yet in is tried with fp and the
  others held (a 1-D fit of its β); the one that lowers the criterion most is refitted
  jointly with everything, and kept when the joint fit lowers the criterion against the
  model without it (refitted from the joint fit's fp too, so an optimiser's slack is not
  taken for evidence); the search stops when none does.  ``criterion``: ``ebic`` (default:
  the extended BIC of Chen & Chen 2008, −2 log L + k ln n + 2 ln C(K, j) with j of the K
  candidates in, so the penalty grows with the number of features the search may choose
  from: with plain BIC the best of nine null features got in on a 300-stroke log of the
  plain human-like player), ``bic`` (−2 log L + k ln n), ``aic`` (−2 log L + 2k) or ``cv``
  (5-fold held-out log-loss).  A candidate applying to fewer than
  ``MIN_SUPPORT`` strokes (or to all but that many) is not tried.
- Intervals: for each selected m_k the 95 % profile-likelihood interval, fp held at the
  fit (the other β re-optimised), where −2 log L rises by 3.84.

``FeatureFit.describe()`` names what was found for people ("cue ball on a cushion: pot
chance × 0.52 [0.44, 0.61]").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize, minimize_scalar

from planner.human.data.strokes import StrokeLog
from planner.human.model import TWO_DIAMETERS, Weakness
from planner.human.pocket_fit import LAPSE_MAX, fit_capped_line_mle
from planner.shots.difficulty import (
    HUMAN_DIFFICULTY_DEFAULT,
    HumanDifficultyCoeffs,
    human_difficulty,
)
from planner.shots.features import StrokeFeatures
from planner.shots.probability import PocketProbabilityMap

_R = TWO_DIAMETERS / 4
#: The features the fit may find, as weaknesses with factor 1 (the fit sets it).
CANDIDATES: tuple[Weakness, ...] = (
    Weakness("cue_rail", -math.inf, TWO_DIAMETERS, 1.0, "cue ball on a cushion"),
    Weakness("cue_back", -math.inf, TWO_DIAMETERS, 1.0, "no room behind the cue ball"),
    Weakness("cue_back", 0.7, math.inf, 1.0, "cue ball out of reach"),
    Weakness("cut", math.radians(30.0), math.radians(45.0), 1.0, "cut of 30–45°"),
    Weakness("cut", math.radians(45.0), math.inf, 1.0, "cut beyond 45°"),
    Weakness("object_rail", -math.inf, 3 * _R, 1.0, "object ball on a cushion"),
    Weakness("side_pocket", 0.5, math.inf, 1.0, "side pocket"),
    Weakness("approach", math.radians(45.0), math.inf, 1.0, "steep approach to the pocket"),
    Weakness("speed", 2.5, math.inf, 1.0, "hard stroke"),
)
CRITERIA = ("ebic", "bic", "aic", "cv")
MIN_SUPPORT = 20
BETA_BOUND = math.log(10.0)  # |β| ≤ ln 10: a factor in [0.1, 10]
CHI2_95 = 3.841458820694124
_EPS = 1e-9
_FOLDS = 5


@dataclass(frozen=True)
class FoundWeakness:
    """A selected feature: its factor (the fitted multiplier), 95 % interval, and the
    strokes it applies to (``n``) and their pot rate."""

    candidate: Weakness
    factor: float
    ci95: tuple[float, float]
    n: int
    pot_rate: float

    @property
    def weakness(self) -> Weakness:
        c = self.candidate
        return Weakness(c.feature, c.lo, c.hi, min(self.factor, 10.0), c.label)

    def describe(self) -> str:
        lo, hi = self.ci95
        return f"{self.candidate.label}: pot chance × {self.factor:.2f} [{lo:.2f}, {hi:.2f}] ({self.n} strokes)"

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.candidate.label, "weakness": self.weakness.to_dict(), "factor": self.factor,
                "ci95": list(self.ci95), "n": self.n, "pot_rate": self.pot_rate}


@dataclass(frozen=True)
class FeatureFit:
    """The selected features, the fp fitted with them, the criterion of each step."""

    found: tuple[FoundWeakness, ...]
    fp: PocketProbabilityMap
    criterion: str
    n_strokes: int
    log_likelihood: float
    steps: tuple[dict[str, Any], ...] = field(default=())

    @property
    def weaknesses(self) -> tuple[Weakness, ...]:
        return tuple(f.weakness for f in self.found)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(f.candidate.label for f in self.found)

    def describe(self) -> list[str]:
        if not self.found:
            return [f"no weakness beyond the shot's geometry ({self.n_strokes} strokes, {self.criterion})"]
        return [f.describe() for f in self.found]

    def to_dict(self) -> dict[str, Any]:
        return {"criterion": self.criterion, "n_strokes": self.n_strokes, "log_likelihood": self.log_likelihood,
                "fp": self.fp.to_dict(), "found": [f.to_dict() for f in self.found], "steps": list(self.steps),
                "summary": self.describe()}


def indicators(features: StrokeFeatures, candidates: tuple[Weakness, ...] = CANDIDATES) -> np.ndarray:
    """(n, K) float 0/1: candidate k applies to stroke i."""
    return np.column_stack([c.applies(features.column(c.feature)) for c in candidates]).astype(np.float64)


@dataclass
class _Data:
    kappa: np.ndarray
    hit: np.ndarray
    x: np.ndarray  # (n, K)

    def take(self, rows) -> _Data:
        return _Data(self.kappa[rows], self.hit[rows], self.x[rows])


def _fp_values(fp: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    slope, intercept, lapse = fp
    return np.minimum(np.clip(slope * kappa + intercept, 0.0, 1.0), 1.0 - min(max(lapse, 0.0), LAPSE_MAX))


def _nll(fp_vals: np.ndarray, beta: np.ndarray, x: np.ndarray, hit: np.ndarray) -> float:
    p = np.clip(fp_vals * np.exp(x @ beta), _EPS, 1.0 - _EPS)
    return float(-(hit * np.log(p) + (1.0 - hit) * np.log1p(-p)).sum())


def _fit(data: _Data, cols: list[int], fp0: np.ndarray, beta0: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Joint ML of fp (slope, intercept, λ) and the β of columns ``cols``."""
    x = data.x[:, cols]
    k = len(cols)

    def cost(p: np.ndarray) -> float:
        beta = np.clip(p[3:], -BETA_BOUND, BETA_BOUND)
        return _nll(_fp_values(p[:3], data.kappa), beta, x, data.hit)

    p0 = np.concatenate([fp0, beta0])
    best = p0, cost(p0)
    for _ in range(3):  # Nelder–Mead restarted from its best point until the cost stops falling
        run = minimize(cost, best[0], method="Nelder-Mead",
                       options={"xatol": 1e-6, "fatol": 1e-8, "maxiter": 800 * (3 + k)})
        if run.fun >= best[1] - 1e-8:
            break
        best = run.x, float(run.fun)
    p = best[0]
    fp = np.array([p[0], p[1], min(max(p[2], 0.0), LAPSE_MAX)])
    return fp, np.clip(p[3:], -BETA_BOUND, BETA_BOUND), best[1]


def _one_more(data: _Data, fp: np.ndarray, cols: list[int], beta: np.ndarray, j: int) -> float:
    """−log L with candidate j added, fp and the other β held (a 1-D fit of its β)."""
    fv = _fp_values(fp, data.kappa) * np.exp(data.x[:, cols] @ beta)
    xj = data.x[:, j:j + 1]
    run = minimize_scalar(lambda b: _nll(fv, np.array([b]), xj, data.hit), bounds=(-BETA_BOUND, BETA_BOUND),
                          method="bounded", options={"xatol": 1e-6})
    return float(run.fun)


def _score(criterion: str, data: _Data, cols: list[int], fp: np.ndarray, beta: np.ndarray, nll: float) -> float:
    n, k = len(data.hit), 3 + len(cols)
    if criterion == "ebic":
        return 2.0 * nll + k * math.log(n) + 2.0 * math.log(math.comb(data.x.shape[1], len(cols)))
    if criterion == "bic":
        return 2.0 * nll + k * math.log(n)
    if criterion == "aic":
        return 2.0 * nll + 2.0 * k
    folds = np.arange(n) % _FOLDS
    total = 0.0
    for f in range(_FOLDS):
        train, test = data.take(folds != f), data.take(folds == f)
        fp_f, beta_f, _ = _fit(train, cols, fp, beta)
        total += _nll(_fp_values(fp_f, test.kappa), beta_f, test.x[:, cols], test.hit)
    return 2.0 * total


def _interval(data: _Data, fp: np.ndarray, cols: list[int], beta: np.ndarray, i: int, nll: float) -> tuple[float, float]:
    """The 95 % profile interval of exp(β_i), fp held, the other β re-optimised."""
    fv = _fp_values(fp, data.kappa)
    x = data.x[:, cols]
    others = [j for j in range(len(cols)) if j != i]

    def profile(b: float) -> float:
        if not others:
            return _nll(fv, np.array([b]), x, data.hit)

        def cost(rest: np.ndarray) -> float:
            full = beta.copy()
            full[others] = rest
            full[i] = b
            return _nll(fv, full, x, data.hit)

        return float(minimize(cost, beta[others], method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-7}).fun)

    base = profile(beta[i])

    def excess(b: float) -> float:
        return 2.0 * (profile(b) - base) - CHI2_95

    ends = []
    for bound in (-BETA_BOUND, BETA_BOUND):
        ends.append(bound if excess(bound) < 0 else brentq(excess, beta[i], bound, xtol=1e-5))
    return float(math.exp(ends[0])), float(math.exp(ends[1]))


def fit_features(
    log: StrokeLog,
    coeffs: HumanDifficultyCoeffs = HUMAN_DIFFICULTY_DEFAULT,
    *,
    criterion: str = "ebic",
    candidates: tuple[Weakness, ...] = CANDIDATES,
    start: PocketProbabilityMap | None = None,
    intervals: bool = True,
) -> FeatureFit:
    """Select and fit the weaknesses of the player of ``log`` (every record must carry its
    features; ``StrokeLog.has_features``).  ``start``: fp to start from (default: the
    capped-line MLE of the strokes)."""
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    features = log.features()
    a = log.arrays()
    kappa = np.asarray(human_difficulty(a["d1"], a["d2"], a["theta_c"], coeffs), dtype=np.float64)
    data = _Data(kappa, a["pocketed"].astype(np.float64), indicators(features, candidates))
    n = len(data.hit)
    if start is None:
        slope, intercept, lapse = fit_capped_line_mle(kappa, data.hit, (0.3, 0.2))
        fp = np.array([slope, intercept, lapse])
    else:
        fp = np.array([start.slope, start.intercept, 1.0 - start.ceiling])
    cols: list[int] = []
    beta = np.zeros(0)
    fp, beta, nll = _fit(data, cols, fp, beta)
    score = _score(criterion, data, cols, fp, beta, nll)
    steps = [{"added": None, "score": score, "log_likelihood": -nll}]
    support = data.x.sum(axis=0)
    while True:
        tried = [j for j in range(len(candidates))
                 if j not in cols and MIN_SUPPORT <= support[j] <= n - MIN_SUPPORT]
        if not tried:
            break
        j = min(tried, key=lambda j: _one_more(data, fp, cols, beta, j))
        fp_j, beta_j, nll_j = _fit(data, [*cols, j], fp, np.append(beta, 0.0))
        fp_b, beta_b, nll_b = _fit(data, cols, fp_j, beta_j[:-1])  # the model without j, searched from there too
        if nll_b < nll - 1e-9:  # a better optimum of the smaller model: compare against it
            fp, beta, nll = fp_b, beta_b, nll_b
            score = _score(criterion, data, cols, fp, beta, nll)
        score_j = _score(criterion, data, [*cols, j], fp_j, beta_j, nll_j)
        if score_j >= score:
            break
        cols, fp, beta, nll, score = [*cols, j], fp_j, beta_j, nll_j, score_j
        steps.append({"added": candidates[j].label, "score": score, "log_likelihood": -nll})
    found = []
    for i, j in enumerate(cols):
        ci = _interval(data, fp, cols, beta, i, nll) if intervals else (math.nan, math.nan)
        on = data.x[:, j] > 0
        found.append(FoundWeakness(candidates[j], float(math.exp(beta[i])), ci, int(on.sum()),
                                   float(data.hit[on].mean())))
    fp_map = PocketProbabilityMap(float(fp[0]), float(fp[1]), ceiling=1.0 - float(fp[2]))
    return FeatureFit(tuple(found), fp_map, criterion, n, -nll, tuple(steps))

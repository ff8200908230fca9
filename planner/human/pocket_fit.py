"""A player's pocket probability Ph = fp(κh) from recorded strokes (SPEC §7; paper §IV-2,
eqs. (16)–(17)), with the paper's comparison of AAD, κ and κh as predictors (Tables
III/IV, Fig. 4): binned pot rates, the capped line by least squares and by maximum
likelihood (with a lapse rate)."""


from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from scipy.optimize import least_squares, minimize

from planner.human.data.strokes import StrokeLog
from planner.human.kappa_fit import EQ15_PARAMS, json_float, kappa
from planner.shots.difficulty import (
    expert_difficulty,
)
from planner.shots.probability import PocketProbabilityMap

_N_BINS = 11


def pearson_r(x, y) -> float:
    """Pearson's correlation coefficient of two equal-length samples (NaN if either is
    constant or there are fewer than two points)."""
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"pearson_r: x and y differ in length ({x.size} vs {y.size})")
    if x.size < 2:
        return math.nan
    xc, yc = x - x.mean(), y - y.mean()
    denom = math.sqrt(float((xc * xc).sum()) * float((yc * yc).sum()))
    return float((xc * yc).sum() / denom) if denom > 0 else math.nan


@dataclass(frozen=True)
class Line:
    slope: float
    intercept: float

    def to_dict(self) -> dict[str, float]:
        return {"slope": self.slope, "intercept": self.intercept}


def _ols(x: np.ndarray, y: np.ndarray) -> Line | None:
    if x.size < 2 or np.ptp(x) == 0:
        return None
    slope, intercept = np.polyfit(x, y, 1)
    return Line(float(slope), float(intercept))


@dataclass(frozen=True)
class MeasureBins:
    """One difficulty measure (larger = easier) of a player's strokes, normalised by
    (x − lo)/(hi − lo) to [0, 1] and cut into equal bins (empty bins dropped).

    ``r_all`` / ``line_all``: Pearson's r and the least-squares line (normalised units)
    over the bin means; ``r_without_easiest`` / ``line_without_easiest``: the same without
    the bin of the easiest strokes (the highest non-empty bin) — Tables III and IV.
    """

    name: str
    lo: float
    hi: float
    n_strokes: int
    bin_index: tuple[int, ...]
    count: tuple[int, ...]
    mean_difficulty: tuple[float, ...]
    pocket_rate: tuple[float, ...]
    r_all: float
    r_without_easiest: float
    line_all: Line | None
    line_without_easiest: Line | None

    def unnormalised(self, x_norm) -> np.ndarray:
        return self.lo + np.asarray(x_norm) * (self.hi - self.lo)

    def to_dict(self) -> dict[str, Any]:
        return {
            "lo": self.lo, "hi": self.hi, "n_strokes": self.n_strokes,
            "bins": [{"bin": b, "count": n, "mean_difficulty_normalised": x, "pocket_rate": p}
                     for b, n, x, p in zip(self.bin_index, self.count, self.mean_difficulty, self.pocket_rate, strict=True)],
            "pearson_r": json_float(self.r_all),
            "pearson_r_without_easiest": json_float(self.r_without_easiest),
            "line": self.line_all.to_dict() if self.line_all else None,
            "line_without_easiest": self.line_without_easiest.to_dict() if self.line_without_easiest else None,
        }



def bin_measure(name: str, values, pocketed, n_bins: int = _N_BINS) -> MeasureBins:
    """Normalise ``values`` (n,) to [0, 1], cut into ``n_bins`` equal bins, and per bin the
    count, mean normalised difficulty and pocket rate; r and lines as in ``MeasureBins``."""
    x = np.asarray(values, dtype=np.float64).ravel()
    hit = np.asarray(pocketed, dtype=bool).ravel()
    if x.shape != hit.shape:
        raise ValueError(f"{name}: values and pocketed differ in length ({x.size} vs {hit.size})")
    if x.size == 0 or not np.isfinite(x).all():
        raise ValueError(f"{name}: need finite difficulty values for at least one stroke")
    lo, hi = float(x.min()), float(x.max())
    if hi <= lo:
        raise ValueError(f"{name}: every stroke has the same difficulty ({lo}); cannot normalise")
    xn = (x - lo) / (hi - lo)
    b = np.minimum((xn * n_bins).astype(np.int64), n_bins - 1)
    count = np.bincount(b, minlength=n_bins)
    used = np.flatnonzero(count)
    mean_x = np.bincount(b, weights=xn, minlength=n_bins)[used] / count[used]
    rate = np.bincount(b, weights=hit.astype(np.float64), minlength=n_bins)[used] / count[used]
    return MeasureBins(
        name=name, lo=lo, hi=hi, n_strokes=int(x.size),
        bin_index=tuple(int(i) for i in used), count=tuple(int(c) for c in count[used]),
        mean_difficulty=tuple(float(v) for v in mean_x), pocket_rate=tuple(float(v) for v in rate),
        r_all=pearson_r(mean_x, rate), r_without_easiest=pearson_r(mean_x[:-1], rate[:-1]),
        line_all=_ols(mean_x, rate), line_without_easiest=_ols(mean_x[:-1], rate[:-1]),
    )


def fit_capped_line(x, y, weights=None) -> tuple[float, float]:
    """Weighted least squares of y ≈ min(1, slope · x + intercept): (slope, intercept)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=np.float64)
    if x.size < 2 or np.ptp(x) == 0:
        raise ValueError("fit_capped_line: need at least two distinct difficulty values")
    sw = np.sqrt(w)

    def residual(p: np.ndarray) -> np.ndarray:
        return sw * (np.minimum(1.0, p[0] * x + p[1]) - y)

    starts = [np.polyfit(x, y, 1, w=sw)]
    below = y < 1.0
    for q in (0.5, 0.75, 1.0):
        keep = x <= np.quantile(x, q)
        keep &= below if (keep & below).sum() >= 2 else keep
        if keep.sum() >= 2 and np.ptp(x[keep]) > 0:
            starts.append(np.polyfit(x[keep], y[keep], 1, w=sw[keep]))
    best = min((least_squares(residual, s0, method="lm") for s0 in starts), key=lambda r: r.cost)
    return float(best.x[0]), float(best.x[1])


MLE_RESTARTS = 20  # Nelder–Mead runs at most, each from the last one's best point
LAPSE_MAX = 0.1  # the largest lapse rate the fit allows (a miss where fp is 1)
_GRID_LINE = np.linspace(0.0, 1.0, 11)  # slopes and intercepts of the search's coarse grid
_GRID_LAPSE = 2  # lapse rates of the grid: 0 and lapse_max / 2
_GRID_STROKES = 512  # the grid is evaluated on at most this many strokes (every k-th)


@njit(cache=True, nogil=True)
def _capped_line_nll(slope, intercept, lapse, x, y, w) -> float:
    """−log-likelihood of P(hit) = min(clip(slope · x + intercept, 0, 1), 1 − lapse), kept
    in [1e-9, 1 − 1e-9] (compiled: the search calls it some thousand times per fit)."""
    total = 0.0
    for k in range(x.size):
        q = min(max(slope * x[k] + intercept, 0.0), 1.0, 1.0 - lapse)
        q = min(max(q, 1e-9), 1.0 - 1e-9)
        total -= w[k] * (y[k] * math.log(q) + (1.0 - y[k]) * math.log1p(-q))
    return total


def _strokes(x, hit, weights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fit's strokes as float arrays, checked: finite difficulties, outcomes in [0, 1],
    non-negative weights, equal lengths, at least one stroke."""
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(hit, dtype=np.float64).ravel()
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    if not x.size == y.size == w.size:
        raise ValueError(f"fit_capped_line_mle: x, hit and weights differ in length ({x.size}, {y.size}, {w.size})")
    if x.size == 0:
        raise ValueError("fit_capped_line_mle: no strokes to fit")
    if not np.isfinite(x).all():
        raise ValueError("fit_capped_line_mle: x (the difficulty) must be finite for every stroke")
    if not ((y >= 0.0) & (y <= 1.0)).all():
        raise ValueError("fit_capped_line_mle: hit must lie in [0, 1] for every stroke")
    if not (np.isfinite(w) & (w >= 0.0)).all():
        raise ValueError("fit_capped_line_mle: weights must be finite and non-negative")
    return x, y, w


def fit_capped_line_mle(x, hit, start: tuple[float, ...], weights=None,
                        lapse_max: float = LAPSE_MAX) -> tuple[float, float, float]:
    """Maximum likelihood over the raw strokes (Bernoulli; ``hit`` may be fractional,
    ``weights`` count strokes) of the capped line with a lapse rate λ ∈ [0, lapse_max]:
    P(hit) = min(clip(slope · x + intercept, 0, 1), 1 − λ) — the line, except that even
    the easiest shots are missed at rate λ.  Returns (slope, intercept, λ); fp is the line.
    ``start``: (slope, intercept) or (slope, intercept, λ).

    Why λ (as lapse rates in psychometric-function fits, Wichmann & Hill 2001): every player
    misses a few easy shots, and without λ a miss where the line is capped costs ~21 nats,
    so the maximum drags the cap past the easiest miss and the slope down with it.  Over 30
    disjoint 300-pot samples of the human-like opponent (truth 0.30 κh + 0.20) the line
    alone peaked at slope 0.19 ± 0.07 (sd), with λ at 0.29 ± 0.05 (λ ≈ 0.05; bench/RESULTS.md
    "The fp fit's lapse rate").  (Wichmann and Hill scale the whole curve by 1 − λ; a
    ceiling leaves the line where the opponent's pots follow it, and was the less biased
    of the two on those samples.)  Where the fitted line stays below the ceiling on every
    stroke the strokes say nothing about λ, and it is 0 (the paper's cap).  The likelihood
    is kinked at the cap and flat along ridges, so the search starts from ``start`` and from
    the best point of a coarse grid (on at most ``_GRID_STROKES`` of the strokes), each
    Nelder–Mead run restarting from its best point until the cost stops falling; the lower
    cost wins."""
    x, y, w = _strokes(x, hit, weights)
    if not 0.0 <= lapse_max < 1.0:
        raise ValueError(f"lapse_max must lie in [0, 1), got {lapse_max!r}")

    def nll(p: np.ndarray) -> float:
        return _capped_line_nll(float(p[0]), float(p[1]), min(max(float(p[2]), 0.0), lapse_max), x, y, w)

    every = -(-x.size // _GRID_STROKES)
    xs, ys, ws = (np.ascontiguousarray(a[::every]) for a in (x, y, w))
    grid = itertools.product(_GRID_LINE, _GRID_LINE, np.linspace(0.0, 0.5 * lapse_max, _GRID_LAPSE))
    at = min(grid, key=lambda p: _capped_line_nll(float(p[0]), float(p[1]), float(p[2]), xs, ys, ws))
    lapse0 = min(max(float(start[2]) if len(start) > 2 else 0.5 * lapse_max, 0.0), lapse_max)
    starts = (np.array([start[0], start[1], lapse0]), np.array(at, dtype=np.float64))
    best, best_cost = starts[0], math.inf
    for x0 in starts:
        cost = math.inf
        for _ in range(MLE_RESTARTS):
            run = minimize(nll, x0, method="Nelder-Mead", bounds=[(None, None), (None, None), (0.0, lapse_max)],
                           options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000})
            if run.fun >= cost - 1e-10:
                break
            x0, cost = run.x, float(run.fun)
        if cost < best_cost:
            best, best_cost = x0, cost
    slope, intercept, lapse = float(best[0]), float(best[1]), float(min(max(best[2], 0.0), lapse_max))
    if np.max(np.clip(slope * x[w > 0] + intercept, 0.0, 1.0), initial=0.0) <= 1.0 - lapse:
        lapse = 0.0  # the ceiling binds no stroke: λ is not identified, and none is claimed
    return slope, intercept, lapse


@dataclass(frozen=True)
class PocketFit:
    """A player's Ph = fp(κh) (16)/(17) and the comparison of the difficulty measures.

    ``fp``: the capped line in κh units, as the planner uses it (``fp.saturation`` is the
    κh where it reaches its ceiling, 1 − ``lapse``).  ``measures`` maps "aad" (when every stroke has it), "kappa"
    (8) and "kappa_h" to their bins, Pearson's r and regression lines.  ``lapse``: the
    fitted miss rate where fp is 1 (``fit_capped_line_mle``; None for the bins' fit).
    """

    player: str | None
    n_strokes: int
    fp: PocketProbabilityMap
    kappa_form: str
    kappa_params: dict[str, float]
    measures: dict[str, MeasureBins] = field(default_factory=dict)
    lapse: float | None = None

    def pearson_table(self) -> dict[str, dict[str, float | None]]:
        """{"all": {measure: r}, "without_easiest": {measure: r}} — Tables III and IV."""
        return {
            "all": {k: json_float(m.r_all) for k, m in self.measures.items()},
            "without_easiest": {k: json_float(m.r_without_easiest) for k, m in self.measures.items()},
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "player": self.player, "n_strokes": self.n_strokes,
            "fp": {**self.fp.to_dict(), "saturation": json_float(self.fp.saturation),
                   "kappa_form": self.kappa_form, "kappa_params": dict(self.kappa_params),
                   "lapse": None if self.lapse is None else json_float(self.lapse)},
            "pearson": self.pearson_table(),
            "measures": {k: m.to_dict() for k, m in self.measures.items()},
        }


def fit_pocket_model(
    log: StrokeLog,
    *,
    kappa_form: str = "kappa5",
    kappa_params: Mapping[str, float] | None = None,
    n_bins: int = _N_BINS,
    method: str = "mle",
) -> PocketFit:
    """§IV-2 for one player's strokes: bin AAD, κ (8) and κh by normalised difficulty,
    compare them (Pearson's r, Tables III/IV), and fit fp (17) on the κh bins.

    κh is ``kappa_form`` with ``kappa_params`` (default: eq. (15)).  The log must hold
    one player's strokes (``StrokeLog.for_player``), pocketed and missed ones.
    ``method``: "bins" fits the capped line to the κh bin means (weighted by count), as
    the paper's Fig. 4; "mle" (default) refines that by maximum likelihood over the raw
    strokes, which the coarse bins blur (docs/human-data.md has the comparison).
    """
    if method not in ("mle", "bins"):
        raise ValueError(f"method must be 'mle' or 'bins', got {method!r}")
    if len(log.players) != 1:
        raise ValueError(f"{log.source}: strokes of several players {list(log.players)}; choose one")
    if n_bins < 2:
        raise ValueError(f"n_bins must be ≥ 2, got {n_bins}")
    params = dict(EQ15_PARAMS if kappa_params is None else kappa_params)
    cols = log.arrays()
    hit = cols["pocketed"]
    if hit.all() or not hit.any():
        raise ValueError(f"{log.source}: field 'pocketed': every stroke is {'pocketed' if hit.all() else 'missed'}; "
                         "fp needs both outcomes")
    kh = kappa(kappa_form, params, cols["d1"], cols["d2"], cols["theta_c"])
    if not np.isfinite(kh).all():
        raise ValueError(f"{log.source}: κh ({kappa_form}) is not finite for some strokes")
    measures: dict[str, MeasureBins] = {}
    if np.isfinite(cols["aad"]).all():
        try:  # a comparison only (Fig. 4's other measure): skipped when it cannot be binned
            measures["aad"] = bin_measure("aad", cols["aad"], hit, n_bins)
        except ValueError:
            pass
    try:
        measures["kappa"] = bin_measure("kappa", expert_difficulty(cols["d1"], cols["d2"], cols["theta_c"]), hit,
                                        n_bins)
        measures["kappa_h"] = mh = bin_measure("kappa_h", kh, hit, n_bins)
    except ValueError as err:
        raise ValueError(f"{log.source}: fields 'd1', 'd2', 'theta_c': {err}") from None
    slope, intercept = fit_capped_line(mh.unnormalised(mh.mean_difficulty), mh.pocket_rate, mh.count)
    lapse = None
    if method == "mle":
        slope, intercept, lapse = fit_capped_line_mle(kh, hit, (slope, intercept))
    return PocketFit(
        player=log.players[0], n_strokes=len(log.strokes),
        fp=PocketProbabilityMap(slope, intercept, ceiling=1.0 - (lapse or 0.0)),
        kappa_form=kappa_form, kappa_params={k: float(v) for k, v in params.items()}, measures=measures,
        lapse=lapse,
    )

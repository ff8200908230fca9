"""The "no human model" baseline's human (SPEC §10; the paper's Fig. 7 without the human
model): pot chances by Ps (11) with one constant angle noise σθ, fitted by maximum
likelihood to the same recorded strokes the human model is fitted to.

Each recorded pot is taken as aimed at the centre of its recorded AAD (``aad``, the
stroke's allowed angular deviation, rad), so P(pot | σθ) = 2Φ(aad / 2σθ) − 1, and σθ
maximises Σ log P over the pots made and log(1 − P) over those missed (a one-dimensional
bounded search in log σθ).  Strokes without a recorded AAD are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import ndtr

from planner.human.data.strokes import StrokeLog

SIGMA_BOUNDS = (math.radians(0.005), math.radians(20.0))  # rad: the search's range
_EPS = 1e-12


@dataclass(frozen=True)
class SigmaFit:
    """σθ (rad) of the best fit, over ``n_strokes`` strokes with a recorded AAD, with its
    log-likelihood and the observed and fitted pot rates."""

    sigma_theta: float
    n_strokes: int
    log_likelihood: float
    observed_rate: float
    fitted_rate: float

    def to_dict(self) -> dict:
        return {"sigma_theta": self.sigma_theta, "sigma_theta_deg": math.degrees(self.sigma_theta),
                "n_strokes": self.n_strokes, "log_likelihood": self.log_likelihood,
                "observed_rate": self.observed_rate, "fitted_rate": self.fitted_rate}


def pot_probability(aad: np.ndarray, sigma: float) -> np.ndarray:
    """P(pot) of strokes aimed at the centre of AADs ``aad`` (rad) under angle noise σ."""
    return np.clip(2.0 * ndtr(0.5 * np.asarray(aad, dtype=np.float64) / sigma) - 1.0, _EPS, 1.0 - _EPS)


def fit_sigma_theta(log: StrokeLog) -> SigmaFit:
    """The maximum-likelihood σθ of the strokes of ``log`` (every player in it).  Raises
    ValueError naming the field when no stroke records an AAD, or the outcomes are all
    one kind (then no finite σθ is best)."""
    cols = log.arrays()
    keep = np.isfinite(cols["aad"]) & (cols["aad"] > 0)
    if not keep.any():
        raise ValueError(f"{log.source}: field 'aad': no stroke records its AAD; the σθ fit needs it")
    aad, hit = cols["aad"][keep], cols["pocketed"][keep]
    if hit.all() or not hit.any():
        raise ValueError(f"{log.source}: field 'pocketed': all {len(hit)} strokes are "
                         f"{'pots' if hit.all() else 'misses'}; σθ is not identified")

    def cost(log_sigma: float) -> float:
        p = pot_probability(aad, math.exp(log_sigma))
        return -float(np.sum(np.where(hit, np.log(p), np.log1p(-p))))

    lo, hi = (math.log(b) for b in SIGMA_BOUNDS)
    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    sigma = math.exp(float(res.x))
    return SigmaFit(sigma, len(hit), -float(res.fun), float(hit.mean()),
                    float(pot_probability(aad, sigma).mean()))

"""The baseline's constant σθ by maximum likelihood (planner.human.sigma_fit): it recovers
the σθ that generated the outcomes, and refuses data it cannot fit, naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.human.data.strokes import StrokeLog, StrokeRecord
from planner.human.sigma_fit import fit_sigma_theta, pot_probability


def _log(sigma: float, n: int, seed: int) -> StrokeLog:
    rng = np.random.default_rng(seed)
    aad = rng.uniform(math.radians(0.2), math.radians(2.0), n)
    hit = rng.random(n) < pot_probability(aad, sigma)
    return StrokeLog(tuple(StrokeRecord("p", 0.5, 0.5, 0.3, bool(h), aad=float(a)) for a, h in zip(aad, hit, strict=True)))


@pytest.mark.parametrize("sigma_deg", [0.15, 0.4, 1.0])
def test_recovers_the_generating_sigma(sigma_deg):
    fit = fit_sigma_theta(_log(math.radians(sigma_deg), 3000, seed=int(sigma_deg * 100)))
    assert fit.sigma_theta == pytest.approx(math.radians(sigma_deg), rel=0.1)
    assert fit.n_strokes == 3000 and abs(fit.fitted_rate - fit.observed_rate) < 0.03


def test_refuses_data_without_aad_or_without_misses():
    no_aad = StrokeLog((StrokeRecord("p", 0.5, 0.5, 0.3, True), StrokeRecord("p", 0.5, 0.5, 0.3, False)), "log.jsonl")
    with pytest.raises(ValueError, match="log.jsonl: field 'aad'"):
        fit_sigma_theta(no_aad)
    all_pots = StrokeLog(tuple(StrokeRecord("p", 0.5, 0.5, 0.3, True, aad=0.01) for _ in range(5)), "x")
    with pytest.raises(ValueError, match="field 'pocketed'"):
        fit_sigma_theta(all_pots)

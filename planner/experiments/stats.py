"""Statistics of the studies (SPEC §10): proportions with Wilson intervals, the paper's
two-sample t-test on per-game (or per-stroke) 0/1 outcomes, and the exact paired test the
paired seeds allow.

Outcomes are 0/1 arrays: 1 = the robot won the game (or the stroke was successful).  The
paper checks every pair of runs with a two-sample t-test on these indicators (Figs. 7, 8,
10, right side); with n in the hundreds it agrees closely with a two-proportion z-test.
Because our arms play the same racks with the same noise streams, game i of arm A and game
i of arm B form a pair; ``paired_test`` is McNemar's exact test on the discordant pairs.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np

Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of the proportion k/n (default 95 %); (0, 1) when n = 0."""
    if not (isinstance(k, int | np.integer) and isinstance(n, int | np.integer) and 0 <= k <= n):
        raise ValueError(f"wilson: need integers 0 ≤ k ≤ n, got k={k!r}, n={n!r}")
    if not (math.isfinite(z) and z > 0):
        raise ValueError(f"wilson: z must be a positive quantile, got {z!r}")
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def proportion(k: int, n: int) -> dict:
    """{"k", "n", "rate", "ci95"}: the share k/n (None when n = 0) and its Wilson interval."""
    lo, hi = wilson(k, n)
    return {"k": int(k), "n": int(n), "rate": k / n if n else None, "ci95": [lo, hi]}


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def ttest(a: Sequence[float], b: Sequence[float]) -> dict:
    """Student's two-sample t-test (pooled variance, two-sided) of samples a and b, as the
    paper: {"t", "p", "diff"} with diff = mean(a) − mean(b).  t and p are None when both
    samples are constant (the test is undefined) or a sample has fewer than two values."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim != 1 or b.ndim != 1:
        raise ValueError(f"ttest: samples must be 1-D, got shapes {a.shape} and {b.shape}")
    diff = float(a.mean() - b.mean()) if len(a) and len(b) else None
    if len(a) < 2 or len(b) < 2:
        return {"t": None, "p": None, "diff": diff}
    # scipy.stats is imported lazily: it costs ~0.7 s, and every CLI start builds this parser
    from scipy import stats

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # (nearly) constant samples: p is NaN → None
        res = stats.ttest_ind(a, b, equal_var=True)
    return {"t": _finite(res.statistic), "p": _finite(res.pvalue), "diff": diff}


def paired_test(a: Sequence[int], b: Sequence[int]) -> dict:
    """McNemar's exact test of paired 0/1 outcomes: {"a_only", "b_only", "p"}; a_only counts
    pairs where a = 1 and b = 0.  p is the two-sided binomial p of the discordant pairs
    (1.0 when there are none)."""
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired_test: need two 1-D samples of one length, got {a.shape} and {b.shape}")
    a_only = int(np.sum((a == 1) & (b == 0)))
    b_only = int(np.sum((a == 0) & (b == 1)))
    p = binomial_half(a_only, a_only + b_only)
    return {"a_only": a_only, "b_only": b_only, "p": 1.0 if p is None else p}


def binomial_half(k: int, n: int) -> float | None:
    """Two-sided exact binomial p of k successes in n against 1/2 (None when n = 0)."""
    if n == 0:
        return None
    from scipy import stats  # lazily, as in ttest

    return float(stats.binomtest(int(k), int(n), 0.5).pvalue)


def indicators(k: int, n: int) -> np.ndarray:
    """A 0/1 array with k ones among n (for tests on counts, e.g. the paper's 25 of 89)."""
    if not (0 <= k <= n):
        raise ValueError(f"indicators: need 0 ≤ k ≤ n, got k={k}, n={n}")
    return np.r_[np.ones(k), np.zeros(n - k)]


def significance(p: float | None) -> str:
    """The paper's star notation: *** p < 0.001, ** < 0.01, * < 0.05, n.s. otherwise."""
    if p is None:
        return "n/a"
    return "***" if p < 0.001 else "**" if p < 0.01 else "*" if p < 0.05 else "n.s."


__all__ = ["binomial_half", "indicators", "paired_test", "proportion", "significance", "ttest", "wilson"]

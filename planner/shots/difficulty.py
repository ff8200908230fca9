"""Stroke difficulty measures of a direct shot (SPEC §4; paper §III-A, §IV).

Large values mean easy, small values tricky.  Distances in metres, angles in radians.
All functions broadcast over numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def expert_difficulty(d1, d2, theta_c):
    """κ = cos θc / (d1 · d2)  — the paper's eq. (8)."""
    return np.cos(theta_c) / (np.asarray(d1) * np.asarray(d2))


@dataclass(frozen=True)
class HumanDifficultyCoeffs:
    """Coefficients of the κ5 form of eq. (12): κ = cos(θc)^(c30 + c31 θc) / (d1^c1 d2^c2).

    The defaults are the paper's fitted values, eq. (15).
    """

    c1: float = 0.33
    c2: float = 0.38
    c30: float = 4.1
    c31: float = -2.7


HUMAN_DIFFICULTY_DEFAULT = HumanDifficultyCoeffs()


def human_difficulty(d1, d2, theta_c, coeffs: HumanDifficultyCoeffs = HUMAN_DIFFICULTY_DEFAULT):
    """κh = cos(θc)^(4.1 − 2.7 θc) / (d1^0.33 · d2^0.38) — the paper's eq. (15).

    For θc ≥ π/2 (no direct pot possible) the result is 0.  The fitted form is not
    monotone in θc: it is smallest near θc ≈ 64° and rises for thinner cuts (beyond
    θc = 4.1/2.7 rad ≈ 87° the exponent is negative and κh grows without bound towards
    90°), so very thin cuts look easy to it; the planner does not plan cuts beyond
    ``shots.MAX_CUT_DEFAULT`` (80°).
    """
    theta_c = np.asarray(theta_c, dtype=np.float64)
    cos = np.clip(np.cos(theta_c), 0.0, 1.0)
    exponent = coeffs.c30 + coeffs.c31 * theta_c
    with np.errstate(divide="ignore", invalid="ignore"):
        num = np.where((cos > 0.0) & (theta_c < np.pi / 2), cos ** exponent, 0.0)
        return num / (np.asarray(d1) ** coeffs.c1 * np.asarray(d2) ** coeffs.c2)

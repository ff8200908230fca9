"""Stroke difficulty: expert κ (8) and human κh (15), on values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.shots.difficulty import (
    HUMAN_DIFFICULTY_DEFAULT,
    HumanDifficultyCoeffs,
    expert_difficulty,
    human_difficulty,
)


def test_expert_difficulty_by_hand():
    # κ = cos θc / (d1 d2).
    assert expert_difficulty(0.5, 0.4, 0.0) == pytest.approx(5.0)
    assert expert_difficulty(0.5, 0.4, math.radians(60)) == pytest.approx(2.5)
    assert expert_difficulty(1.0, 2.0, math.radians(45)) == pytest.approx(math.sqrt(0.5) / 2)


def test_human_difficulty_by_hand():
    # κh = cos(θc)^(4.1 − 2.7 θc) / (d1^0.33 d2^0.38).
    assert human_difficulty(1.0, 1.0, 0.0) == pytest.approx(1.0)
    # θc = 0.5: exponent 4.1 − 1.35 = 2.75; cos 0.5 = 0.8775826; 0.8775826^2.75 = 0.698300.
    # d1 = 0.8: 0.8^0.33 = 0.929009; d2 = 0.3: 0.3^0.38 = 0.632858.
    assert human_difficulty(0.8, 0.3, 0.5) == pytest.approx(0.698300 / (0.929009 * 0.632858), rel=1e-5)
    # Straight in from 1 m to a pocket 0.5 m away: 0.5^−0.38 = 1.301341.
    assert human_difficulty(1.0, 0.5, 0.0) == pytest.approx(1.301341, rel=1e-6)
    # Beyond 90° no direct pot: 0.
    assert human_difficulty(0.5, 0.5, math.radians(95)) == 0.0
    assert human_difficulty(0.5, 0.5, math.pi / 2) == 0.0  # although cos(π/2) rounds to 6e-17


def test_default_coefficients_are_eq_15():
    c = HUMAN_DIFFICULTY_DEFAULT
    assert (c.c1, c.c2, c.c30, c.c31) == (0.33, 0.38, 4.1, -2.7)


def test_other_coefficients_follow_the_kappa5_form():
    c = HumanDifficultyCoeffs(c1=1.0, c2=1.0, c30=1.0, c31=0.0)
    # With these, κh is the expert κ.
    d1, d2, cut = np.array([0.3, 0.7]), np.array([0.5, 1.1]), np.array([0.2, 0.9])
    np.testing.assert_allclose(human_difficulty(d1, d2, cut, c), expert_difficulty(d1, d2, cut), rtol=1e-12)


@pytest.mark.parametrize("measure", [expert_difficulty, human_difficulty])
def test_easier_when_closer_and_straighter(measure):
    d = np.array([0.2, 0.4, 0.8, 1.6])
    assert (np.diff(measure(d, 0.5, 0.3)) < 0).all()  # further from the cue ball: harder
    assert (np.diff(measure(0.5, d, 0.3)) < 0).all()  # further from the pocket: harder
    cut = np.radians([0.0, 20.0, 40.0, 60.0])
    assert (np.diff(measure(0.5, 0.5, cut)) < 0).all()  # thinner: harder


def test_human_difficulty_turns_back_up_for_thin_cuts():
    # A property of the fitted form (15), not of pool: the exponent 4.1 − 2.7 θc falls with
    # θc, so beyond its minimum near 64° a thinner cut scores easier, and past
    # θc = 4.1/2.7 rad (87°) the exponent is negative and κh exceeds its straight-in value.
    cut = np.radians(np.arange(0.0, 89.5, 0.5))
    k = human_difficulty(0.5, 0.5, cut)
    turn = math.degrees(cut[np.argmin(k)])
    assert 60.0 < turn < 68.0
    assert human_difficulty(0.5, 0.5, math.radians(80)) > human_difficulty(0.5, 0.5, math.radians(60))
    assert human_difficulty(0.5, 0.5, 1.55) > human_difficulty(0.5, 0.5, 0.0)
    # The expert measure keeps falling to 0 at 90°.
    assert (np.diff(expert_difficulty(0.5, 0.5, cut)) < 0).all()


def test_humans_feel_distance_less_than_the_expert_measure():
    # κh's exponents 0.33 and 0.38 < 1: doubling both distances costs the human a factor
    # 2^0.71, the expert measure a factor 4.
    assert human_difficulty(0.5, 0.5, 0.0) / human_difficulty(1.0, 1.0, 0.0) == pytest.approx(2**0.71)
    assert expert_difficulty(0.5, 0.5, 0.0) / expert_difficulty(1.0, 1.0, 0.0) == pytest.approx(4.0)


def test_broadcasts():
    out = human_difficulty(np.full((2, 3), 0.5), 0.4, np.zeros(3))
    assert out.shape == (2, 3)
    assert expert_difficulty(np.ones(4), np.ones(4), np.zeros(4)).shape == (4,)

"""Synthetic humans: the generators produce what their parameters say, deterministically."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from planner.agents import ModelHuman
from planner.experiments.synthetic_humans import (
    D_RANGE,
    THETA_MAX,
    LapsingHuman,
    covering_sets,
    random_scenarios,
    scenario_aad,
    synthetic_experiment1,
    synthetic_experiment2,
    synthetic_games,
    synthetic_strokes,
)
from planner.game.runner import play_game
from planner.game.state import RulesConfig
from planner.human.kappa_fit import EQ15_PARAMS, kappa
from planner.human.model import HumanModel
from planner.shots.difficulty import expert_difficulty, human_difficulty
from planner.shots.probability import PocketProbabilityMap
from workers import LocalBackend


def test_scenarios_are_stratified_within_the_box():
    n = 40
    s = random_scenarios(np.random.default_rng(0), n)
    lo, hi = D_RANGE
    assert (s[:, :2] >= lo).all() and (s[:, :2] <= hi).all()
    assert (s[:, 2] >= 0).all() and (s[:, 2] <= THETA_MAX).all()
    # Latin hypercube: each of the n strata of every coordinate holds exactly one shot
    strata = np.floor((s - [lo, lo, 0]) / ([hi - lo, hi - lo, THETA_MAX]) * n).astype(int)
    for col in strata.T:
        assert sorted(col) == list(range(n))
    with pytest.raises(ValueError):
        random_scenarios(np.random.default_rng(0), 0)


@pytest.mark.parametrize(("n", "m", "sets"), [(12, 6, 6), (24, 6, 28), (8, 4, 6)])
def test_covering_sets_hold_every_pair(n, m, sets):
    got = covering_sets(n, m)
    assert len(got) == sets and all(len(s) == m for s in got)
    pairs = {frozenset(p) for s in got for p in itertools.combinations(s, 2)}
    assert len(pairs) == n * (n - 1) // 2
    with pytest.raises(ValueError):
        covering_sets(12, 5)


def test_noiseless_participants_follow_kappa():
    e1, answers = synthetic_experiment1(np.random.default_rng(1), n_pairs=10, n_participants=3, noise=0.0)
    a, b, choice = e1.arrays()
    np.testing.assert_array_equal(choice, np.where(human_difficulty(*a.T) > human_difficulty(*b.T), 1, -1))
    assert all(set(v.values()) == {"a" if c == 1 else "b"} for v, c in zip(answers.values(), choice, strict=True))
    ratio = expert_difficulty(*a.T) / expert_difficulty(*b.T)
    assert (np.abs(np.log(ratio)) < math.log(2.0)).all()  # pairs of similar expert difficulty
    e2 = synthetic_experiment2(np.random.default_rng(2), n_participants=2, noise=0.0)
    k = dict(zip(e2.ids, kappa("kappa5", EQ15_PARAMS, *e2.arrays().T), strict=True))
    for r in e2.rankings:
        ease = [k[s] for s in r.easiest_to_hardest]
        assert ease == sorted(ease, reverse=True)


def test_stroke_outcomes_follow_fp():
    fp = PocketProbabilityMap(0.3, 0.2)
    log = synthetic_strokes(np.random.default_rng(3), 4000, fp=fp)
    c = log.arrays()
    p = fp(human_difficulty(c["d1"], c["d2"], c["theta_c"]))
    # the pot count is a sum of Bernoullis with these probabilities
    assert abs(c["pocketed"].sum() - p.sum()) < 4 * math.sqrt((p * (1 - p)).sum())
    np.testing.assert_allclose(c["aad"], scenario_aad(c["d1"], c["d2"], c["theta_c"]))
    again = synthetic_strokes(np.random.default_rng(3), 4000, fp=fp)
    assert again.strokes == log.strokes


def test_scenario_aad_shrinks_with_distance_and_cut():
    d = np.array([0.2, 0.5, 1.0])
    assert (np.diff(scenario_aad(d, 0.5, 0.2)) < 0).all()
    assert (np.diff(scenario_aad(0.5, d, 0.2)) < 0).all()
    assert (np.diff(scenario_aad(0.5, 0.5, np.array([0.0, 0.5, 1.0]))) < 0).all()


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


def test_lapsing_human_without_lapses_is_the_model_human(backend):
    model = HumanModel(gamma=0.9)
    plain = ModelHuman(model, backend)
    rules = RulesConfig(stroke_cap=8)
    a = play_game((plain, plain), 3, rules=rules)
    lapsing = LapsingHuman(ModelHuman(model, backend), 0.0)
    b = play_game((lapsing, lapsing), 3, rules=rules)
    assert [s.planned for s in a.strokes] == [s.planned for s in b.strokes]
    always = LapsingHuman(ModelHuman(model, backend), 1.0)
    c = play_game((always, always), 3, rules=rules)
    assert [s.planned for s in c.strokes] != [s.planned for s in a.strokes]
    with pytest.raises(ValueError, match="lapse"):
        LapsingHuman(plain, 1.5)


def test_game_logs_are_deterministic_and_consistent(backend):
    log = synthetic_games(HumanModel(gamma=0.55), 6, 11, backend, stroke_cap=8, lapse=0.3)
    again = synthetic_games(HumanModel(gamma=0.55), 6, 11, backend, stroke_cap=8, lapse=0.3)
    assert log.strokes == again.strokes
    assert len(log.strokes) > 6
    for s in log.strokes:
        dec = s.decision
        cue, obj = np.array(dec.balls[0]), np.array(dec.balls[dec.ball])
        assert s.d1 == pytest.approx(float(np.hypot(*(obj - cue))), rel=1e-9)
        assert 0 <= s.theta_c < math.pi / 2
        assert int(s.id.split("-s")[1]) < 7  # only strokes before the capped last one
    with pytest.raises(ValueError):
        synthetic_games(HumanModel(), 0, 1, backend)

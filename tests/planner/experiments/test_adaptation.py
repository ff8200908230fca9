"""Online adaptation: the γh posterior concentrates on the γh that made the choices, fp
moves from the prior towards the player's pot rate, and the wiring into games sees every
human pot decision and its outcome."""

from __future__ import annotations

import numpy as np
import pytest

from planner.agents import ModelHuman
from planner.experiments.adaptation import AdaptiveRobot, observed, play_session
from planner.experiments.synthetic_humans import synthetic_games, synthetic_strokes
from planner.game.runner import play_game
from planner.human.choice import ChoiceTerms
from planner.human.gamma_fit import DecisionOptions, decision_game
from planner.human.model import HumanModel
from planner.human.online import OnlineHumanModel, choice_likelihood
from planner.search import PlanConfig
from planner.shots.difficulty import human_difficulty
from planner.shots.probability import PocketProbabilityMap
from workers import LocalBackend

TINY = PlanConfig(depth=1, opponent_mode="predictive", kinematic_mode="without-constraints", samples=2,
                  candidates=2, intensities=(1.0,), safeties=1, placements=1, root_simulated_aad=False)


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


def test_choice_likelihood_by_hand():
    # two pots: 0 (Ph 0.6, no follow-up), 1 (Ph 0.5 then 0.5); the choice flips at γ = 0.4
    opt = DecisionOptions(np.array([3, 5]), np.array([0, 1]), ChoiceTerms(np.array([0.6, 0.5]), np.array([0.0, 0.5])), 1)
    g = np.array([0.0, 0.2, 0.6, 1.0])
    np.testing.assert_allclose(choice_likelihood(opt, g, 0.2), [0.1, 0.1, 0.9, 0.9])
    off = DecisionOptions(opt.ball, opt.pocket, opt.terms, -1)
    np.testing.assert_allclose(choice_likelihood(off, g, 0.2), np.full(4, 0.2 / 3))


@pytest.mark.parametrize(("gamma", "side"), [(0.0, "low"), (0.9, "high")])
def test_posterior_concentrates_on_the_players_gamma(backend, gamma, side):
    log = synthetic_games(HumanModel(gamma=gamma), 10, 300, backend, stroke_cap=8, lapse=0.1)
    online = OnlineHumanModel(HumanModel(), backend)
    assert online.gamma == 0.55  # the prior's until a decision is seen
    for s in log.strokes:
        online.observe_decision(decision_game(s.decision), s.decision.ball, s.decision.pocket)
    assert online.decisions == len(log.strokes) > 20
    assert online.posterior.sum() == pytest.approx(1.0)
    assert online.gamma < 0.2 if side == "low" else online.gamma > 0.7


def test_fp_moves_from_the_prior_to_the_player(backend):
    truth = PocketProbabilityMap(0.25, 0.6)
    log = synthetic_strokes(np.random.default_rng(0), 150, fp=truth)
    online = OnlineHumanModel(HumanModel(), backend, adapt_gamma=False)
    kh = HumanModel().coeffs
    k = np.linspace(0.3, 2.5, 12)
    before = np.abs(online.model().fp(k) - truth(k)).mean()
    for s in log.strokes:
        online.observe_outcome(float(human_difficulty(s.d1, s.d2, s.theta_c, kh)), s.pocketed)
    after = np.abs(online.model().fp(k) - truth(k)).mean()
    assert after < 0.5 * before
    assert online.model().gamma == 0.55  # not adapting γh


def test_without_adaptation_the_model_is_the_prior(backend):
    prior = HumanModel(gamma=0.3)
    online = OnlineHumanModel(prior, backend, adapt_gamma=False, adapt_fp=False)
    online.observe_outcome(1.0, True)
    assert online.model() == prior
    with pytest.raises(ValueError, match="backend"):
        OnlineHumanModel(prior, None)
    with pytest.raises(ValueError, match="lapse"):
        OnlineHumanModel(prior, backend, lapse=0.0)


def test_game_wiring_sees_each_human_pot_and_its_outcome(backend):
    online = OnlineHumanModel(HumanModel(), backend)
    robot = AdaptiveRobot(TINY, backend, online)
    human = observed(ModelHuman(HumanModel(gamma=0.0), backend), online)
    rec = play_game((robot, human), 5, breaker=1)
    pots = [s for s in rec.strokes if s.player == 1 and s.ball is not None and s.number > 0]
    assert online.decisions == len(pots) > 0
    # outcomes are settled at the next decision: all but a game-ending last one
    expected = []
    for s in pots:
        nxt = next((t for t in rec.strokes if t.number == s.number + 1), None)
        if nxt is not None:
            expected.append(s.ball not in nxt.state_before and not (nxt.player == 0 and nxt.placement is not None))
    assert online.pocketed_seen == expected


def test_play_session_is_deterministic(backend):
    seeds = [(3, 0), (4, 1)]
    a = play_session(TINY, HumanModel(gamma=0.0), backend, seeds, adapt="gamma+fp")
    b = play_session(TINY, HumanModel(gamma=0.0), backend, seeds, adapt="gamma+fp")
    assert a == b and len(a["games"]) == 2 and "gamma" in a["games"][0]
    with pytest.raises(ValueError, match="adapt"):
        play_session(TINY, HumanModel(), backend, seeds, adapt="everything")


def test_play_session_against_the_human_like_opponent(backend):
    """The same racks against the human-like opponent: deterministic, and its strokes are
    not the model human's (its pots carry the matched noise)."""
    seeds = [(3, 0), (4, 1)]
    a = play_session(TINY, HumanModel(gamma=0.0), backend, seeds, adapt="gamma", opponent="human-like")
    assert a == play_session(TINY, HumanModel(gamma=0.0), backend, seeds, adapt="gamma", opponent="human-like")
    model = play_session(TINY, HumanModel(gamma=0.0), backend, seeds, adapt="gamma")
    assert a["games"] != model["games"]
    with pytest.raises(ValueError, match="opponent must be 'model-human' or 'human-like'"):
        play_session(TINY, HumanModel(), backend, seeds, opponent="greedy")


def test_a_decision_with_nothing_to_weigh_leaves_gamma_at_the_prior(backend):
    """The only target ball is hidden behind the opponent's: no pot is on offer, the
    decision says nothing about γh, and the model keeps the prior's."""
    from planner.human.data.strokes import Decision


    hidden = Decision(table="8ft", balls={0: (0.5, 0.55), 1: (1.2, 0.55), 9: (1.1, 0.55), 10: (1.3, 0.55),
                                          11: (1.2, 0.45), 12: (1.2, 0.65)}, group="solids", ball=1, pocket=3)
    online = OnlineHumanModel(HumanModel(gamma=0.1), backend, adapt_fp=False)
    online.observe_decision(decision_game(hidden), 1, 3)
    assert online.decisions == 1 and online.weighed == 0 and online.gamma == 0.1


def test_decisions_on_other_tables_are_judged_with_their_own_geometry(backend):
    """One chooser weighing decisions on 7 ft and 9 ft tables, built fresh each time (as
    a log's decisions are): each judged as a fresh chooser of its own would."""
    from planner.human.choice import HumanChooser
    from planner.human.data.strokes import Decision
    from planner.human.gamma_fit import decision_options, options_at

    decisions = [Decision(table=("7ft", "9ft")[i % 2], balls={0: (0.5, 0.5), 1: (0.3, 0.3), 2: (0.9, 0.8),
                                                               3: (1.5, 0.25)}, group="solids", ball=1, pocket=0)
                 for i in range(30)]
    shared = decision_options(decisions, HumanModel(), backend)
    for d, option in zip(decisions, shared, strict=True):
        fresh = options_at(HumanChooser(HumanModel(), backend), decision_game(d), d.ball, d.pocket)
        np.testing.assert_array_equal(option.terms.ph_next, fresh.terms.ph_next)

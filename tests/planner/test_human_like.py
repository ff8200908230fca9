"""The human-like opponent (planner.agents.HumanLike, SPEC §10): it chooses like the model
human, aims its pot at the centre of the widest potting interval of the shot's simulated
AAD, and carries the noise σ* under which its pot probability there is its ground-truth
fp(κh) — checked by executing the action many times through the physics, on a clean shot
and on one whose AAD a scratch lane splits."""

from __future__ import annotations

import numpy as np
import pytest

from physics import Stroke, Table, TableState, simulate_batch
from planner.agents import HumanLike, ModelHuman
from planner.game.agent import Action
from planner.game.skill import noisy_strokes
from planner.game.state import GameState, Group
from planner.human.model import HumanModel
from planner.shots.candidates import candidate_shots, wrap_angle
from planner.shots.probability import PocketProbabilityMap
from planner.shots.simulated_aad import pot_mask, simulated_aad
from workers import LocalBackend

TABLE = Table.preset("8ft")
BALLS = {0: (0.9, 0.55), 3: (1.45, 0.75), 5: (0.5, 0.2), 11: (1.9, 0.3), 12: (1.2, 0.95), 8: (1.7, 0.45)}


# A short straight-ish pot into a corner: a cue ball struck at the AAD's centre follows the
# object ball in (a game of the calibration run, trimmed to three balls).
HOLED = {0: (0.1588, 0.7727), 6: (0.0828, 0.9654), 8: (1.7649, 0.3181)}
HOLED_SHOT = (6, 5, 0.1835)  # ball, pocket, impulse (N·s)


def _game(balls=BALLS) -> GameState:
    return GameState(balls=TableState.from_positions(balls), groups=(Group.STRIPES, Group.SOLIDS), to_move=1,
                     ball_in_hand=False, strokes=8, is_break=False, winner=None, draw=False, table=TABLE)


def _pot_rate(g: GameState, action: Action, n: int = 2000) -> float:
    """The action executed ``n`` times with its noise, through the physics: the share that pots."""
    normals = np.random.default_rng(7).standard_normal((n, 4))
    executed = noisy_strokes(np.repeat(action.stroke.as_array()[None], n, axis=0), action.skill, normals)
    batch = simulate_batch(TABLE, g.balls, executed)
    return float(pot_mask(batch, np.full(n, action.ball), np.full(n, action.pocket), np.full(n, action.ball)).mean())


def _within_aad(aad, row: int, angle: float) -> bool:
    """``angle`` (wrapped into (−π, π]) inside the AAD, whose bounds are unwrapped around θm."""
    unwrapped = aad.theta_m[row] + wrap_angle(angle - aad.theta_m[row])
    return bool(aad.theta_l[row] <= unwrapped <= aad.theta_u[row])


def _binomial_bound(p: float, n: int = 2000) -> float:
    return 4 * np.sqrt(p * (1 - p) / n) + 0.02


@pytest.mark.parametrize("truth", [HumanModel(), HumanModel(gamma=0.0)])
def test_the_matched_noise_pots_at_the_true_fp(truth):
    backend = LocalBackend()
    g = _game()
    chosen = ModelHuman(truth, backend).act(g, seed=1)
    action = HumanLike(truth, backend).act(g, seed=1)
    assert (action.ball, action.pocket) == (chosen.ball, chosen.pocket)  # the same choice
    cands = candidate_shots(TABLE, g.balls, [action.ball])
    row = int(np.flatnonzero(cands.pocket == action.pocket)[0])
    aad = simulated_aad(TABLE, g.balls, cands, impulse=action.stroke.impulse, rows=[row])
    target = float(truth.pocket_probability(cands.d1[row], cands.d2[row], cands.cut_angle[row]))
    assert _within_aad(aad, row, action.stroke.angle)
    assert action.stroke.impulse == chosen.stroke.impulse  # a clean shot: played at the chosen speed
    assert action.skill.sigma_p == truth.skill.sigma_p  # impulse noise as the skill says
    assert abs(_pot_rate(g, action) - target) < _binomial_bound(target)


@pytest.mark.parametrize("slope, intercept", [(0.36, 0.27), (0.1, 0.3)])
def test_a_split_aad_is_played_in_its_widest_part_at_the_true_fp(slope, intercept):
    """The AAD's centre scratches (the premise); the human-like aims where it pots and its
    executed pot rate is fp(κh) — 1 for the paper's player one, 0.67 for a weaker line."""
    backend = LocalBackend()
    g = _game(HOLED)
    ball, pocket, impulse = HOLED_SHOT
    cands = candidate_shots(TABLE, g.balls, [ball])
    row = int(np.flatnonzero(cands.pocket == pocket)[0])
    aad = simulated_aad(TABLE, g.balls, cands, impulse=impulse, rows=[row])
    centre = simulate_batch(TABLE, g.balls, np.array([[aad.theta_m[row], impulse, 0.0, 0.0]]))
    assert not pot_mask(centre, np.array([ball]), np.array([pocket]), np.array([ball]))[0]
    truth = HumanModel(fp=PocketProbabilityMap(slope=slope, intercept=intercept))
    target = float(truth.pocket_probability(cands.d1[row], cands.d2[row], cands.cut_angle[row]))
    planned = Action(Stroke(float(cands.aim_angle[row]), impulse, 0.0, 0.0), None, ball, pocket)
    action = HumanLike(truth, backend).matched(g, planned)
    assert _within_aad(aad, row, action.stroke.angle)
    assert abs(_pot_rate(g, action) - target) < _binomial_bound(target)


def test_a_pot_too_slow_to_drop_is_played_harder_and_a_hopeless_one_as_planned():
    """At a planned impulse with an empty AAD the human-like plays the first of its speeds
    with one (here 1.5 × 0.14 N·s); where none has (a pot on no line at any speed tried) it keeps
    the planned stroke and its skill's noise."""
    backend = LocalBackend()
    g = _game({0: (0.6, 0.3), 3: (1.2, 0.3), 8: (1.7, 0.9)})
    cands = candidate_shots(TABLE, g.balls, [3])
    truth = HumanModel()
    human = HumanLike(truth, backend)
    for pocket, planned_impulse, expected in ((2, 0.14, 0.21), (0, 0.1, None)):
        row = int(np.flatnonzero(cands.pocket == pocket)[0])
        assert simulated_aad(TABLE, g.balls, cands, impulse=planned_impulse, rows=[row]).empty[row]
        planned = Action(Stroke(float(cands.aim_angle[row]), planned_impulse, 0.0, 0.0), None, 3, pocket)
        action = human.matched(g, planned)
        if expected is None:
            assert action == planned
            continue
        assert action.stroke.impulse == pytest.approx(expected)
        aad = simulated_aad(TABLE, g.balls, cands, impulse=action.stroke.impulse, rows=[row])
        assert not aad.empty[row] and _within_aad(aad, row, action.stroke.angle)
        assert action.skill is not None and action.skill.sigma_p == truth.skill.sigma_p


def test_break_and_safeties_keep_the_skill():
    backend = LocalBackend()
    from planner.game.state import new_game

    brk = HumanLike(HumanModel(), backend).act(new_game(TABLE, 2), seed=0)
    assert brk.skill is None and brk.ball is None

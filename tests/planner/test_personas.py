"""Personas (planner.human.personas, planner.agents.persona): each is the human-like
opponent with its planted weakness, its execution targets p* = fp(κh) · m(features) of the
stroke it plays, never-safe attempts a pot where the others play safe, and every consumer
finds them by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import CUE, Table, TableState
from planner.agents import HumanLike, persona
from planner.game.state import GameState, Group
from planner.gym.episodes import make_opponent
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS, persona_model
from planner.shots.candidates import candidate_shots
from planner.shots.features import distance_behind, shot_features
from planner.shots.grid import GridGeometry, shot_grid
from workers import LocalBackend

TABLE = Table.preset("8ft")
BACKEND = LocalBackend()


def game_of(balls: dict) -> GameState:
    return GameState(balls=TableState.from_positions(balls), groups=(Group.SOLIDS, Group.STRIPES), to_move=0,
                     ball_in_hand=False, strokes=6, is_break=False, winner=None, draw=False, table=TABLE)


def test_each_persona_plants_its_weakness_on_the_plain_truth():
    assert persona_model("human-like") == HumanModel() == persona_model("never-safe")
    assert [w.feature for w in persona_model("rail-shy").weaknesses] == ["cue_rail"]
    assert [(w.feature, w.lo, w.factor) for w in persona_model("short-reach").weaknesses] == [("cue_back", 0.7, 0.6)]
    cut = persona_model("cut-weak").weaknesses
    assert [w.factor for w in cut] == [0.6, 0.4] and cut[0].hi == cut[1].lo == pytest.approx(math.radians(45))
    with pytest.raises(ValueError, match="unknown persona 'shy'"):
        persona_model("shy")


@pytest.mark.parametrize("name, cue, factor", [
    ("rail-shy", (0.05, 0.5), 0.5), ("rail-shy", (0.6, 0.5), 1.0),
    ("short-reach", (0.2, 0.5), 1.0),  # shot towards +x: the player stands at the near end
])
def test_the_truth_is_fp_times_the_factor_that_applies(name, cue, factor):
    state = TableState.from_positions({CUE: cue, 1: (1.2, 0.5), 8: (1.6, 0.9)})
    cands = candidate_shots(TABLE, state, [1])
    r = int(np.flatnonzero((cands.pocket == 3) & (cands.via < 0))[0])
    agent = persona(name, BACKEND)
    fp = float(agent.model.pocket_probability(cands.d1[r], cands.d2[r], cands.cut_angle[r]))
    got = agent.truth(game_of(state.to_dict()), cands, r, float(cands.aim_angle[r]), 0.6)
    assert got == pytest.approx(factor * fp)


def test_short_reach_bites_across_the_table():
    state = TableState.from_positions({CUE: (1.1, 0.55), 1: (1.7, 0.55), 8: (0.5, 0.9)})
    cands = candidate_shots(TABLE, state, [1])
    r = int(np.flatnonzero((cands.pocket == 2) & (cands.via < 0))[0])
    f = shot_features(TABLE, cands, [r], float(cands.aim_angle[r]), 0.6)
    assert f.cue_back[0] > 0.7
    agent = persona("short-reach", BACKEND)
    fp = float(agent.model.pocket_probability(cands.d1[r], cands.d2[r], cands.cut_angle[r]))
    assert agent.truth(game_of(state.to_dict()), cands, r, float(cands.aim_angle[r]), 0.6) == pytest.approx(0.6 * fp)


def test_never_safe_attempts_a_pot_where_the_human_like_plays_safe():
    # the one solid hides behind a wall of stripes: no pot is on offer
    balls = {CUE: (0.4, 0.56), 1: (1.6, 0.56), 9: (1.0, 0.56), 10: (1.0, 0.50), 11: (1.0, 0.62), 8: (2.0, 1.0),
             12: (1.66, 0.50), 13: (1.66, 0.62), 14: (1.54, 0.50), 15: (1.54, 0.62)}
    game = game_of(balls)
    plain = HumanLike(HumanModel(), BACKEND).act(game, 1)
    forced = persona("never-safe", BACKEND).act(game, 1)
    assert plain.ball is None  # a safety
    assert forced.ball == 1 and forced.pocket is not None and forced.stroke is not None


@pytest.mark.parametrize("name", PERSONAS)
def test_every_persona_is_an_opponent_by_name(name):
    agent = make_opponent(name, BACKEND)
    assert isinstance(agent, HumanLike) and agent.name == name and agent.always_pot == (name == "never-safe")


def test_the_weaknesses_apply_per_shot_on_the_leaf_grid():
    positions = np.full((2, 16, 2), np.nan)
    positions[0, [0, 1, 9, 8]] = [(0.05, 0.5), (1.2, 0.5), (1.9, 1.0), (1.6, 0.3)]
    positions[1, [0, 1, 9, 8]] = [(1.1, 0.55), (1.7, 0.55), (0.6, 0.2), (0.5, 0.9)]
    grid = shot_grid(GridGeometry.build(TABLE), positions, np.array([1 << 1, 1 << 1]))
    assert grid.ok.any()
    shy = persona_model("rail-shy").grid_factor(TABLE, positions, grid)
    stance = persona_model("rail-shy").stance_factor(TABLE, positions[:, 0])
    np.testing.assert_array_equal(shy[grid.ok], np.broadcast_to(stance[:, None, None], grid.ok.shape)[grid.ok])
    reach = persona_model("short-reach").grid_factor(TABLE, positions, grid)
    cue = np.broadcast_to(positions[:, None, None, 0], (*grid.ok.shape, 2))[grid.ok]
    far = distance_behind(TABLE, cue, grid.aim[grid.ok]) > 0.7
    assert far.any() and (~far).any()
    np.testing.assert_array_equal(reach[grid.ok], np.where(far, 0.6, 1.0))
    plain = HumanModel().grid_probability(grid)
    np.testing.assert_allclose(persona_model("short-reach").grid_probability(grid, TABLE, positions),
                               plain * reach)


def test_never_safe_never_attempts_a_cut_past_ninety_degrees():
    # the 8 alone, the cue ball just below it by the top rail: its calibration game 9, stroke 23
    # once attempted pocket 0 at a 131.5° "cut"
    game = game_of({CUE: (1.8401761671506387, 0.8718228084292254), 8: (1.8267413812440942, 1.0022223165627584)})
    cands = candidate_shots(TABLE, game.balls, [8])
    direct = (cands.via < 0) & np.isfinite(cands.cut_angle)
    assert direct.any() and (cands.cut_angle[direct] >= math.pi / 2).all()  # no pot is possible
    assert persona("never-safe", BACKEND).act(game, 23).ball is None  # so it plays the stroke it has, not a pot

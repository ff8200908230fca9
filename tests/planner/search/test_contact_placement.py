"""Ball in hand with no pot anywhere (found in a strength-study game: the 8 and one
opponent ball left near the foot cushion; both planners, constrained, fouled 60 times in a
row to the stroke cap): the control planner places the cue ball where it can reach a
legal stroke at the ball it must hit, instead of playing the fan's unjudged strokes."""

from __future__ import annotations

import numpy as np

from physics import CUE, EIGHT, Table, TableState
from planner.game.rules import Foul, judge_batch
from planner.game.state import GameState, Group, place_cue_ball
from planner.robot.reach import DEFAULT_PROFILE, admissible
from planner.search import PlanConfig, plan
from workers import LocalBackend

TABLE = Table.preset("8ft")


def test_ball_in_hand_with_no_pot_is_placed_for_a_legal_stroke():
    balls = TableState.from_positions({CUE: (1.087, 0.234), 4: (2.2061847504096037, 0.6779221633316558),
                                       EIGHT: (2.1894268902985043, 0.8328045211589621)})
    game = GameState(balls=balls, groups=(Group.STRIPES, Group.SOLIDS), to_move=0, ball_in_hand=True, strokes=24,
                     is_break=False, winner=None, draw=False, table=TABLE)
    assert game.targets() == (EIGHT,)
    backend = LocalBackend()
    result = plan(game, PlanConfig(depth=1, kinematic_mode="with-repositioning", seed=1), backend)
    assert not result.foul and result.placement is not None
    placed = place_cue_ball(game, result.placement)
    s = result.stroke
    assert admissible(TABLE, placed.balls, np.array([s.angle]), DEFAULT_PROFILE)[0]
    batch = backend.run(TABLE, PlanConfig().params, placed.balls.positions[None], np.zeros(1, np.int64),
                        np.array([[s.angle, s.impulse, s.side, s.top]]))
    assert judge_batch(placed, batch).foul[0] == Foul.NONE

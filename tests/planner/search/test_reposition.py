"""Repositioning (SPEC §6, the paper's `with repositioning`: the cue ball "slightly moved
such that the robot is able to execute a legal stroke"): with the control action set the
planner moves the cue ball to where a legal stroke exists, not merely to the nearest spot
from which some angle can be reached."""

from __future__ import annotations

import numpy as np

from physics import CUE, Stroke, Table, TableState, simulate
from planner.game.rules import Foul, judge_batch
from planner.game.state import GameState, Group
from planner.robot.reach import DEFAULT_PROFILE, admissible
from planner.search import PlanConfig, plan
from workers import LocalBackend

TABLE = Table.preset("8ft")
L, W = TABLE.length, TABLE.width


def _game() -> GameState:
    """The cue ball at the table's centre, out of the robot's reach in every direction; the
    robot's only ball off to the side, where the nearest reachable spots aim past it."""
    balls = TableState.from_positions({CUE: (L / 2, W / 2), 1: (L / 2 + 0.6, 0.5), 9: (0.3, 0.3), 10: (1.9, 0.2)})
    return GameState(balls=balls, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False, strokes=5,
                     is_break=False, winner=None, draw=False, table=TABLE)


def test_the_cue_ball_goes_where_a_legal_stroke_can_be_played():
    """The planned stroke is admissible from the spot and legal as planned; a robot that
    can reach a stroke is not moved."""
    game = _game()
    assert not admissible(TABLE, game.balls, np.linspace(-np.pi, np.pi, 64, endpoint=False), DEFAULT_PROFILE).any()
    result = plan(game, PlanConfig(depth=1, kinematic_mode="with-repositioning", seed=3), LocalBackend())
    assert result.repositioned is not None and not result.foul
    x, y = result.repositioned
    assert np.hypot(x - L / 2, y - W / 2) < 1.0
    moved = game.balls.with_ball(CUE, result.repositioned)
    s = result.stroke
    assert admissible(TABLE, moved, np.array([s.angle]), DEFAULT_PROFILE)[0]
    out = simulate(TABLE, moved, Stroke(s.angle, s.impulse, s.side, s.top))
    batch = LocalBackend().run(TABLE, PlanConfig().params, moved.positions[None], np.zeros(1, np.int64),
                               np.array([[s.angle, s.impulse, s.side, s.top]]))
    assert judge_batch(game.replace(balls=moved), batch).foul[0] == Foul.NONE
    assert out.final.has(CUE)
    reachable = game.replace(balls=moved)  # where it can reach a stroke, it does not move
    assert plan(reachable, PlanConfig(depth=1, kinematic_mode="with-repositioning", seed=3),
                LocalBackend()).repositioned is None

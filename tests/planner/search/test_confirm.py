"""The root's chosen safety, confirmed (planner.search.confirm): a safety whose few samples
were lucky is played again, its Q re-estimated by stratifying on the foul, and the ranking
follows; pots and unlucky draws are left alone."""

from __future__ import annotations

import numpy as np
import pytest

from physics import Table, TableState
from planner.game.state import GameState, Group
from planner.search import PlanConfig
from planner.search.confirm import CONFIRM_PLAYS, confirm
from planner.search.tree import Node, SearchContext
from planner.shots.actions import KIND_POT, KIND_SAFETY, Actions
from workers import LocalBackend

TABLE = Table.preset("8ft")
K = 12


def _root(kinds, fouled, values) -> tuple[SearchContext, Node]:
    """A root on an open table (cue ball, one solid beside it) whose rows are row 0 a
    stroke into open cloth (it fouls every time it is played), row 1 a full hit on the
    solid; its samples' values and fouls as given (reward = v, child values 0)."""
    game = GameState(balls=TableState.from_positions({0: (1.0, 0.55), 1: (1.3, 0.55), 8: (2.0, 1.0)}),
                     groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False, strokes=3,
                     is_break=False, winner=None, draw=False, table=TABLE)
    ctx = SearchContext(game, PlanConfig(depth=1, seed=3, kinematic_mode="without-constraints"), LocalBackend(), None)
    strokes = np.array([[np.pi, 0.02, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0]])
    n = len(kinds)
    acts = Actions(strokes[:n], np.full(n, -1), np.full(n, -1), np.zeros(n), np.array(kinds, np.int8),
                   np.zeros(n, np.int64))
    root = Node(game, (), True, [game], [None], acts)
    root.reward = np.array(values, float)
    root.child_values = np.zeros_like(root.reward)
    root.fouled = np.array(fouled, bool)
    root.q = root.reward.mean(axis=1)
    root.value = float(root.q.max())
    return ctx, root


def test_a_lucky_safety_is_played_again_and_loses_its_place():
    """Row 0 fouled once in 12 samples (Q 0.83) but fouls every time: with 16 more plays
    p̂ = 17/28 and Q' = (1 − p̂)·1 + p̂·(−1); row 1 (Q 0.5, never fouls) tops the ranking
    and keeps its Q."""
    fouled = [[True] + [False] * (K - 1), [False] * K]
    values = [[-1.0] + [1.0] * (K - 1), [0.5] * K]
    ctx, root = _root([KIND_SAFETY, KIND_SAFETY], fouled, values)
    confirm(ctx, root)
    p = (1 + CONFIRM_PLAYS) / (K + CONFIRM_PLAYS)
    assert root.q[0] == pytest.approx((1 - p) * 1.0 + p * -1.0)
    assert root.q[1] == pytest.approx(0.5) and int(np.argmax(root.q)) == 1 and root.value == pytest.approx(0.5)
    assert ctx.simulations == 2 * CONFIRM_PLAYS


def test_a_row_without_fouling_samples_takes_the_roots_foul_value():
    """Row 0 never fouled in its samples: its fouls in the extra plays are valued at the
    mean v of every fouling sample at the root (row 1's, −2)."""
    fouled = [[False] * K, [True] * 6 + [False] * 6]
    values = [[1.0] * K, [-2.0] * 6 + [0.0] * 6]
    ctx, root = _root([KIND_SAFETY, KIND_SAFETY], fouled, values)
    confirm(ctx, root)
    p = CONFIRM_PLAYS / (K + CONFIRM_PLAYS)
    assert root.q[0] == pytest.approx((1 - p) * 1.0 + p * -2.0)


def test_a_pot_on_top_is_not_confirmed():
    fouled = [[True] + [False] * (K - 1), [False] * K]
    values = [[-1.0] + [1.0] * (K - 1), [0.5] * K]
    ctx, root = _root([KIND_POT, KIND_SAFETY], fouled, values)
    before = root.q.copy()
    confirm(ctx, root)
    assert np.array_equal(root.q, before) and ctx.simulations == 0


def test_the_paper_action_set_is_left_alone():
    fouled = [[True] + [False] * (K - 1), [False] * K]
    values = [[-1.0] + [1.0] * (K - 1), [0.5] * K]
    ctx, root = _root([KIND_SAFETY, KIND_SAFETY], fouled, values)
    ctx.cfg = PlanConfig(depth=1, actions="paper")
    before = root.q.copy()
    confirm(ctx, root)
    assert np.array_equal(root.q, before)

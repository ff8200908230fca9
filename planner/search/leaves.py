"""Leaf values (24)/(25) and the value of a lost turn (SPEC §8).

A leaf state is valued without simulation by the mover's best direct shot over the
compiled shot grid: V = max Ps · Rn on the robot's turn, −max Ph · Rn on the human's (Ph
weighed by the human model's weaknesses: ``leaf_probability``; with ball in hand the
geometric Ph alone), with
Rn = w when the only target left is the 8 (its pot wins), else 1.  With ball in hand the
cue ball is tried at ``LEAF_BACKOFF`` behind each target, in line with its nearest pocket.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from physics import CUE, EIGHT
from planner.game.rules import foul_without_shot
from planner.game.state import GameState, target_masks
from planner.search.tree import SearchContext
from planner.shots.actions import best_probability_hand, leaf_probability, placement_spots

LEAF_BACKOFF = (0.25,)  # m: ball-in-hand spots tried at the leaves (one per target ball)
LEAF_CHUNK = 4096  # leaves valued between two looks at the deadline (~25 ms)


def _in_chunks(ctx: SearchContext, values, *sliced: np.ndarray) -> np.ndarray:
    """``values(*chunk, threads=)`` over the rows of ``sliced``, ``LEAF_CHUNK`` rows at a time
    with the deadline checked between (each leaf's value is its own: the same numbers in
    one call)."""
    n = len(sliced[0])
    out = np.empty(n)
    for lo in range(0, n, LEAF_CHUNK):
        ctx.check_time()
        out[lo:lo + LEAF_CHUNK] = values(*(a[lo:lo + LEAF_CHUNK] for a in sliced), threads=ctx.threads)
    return out


def leaf_values(ctx: SearchContext, positions, groups, mover, bih, force_bih) -> np.ndarray:
    """V of non-terminal leaf states: ±(best pot probability) · Rn."""
    n = len(positions)
    out = np.zeros(n)
    if n == 0:
        return out
    masks = target_masks(positions, groups.astype(np.int64), mover)
    rn = np.where(masks == np.int64(1 << EIGHT), ctx.cfg.w, 1.0)
    robot_turn = mover == ctx.robot
    hand = bih | force_bih | np.isnan(positions[:, CUE, 0])
    best = np.zeros(n)
    for turn in (True, False):
        judge = ctx.judge(turn)
        sel = np.flatnonzero((robot_turn == turn) & ~hand)
        best[sel] = _in_chunks(ctx, partial(leaf_probability, judge, ctx.geom, ctx.table), positions[sel], masks[sel])
        sel = np.flatnonzero((robot_turn == turn) & hand)
        if len(sel):
            owner, spots = placement_spots(ctx.table, positions[sel], masks[sel], ctx.cfg.params,
                                           LEAF_BACKOFF, nearest_pocket=True)
            hand_values = partial(best_probability_hand, judge, ctx.geom, positions[sel], masks[sel])
            p = _in_chunks(ctx, hand_values, owner, spots)
            np.maximum.at(best, sel[owner], p)
    sign = np.where(robot_turn, 1.0, -1.0)
    return sign * best * rn


def foul_value(ctx: SearchContext, game: GameState) -> float:
    """γ V of the turn lost without a stroke, the next state valued as a leaf."""
    after, _ = foul_without_shot(game)
    if after.over:
        return 0.0
    v = leaf_values(ctx,
        after.balls.positions[None], np.array([after.groups], np.int8), np.array([after.to_move]),
        np.array([False]), np.array([True]),
    )
    return ctx.gamma(ctx.robot_to_move(game)) * float(v[0])

"""Backward induction (26)/(27): Q(S, a) = mean over samples of R + γ V(S'), γr after robot
strokes and γh after human strokes; V = max over the robot's actions, and at human nodes
by the opponent mode (min for ``minimax`` and ``rational``, the predicted stroke for
``predictive``).  Depth 0: Q = Ps · Rn of each root shot (24)."""

from __future__ import annotations

import numpy as np

from physics import EIGHT
from planner.search.tree import Node, SearchContext
from planner.shots.actions import KIND_POT


def backup(ctx: SearchContext, node: Node) -> float:
    if node.settled is not None:
        node.value = node.settled
        return node.value
    if node.forced is not None:
        node.value = node.forced
        return node.value
    if len(node.actions) == 0:
        node.value = 0.0
        return 0.0
    gamma = ctx.gamma(node.robot_turn)
    node.q = (node.reward + gamma * node.child_values).mean(axis=1)
    if node.robot_turn:
        node.value = float(node.q.max())
    elif node.predicted is not None:
        node.value = float(node.q[node.predicted])
    else:
        node.value = float(node.q.min())
    return node.value


def backup_tree(ctx: SearchContext, node: Node) -> float:
    if node.children is not None:
        vals = np.array([0.0 if k.game.over else backup_tree(ctx, k) for k in node.children])
        node.child_values = vals.reshape(node.rows.shape)
    return backup(ctx, node)


def depth0(ctx: SearchContext, root: Node) -> None:
    """No simulation: Q = Ps · Rn of each root shot (24)."""
    acts = root.actions
    rn = np.where(acts.ball == EIGHT, ctx.cfg.w, 1.0)
    root.q = np.where(acts.kind == KIND_POT, acts.prob * rn, 0.0)

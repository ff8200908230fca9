"""The root's chosen safety, confirmed (control of the table, SPEC §8).

A root with many safeties picks the one whose few samples (about 12) happened to foul
least: a stroke that fouls two times in five shows two fouls in twelve one time in twelve,
and among 25 safeties one such draw is likely.  So before the plan is returned, a safety
that tops the ranking is played ``CONFIRM_PLAYS`` more times with the robot's noise (its
own Philox stream), and its Q is re-estimated by stratifying on the foul:

    Q' = (1 − p̂) · mean(v | legal samples) + p̂ · mean(v | fouling samples),

v = R + γ V of each of the tree's samples of the row, p̂ the share of fouls over its
samples and the extra plays (a row without fouling samples takes the mean v of every
fouling sample at the root; a root without any, the value of a turn lost, ``foul_value``).
If another row now tops it, that one is confirmed in turn (safeties only, at most
``CONFIRM_TRIES``).  The extra plays only count fouls — no leaf is valued — so the
stroke's leave keeps the tree's estimate at any depth.
"""

from __future__ import annotations

import numpy as np

from planner.game.rules import Foul, judge_batch
from planner.game.skill import noisy_strokes
from planner.search.config import ActionSet
from planner.search.leaves import foul_value
from planner.search.tree import Node, SearchContext
from planner.shots.actions import KIND_POT

CONFIRM_PLAYS = 16
CONFIRM_TRIES = 3
CONFIRM_KEY = (1 << 30) + 1  # the noise stream's first path element (no action index reaches it)


def confirm(ctx: SearchContext, root: Node) -> None:
    """Re-estimate the Q of the root's best safeties (the module docstring); ``root.q`` and
    ``root.value`` updated in place."""
    acts = root.actions
    if (ctx.cfg.actions != ActionSet.CONTROL or root.q is None or root.fouled is None
            or root.reward is None or len(acts) < 2):
        return
    v = root.reward + ctx.gamma(True) * root.child_values
    fouled = root.fouled
    q = root.q.copy()
    done: set[int] = set()
    for _ in range(CONFIRM_TRIES):
        best = int(np.argmax(q))
        if acts.kind[best] == KIND_POT or best in done:
            break
        done.add(best)
        legal = v[best][~fouled[best]]
        if not len(legal):
            continue  # every sample fouled: its Q is the fouls' already
        fouls = int(fouled[best].sum()) + _fouls(ctx, root, best)
        p = fouls / (fouled.shape[1] + CONFIRM_PLAYS)
        if fouled[best].any():
            bad = float(v[best][fouled[best]].mean())
        else:  # the root's fouling samples, or where none fouled the turn lost (valued only when needed)
            bad = float(v[fouled].mean()) if fouled.any() else foul_value(ctx, root.game)
        q[best] = (1 - p) * float(legal.mean()) + p * bad
    root.q = q
    root.value = float(q.max())


def _fouls(ctx: SearchContext, root: Node, row: int) -> int:
    """Fouls in ``CONFIRM_PLAYS`` noisy plays of root row ``row``."""
    acts = root.actions
    stance = int(acts.stance[row])
    game = root.stances[stance]
    planned = np.repeat(acts.strokes[row][None], CONFIRM_PLAYS, axis=0)
    executed = noisy_strokes(planned, ctx.cfg.robot, ctx.noise((CONFIRM_KEY, row), CONFIRM_PLAYS))
    batch = ctx.run(game.balls.positions[None], np.zeros(CONFIRM_PLAYS, np.int64), executed)
    return int((judge_batch(game, batch).foul != Foul.NONE).sum())

"""The plan (SPEC §8): a search to a fixed depth, or iterative deepening within a time
budget.

``search`` builds the tree level by level (``expand``) and backs it up (``backup``).  With
``time_budget`` the planner deepens (depth 0, 1, … up to ``depth``), does not start a depth
when less time is left than the previous depth took (a deeper tree costs more), abandons
one that overruns the budget, and returns the deepest completed plan.  Depth 0 always
completes.  The break is not planned here: the robot plays the break searched for its
strength, noise and reach (``planner.game.breaks``), from the spot that search chose —
with the paper's action set, the full-strength stroke at the apex (``own_break``).
"""

from __future__ import annotations

import threading
import time

import numpy as np

from physics import Stroke
from planner.game.skill import own_break
from planner.game.state import GameState, place_for_break
from planner.search.backup import backup_tree, depth0
from planner.search.breaks import searched_break
from planner.search.config import ActionSet, PlanConfig
from planner.search.confirm import confirm
from planner.search.expand import expand, prepare, prepare_level
from planner.search.finish import finish_level
from planner.search.result import PlanResult, Suggestion, TreeStats
from planner.search.tree import Deadline, Node, SearchContext
from planner.shots.actions import KIND_POT
from planner.simulation import SimulationBackend

HALVING_KEY = 1 << 30  # the noise stream of the root's halving (no action index reaches it)


def search(ctx: SearchContext, depth: int) -> Node:
    root = Node(ctx.root_game, (), True)
    prepare(ctx, root, root=True)
    if root.forced is not None or depth == 0:
        if root.forced is None:
            depth0(ctx, root)
        return root
    halve(ctx, root)
    level = [root]
    for d in range(depth):
        last = d == depth - 1
        children = expand(ctx, level, last)
        if last:
            break
        level = [kid for kid in children if not kid.game.over]
        if d == depth - 2:  # the next level is the last: settled group by group (finish)
            finish_level(ctx, level)
            break
        prepare_level(ctx, level)
        if not level:
            break
    backup_tree(ctx, root)
    confirm(ctx, root)
    return root


def halve(ctx: SearchContext, root: Node) -> None:
    """Successive halving at the root (``PlanConfig.halving_*``): every row played
    ``halving_samples`` times and valued one stroke deep (reward + γ leaf value, noise from
    its own stream), the best ``halving_keep`` kept in their order — a third of them the
    best safeties, when the root has any — for the full search."""
    cfg = ctx.cfg
    acts = root.actions
    if cfg.actions != ActionSet.CONTROL or len(acts) <= cfg.halving_keep:
        return
    probe = Node(root.game, (HALVING_KEY,), True, root.stances, root.placements, acts)
    ctx.fixed_samples = cfg.halving_samples
    try:
        expand(ctx, [probe], last=True)
    finally:
        ctx.fixed_samples = None
    q = (probe.reward + ctx.gamma(True) * probe.child_values).mean(axis=1)
    safe = np.flatnonzero(acts.kind != KIND_POT)
    safe = safe[np.argsort(-q[safe], kind="stable")][: cfg.halving_keep // 3]
    rest = np.setdiff1d(np.arange(len(acts)), safe)
    rest = rest[np.argsort(-q[rest], kind="stable")][: cfg.halving_keep - len(safe)]
    root.actions = acts.take(np.sort(np.concatenate([safe, rest])))


def _result(ctx: SearchContext, root: Node, depth: int, started: float) -> PlanResult:
    cfg = ctx.cfg
    stats = TreeStats(ctx.nodes, ctx.simulations, ctx.batches, time.perf_counter() - started, depth)
    if root.forced is not None:
        foul = Suggestion(Stroke(0.0, cfg.robot.p_min), root.forced, 0.0, None, None, "foul")
        return PlanResult((foul,), stats, ctx.robot, foul=True)
    acts = root.actions
    order = np.argsort(-root.q, kind="stable")[: cfg.suggestions]
    out = []
    for a in order:
        s = acts.strokes[a]
        pot = acts.kind[a] == KIND_POT
        out.append(Suggestion(
            stroke=Stroke(float(s[0]), float(s[1]), float(s[2]), float(s[3])),
            q=float(root.q[a]), ps=float(acts.prob[a]),
            ball=int(acts.ball[a]) if pot else None, pocket=int(acts.pocket[a]) if pot else None,
            kind="pot" if pot else "safety", placement=root.placements[int(acts.stance[a])],
        ))
    return PlanResult(tuple(out), stats, ctx.robot, repositioned=root.repositioned)


def plan(game: GameState, config: PlanConfig, backend: SimulationBackend,
         stop: threading.Event | None = None) -> PlanResult:
    """The stroke for the player to move (the robot), SPEC §8.

    ``stop``: an event the caller may set to abandon the search; ``PlanCancelled`` is
    raised at the next chunk boundary.  With ``config.time_budget`` B the search deepens
    iteratively and returns the deepest depth that completed: the level in progress is cut
    at its next chunk boundary (backend calls sized to ~20 ms, nodes prepared in groups of
    ``NODE_GROUP``, leaf values in chunks; on a backend that maps the last level, the driver
    looks every 20 ms while the workers run it), so the plan returns within about B plus one
    chunk; a depth is not started when less time is left than the previous depth took.
    Depth 0 always completes.
    """
    if game.over:
        raise ValueError("plan: the game is over")
    started = time.perf_counter()
    if game.is_break:
        if config.actions == ActionSet.PAPER:  # the paper's robot: full strength at the apex
            game, placement = place_for_break(game, config.params)
            stroke = own_break(game.table, game.balls, config.robot, config.params)
        else:
            profile = config.profile if config.constrained else None
            game, stroke, placement = searched_break(game, config.robot, profile, config.params)
        best = Suggestion(stroke, 0.0, 0.0, None, None, "break", placement=placement)
        return PlanResult((best,), TreeStats(0, 0, 0, time.perf_counter() - started, 0), game.to_move)
    if config.time_budget is None:
        ctx = SearchContext(game, config, backend, None, stop)
        return _result(ctx, search(ctx, config.depth), config.depth, started)
    deadline = started + config.time_budget
    done: PlanResult | None = None
    last = 0.0  # seconds the previous depth took
    for depth in range(config.depth + 1):
        began = time.perf_counter()
        if done is not None and began + last > deadline:
            break  # a deeper search costs more than the last one: it cannot fit
        ctx = SearchContext(game, config, backend, deadline if done is not None else None, stop)
        try:
            root = search(ctx, depth)
        except Deadline:
            break
        done = _result(ctx, root, depth, started)
        last = time.perf_counter() - began
    return done

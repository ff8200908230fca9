"""Expanding the tree (SPEC §8): a node's candidate strokes, and a level's nodes simulated
together in one backend call.

Every node of a level proposes its candidate strokes (``planner.shots.actions``); each
candidate is executed K times with the mover's Gaussian noise (9), the noise of candidate
a at the node reached by ``path`` coming from a Philox stream keyed by (seed, path) read in
(candidate, sample) order, so the plan does not depend on batching or the backend.  The
level's strokes go to the ``SimulationBackend`` together (the last level a group of nodes
at a time: ``finish``); the rules judge every sample,
giving its reward R = Rη + Rυ (21)–(23) and the next state (or, on the last level, the
leaf value).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from physics import CUE, BatchResult
from planner.game.rules import Foul, judge_batch, next_state
from planner.game.skill import noisy_strokes
from planner.game.state import GameState, place_cue_ball
from planner.human.choice import choice_terms
from planner.robot.reach import KinematicMode, admissible, admissible_from, reposition, reposition_where
from planner.search.config import ActionSet, HumanNoise, OpponentMode, PlanConfig
from planner.search.leaves import foul_value, leaf_values
from planner.search.tree import Node, SearchContext
from planner.shots.actions import (
    KIND_POT,
    Actions,
    best_placements,
    pot_actions,
    pot_actions_many,
    safety_actions,
    safety_actions_many,
    with_spins,
)
from planner.shots.candidates import segment_blocked
from planner.shots.judge import Judge, JudgeKind
from planner.shots.probability import matching_sigma
from planner.shots.safeties import fallback_safeties, legal_safeties_many, plays_legally, verified

#: With repositioning: at most this many spots tried, spots closer than this (m) one spot.
REPOSITION_TRIES = 4
REPOSITION_SAME = 0.01
CLEAR_LINE_MOVE = 0.5  # m: how far ``_clear_line_spot`` looks for a spot that sees a target ball
#: Ball in hand with nothing legal from the pots' spots: the cue ball this far (m) behind a
#: target ball, in this many directions around it.
CONTACT_BACKOFF = (0.15, 0.3)
CONTACT_DIRECTIONS = 16

#: The shape of the legal safeties below the root (fewer candidates, none screened).
INNER_SAFETIES = {"balls": 3, "thickness": (-0.5, 0.0, 0.5), "speeds": (0.15, 0.35)}

#: A level's nodes are prepared this many at a time (one vectorised pass each), the
#: deadline checked between the groups.
NODE_GROUP = 24  # (~20 ms of preparation on this machine)


def prepare(ctx: SearchContext, node: Node, root: bool) -> None:
    """Fill the node's stances and candidate actions (at the root, aimed in the simulated
    AAD when ``root_simulated_aad``)."""
    _place(ctx, node)
    judge = ctx.judge(node.robot_turn)
    _finish(ctx, node, _node_actions(ctx, node.stances, judge, root), root)


def prepare_level(ctx: SearchContext, nodes: list[Node]) -> None:
    """``prepare`` (not the root) of a level's nodes: each player's candidates of every
    node judged together, ``NODE_GROUP`` nodes a pass, the deadline checked between."""
    for lo in range(0, len(nodes), NODE_GROUP):
        ctx.check_time()
        group = nodes[lo:lo + NODE_GROUP]
        for node in group:
            _place(ctx, node)
        actions: dict[int, Actions] = {}
        for robot_turn in (True, False):
            mine = [n for n in group if n.robot_turn == robot_turn]
            games = [g for n in mine for g in n.stances]
            found = iter(_stance_actions_many(ctx, games, ctx.judge(robot_turn)))
            for n in mine:
                actions[id(n)] = Actions.concat([next(found).with_stance(i) for i in range(len(n.stances))])
        for node in group:
            _finish(ctx, node, actions[id(node)], False)


def _place(ctx: SearchContext, node: Node) -> None:
    """The node's stances: its own state, or with ball in hand the best cue-ball spots."""
    ctx.nodes += 1
    game = node.game
    cfg = ctx.cfg
    if game.ball_in_hand:
        judge = ctx.judge(node.robot_turn)
        spots = best_placements(ctx.table, game.balls, game.target_mask(), judge, ctx.geom, cfg.placements, cfg.params)
        if len(spots) == 0:
            spots = np.array([fallback_spot(game, judge, cfg)])
        node.stances = [place_cue_ball(game, (float(x), float(y)), cfg.params) for x, y in spots]
        node.placements = [(float(x), float(y)) for x, y in spots]
    else:
        node.stances, node.placements = [game], [None]


def _finish(ctx: SearchContext, node: Node, actions: Actions, root: bool) -> None:
    """Keep the node's actions; a constrained robot with none — or, at a ``control`` root,
    none it can play legally (``plays_legally``) — repositions (with repositioning) or,
    with ball in hand and ``control``, places the cue ball for contact
    (``_contact_placements``); with ``control`` a node still without any plays the fan's
    first strokes (``fallback_safeties``), else it fouls."""
    game, cfg = node.game, ctx.cfg
    judge = ctx.judge(node.robot_turn)
    actions = _reachable(ctx, node.stances, actions, judge)
    if judge.constrained and not game.ball_in_hand and cfg.kinematic_mode == KinematicMode.WITH_REPOSITIONING:
        if cfg.actions == ActionSet.CONTROL and root:
            actions = _verified(ctx, node.stances, actions, judge)
            if not plays_legally(actions):
                actions = _reposition_for_legal(ctx, node, judge, actions)
        elif not len(actions):
            actions = _reposition(ctx, node, judge, root)
    if not len(actions) and judge.constrained and game.ball_in_hand and cfg.actions == ActionSet.CONTROL:
        actions = _contact_placements(ctx, node, judge, root)
    if not len(actions) and cfg.actions == ActionSet.CONTROL:  # after repositioning had its chance
        actions = fallback_safeties(ctx.table, node.stances, judge, cfg.params)
    node.actions = actions
    ctx.simulations += actions.simulations
    if len(actions) == 0:
        node.forced = foul_value(ctx, game)


def _verified(ctx: SearchContext, stances: list[GameState], actions: Actions, judge: Judge) -> Actions:
    """A root without a pot: its safeties' legality measured longer
    (``planner.shots.safeties.verified``), since it decides whether the robot may move the
    cue ball; with a pot, the actions as they are (a pot is a legal stroke)."""
    if (actions.kind == KIND_POT).any():
        return actions
    cfg = ctx.cfg
    return verified(ctx.table, stances, actions, judge, ctx.backend, cfg.params, cfg.safety_screen, cfg.seed)


def _reposition_for_legal(ctx: SearchContext, node: Node, judge: Judge, actions: Actions) -> Actions:
    """The root robot reaches no stroke it can play legally (no pot; no safety legal in
    ``MIN_LEGAL`` of its verified plays — ``plays_legally``): the cue ball moved as
    ``_reposition`` moves it, to the nearest spot whose strokes include a legal one (the
    paper's rule: "moved such that the robot is able to execute a legal stroke"); none:
    the node keeps its own strokes, or where it had none, ``_reposition``'s choice."""
    moved = _reposition(ctx, node, judge, True, want=plays_legally,
                        refine=lambda stances, acts: _verified(ctx, stances, acts, judge), clear_line=True)
    if plays_legally(moved) or not len(actions):
        ctx.simulations += actions.simulations
        return moved
    ctx.simulations += moved.simulations
    node.stances, node.repositioned = [node.game], None
    return actions


def _reposition(ctx: SearchContext, node: Node, judge: Judge, root: bool, want=len, refine=None,
                clear_line: bool = False) -> Actions:
    """The cue ball moved so that the robot can play a stroke (the paper's `with
    repositioning`: "slightly moved such that the robot is able to execute a legal
    stroke"): the spots nearest to it from which some stroke is admissible, or the line to
    a target ball is (``reposition``), tried nearest first, at most ``REPOSITION_TRIES``;
    the first with a reachable candidate (``want``: one whose reachable strokes, passed
    through ``refine`` (stances, actions) → actions, satisfy it) is taken (none: the first
    with any reachable stroke, else the nearest, for the fallback).  With ``clear_line``, where
    no spot satisfies ``want``, last the nearest spot from which a target ball's line is
    clear and within reach (``_clear_line_spot``).
    The paper's action set keeps the paper's rule: the nearest spot with some admissible
    stroke."""
    game, cfg = node.game, ctx.cfg
    pos = game.balls.positions
    cue = pos[CUE]
    mask = game.target_mask()
    angles: list[float | None] = [None]
    if cfg.actions == ActionSet.CONTROL:
        angles += [math.atan2(pos[b, 1] - cue[1], pos[b, 0] - cue[0]) for b in range(1, 16)
                   if (mask >> b) & 1 and not np.isnan(pos[b, 0])]
    spots = []
    for angle in angles:
        try:
            xy = np.asarray(reposition(ctx.table, game.balls, angle, cfg.profile, cfg.params), float)
        except ValueError:
            continue
        if all(np.hypot(*(xy - s)) > REPOSITION_SAME for s in spots):
            spots.append(xy)
    spots.sort(key=lambda xy: float(np.hypot(*(xy - cue))))
    tried = []

    def attempt(xy: np.ndarray) -> bool:
        stances = [game.replace(balls=game.balls.with_ball(CUE, (float(xy[0]), float(xy[1]))))]
        actions = _reachable(ctx, stances, _node_actions(ctx, stances, judge, root), judge)
        if refine is not None:
            actions = refine(stances, actions)
        tried.append((xy, stances, actions))
        return bool(want(actions))

    if not any(attempt(xy) for xy in spots[:REPOSITION_TRIES]) and clear_line:
        xy = _clear_line_spot(ctx, game)
        if xy is not None:
            attempt(np.asarray(xy, float))
    if not tried:  # nowhere on the table: the robot fouls
        return Actions.empty()
    xy, node.stances, actions = next((t for t in tried if want(t[2])), next((t for t in tried if len(t[2])), tried[0]))
    node.repositioned = (float(xy[0]), float(xy[1]))
    return actions


def _clear_line_spot(ctx: SearchContext, game: GameState) -> tuple[float, float] | None:
    """The nearest cue-ball spot (within ``CLEAR_LINE_MOVE``) from which the robot can play
    a full-ball hit on one of its target balls along a path no other ball blocks: where
    the targets are hidden from every spot the angles of ``reposition`` give (a hooked
    cue ball), the move that lets it play a legal stroke."""
    cfg = ctx.cfg
    pos = game.balls.positions
    R = cfg.params.radius
    mask = game.target_mask()
    targets = [b for b in range(1, 16) if (mask >> b) & 1 and not np.isnan(pos[b, 0])]
    if not targets:
        return None

    def sees(points: np.ndarray) -> np.ndarray:
        ok = np.zeros(len(points), bool)
        for b in targets:
            rel = pos[b] - points
            d = np.hypot(rel[:, 0], rel[:, 1])
            exclude = np.zeros((1, 16), bool)
            exclude[0, [CUE, b]] = True
            contact = pos[b] - 2 * R * rel / d[:, None]
            ok |= (admissible_from(ctx.table, game.balls, points, np.arctan2(rel[:, 1], rel[:, 0]), cfg.profile,
                                   cfg.params)
                   & ~segment_blocked(points, contact, pos, exclude, 2 * R))
        return ok

    return reposition_where(ctx.table, game.balls, sees, cfg.profile, cfg.params, max_move=CLEAR_LINE_MOVE)


def _contact_placements(ctx: SearchContext, node: Node, judge: Judge, root: bool) -> Actions:
    """Ball in hand where no spot of ``best_placements`` (chosen for pots) lets the robot
    play a legal stroke: the cue ball put ``CONTACT_BACKOFF`` behind a target ball in
    ``CONTACT_DIRECTIONS`` directions, where the line to the ball is admissible; the first
    ``REPOSITION_TRIES`` such spots (targets nearest the table's centre first) become the
    node's stances, those with a reachable candidate kept (none: the node as it was)."""
    game, cfg = node.game, ctx.cfg
    pos = game.balls.positions
    mask = game.target_mask()
    targets = [b for b in range(1, 16) if (mask >> b) & 1 and not np.isnan(pos[b, 0])]
    centre = np.array([ctx.table.length / 2, ctx.table.width / 2])
    targets.sort(key=lambda b: float(np.hypot(*(pos[b] - centre))))
    phi = 2 * np.pi * np.arange(CONTACT_DIRECTIONS) / CONTACT_DIRECTIONS
    stances, spots = [], []
    for b, d, a in itertools.product(targets, CONTACT_BACKOFF, phi):
        xy = (float(pos[b, 0] + d * math.cos(a)), float(pos[b, 1] + d * math.sin(a)))
        try:
            placed = place_cue_ball(game, xy, cfg.params)
        except ValueError:
            continue
        if admissible(ctx.table, placed.balls, np.array([a + math.pi]), cfg.profile, cfg.params)[0]:
            stances.append(placed)
            spots.append(xy)
            if len(stances) == REPOSITION_TRIES:
                break
    if not stances:
        return Actions.empty()
    actions = _reachable(ctx, stances, _node_actions(ctx, stances, judge, root), judge)
    if len(actions):
        node.stances, node.placements = stances, spots
    return actions


def _reachable(ctx: SearchContext, stances: list[GameState], actions: Actions, judge: Judge) -> Actions:
    """With ``control`` and a constrained robot, only the rows whose planned angle it can
    reach from their stance (a pot's chance counts the part of its AAD within reach, but
    its aim, the AAD's centre, may lie outside it; the paper's set keeps such rows)."""
    cfg = ctx.cfg
    if cfg.actions != ActionSet.CONTROL or not judge.constrained or not len(actions):
        return actions
    keep = np.zeros(len(actions), bool)
    for s, stance in enumerate(stances):
        rows = np.flatnonzero(actions.stance == s)
        if len(rows):
            keep[rows] = admissible(ctx.table, stance.balls, actions.strokes[rows, 0], cfg.profile, cfg.params)
    return actions if keep.all() else actions.take(np.flatnonzero(keep))


def _node_actions(ctx: SearchContext, stances: list[GameState], judge: Judge, root: bool) -> Actions:
    return Actions.concat([_stance_actions(ctx, g, judge, root).with_stance(i) for i, g in enumerate(stances)])


def _stance_actions(ctx: SearchContext, game: GameState, judge: Judge, root: bool) -> Actions:
    cfg = ctx.cfg
    if not root:
        return _stance_actions_many(ctx, [game], judge)[0]
    mask = game.target_mask()
    if cfg.root_simulated_aad:
        combos = cfg.indirect_below if cfg.actions == ActionSet.CONTROL else None
        pots = pot_actions(ctx.table, game.balls, mask, judge, cfg.candidates, cfg.intensities, cfg.params,
                           simulated=True, indirect_below=combos)
    else:
        pots = pot_actions_many(ctx.table, [game.balls], np.array([mask]), judge, cfg.candidates, cfg.intensities,
                                cfg.params)[0]
    if cfg.actions == ActionSet.PAPER:
        return Actions.concat([pots, safety_actions(ctx.table, game.balls, mask, judge, cfg.safeties, cfg.params)])
    safe = legal_safeties_many(ctx.table, [game], judge, cfg.root_safeties, ctx.backend, cfg.params,
                               screen=cfg.safety_screen, seed=cfg.seed)[0]
    return Actions.concat([with_spins(pots, cfg.spins, len(cfg.intensities)), safe])


def _stance_actions_many(ctx: SearchContext, games: list[GameState], judge: Judge) -> list[Actions]:
    """The pots and safeties of many stances of one player, in one pass each."""
    cfg = ctx.cfg
    balls = [g.balls for g in games]
    masks = np.array([g.target_mask() for g in games], np.int64)
    pots = pot_actions_many(ctx.table, balls, masks, judge, cfg.candidates, cfg.intensities, cfg.params)
    if cfg.actions == ActionSet.PAPER:
        safe = safety_actions_many(ctx.table, balls, masks, judge, cfg.safeties, cfg.params)
    else:
        safe = legal_safeties_many(ctx.table, games, judge, 2 * cfg.safeties, ctx.backend, cfg.params,
                                   **INNER_SAFETIES)
    return [Actions.concat([p, s]) for p, s in zip(pots, safe)]


def fallback_spot(game: GameState, judge: Judge, cfg: PlanConfig) -> tuple[float, float]:
    """A legal ball-in-hand spot when no straight-in spot is free: the nearest to the head
    spot the player can play from."""
    table = game.table
    head = (table.length / 4.0, table.width / 2.0)
    state = game.balls.with_ball(CUE, head)
    return reposition(table, state, None, cfg.profile, cfg.params)


def human_sigma(ctx: SearchContext, acts: Actions) -> np.ndarray | None:
    """The angle noise of a human node's candidates as this search believes the human
    executes (``PlanConfig.human_noise``): with ``matched`` and a human judged by Ph, each
    pot's σ* under which its Ps over its AAD equals its Ph (``matching_sigma``), safeties
    the human's σθ (NaN); None (the human's σθ throughout) otherwise."""
    if ctx.cfg.human_noise != HumanNoise.MATCHED or ctx.human_judge.kind != JudgeKind.HUMAN:
        return None
    pot = acts.kind == KIND_POT
    return np.where(pot, matching_sigma(acts.half_widths(), acts.prob), np.nan)


def expand(ctx: SearchContext, nodes: list[Node], last: bool) -> list[Node]:
    """Simulate every candidate of ``nodes``; fill their rewards and, on the last level,
    their leaf values; return the child nodes otherwise."""
    starts, index, strokes = [], [], []
    n_start = 0
    live = [n for n in nodes if n.forced is None and len(n.actions)]
    for node in live:
        ctx.check_time()
        skill = ctx.skill(node.robot_turn)
        acts = node.actions
        K = ctx.samples(len(acts))
        planned = np.repeat(acts.strokes, K, axis=0)
        sigma = None if node.robot_turn else human_sigma(ctx, acts)
        executed = noisy_strokes(planned, skill, ctx.noise(node.path, len(acts) * K),
                                 None if sigma is None else np.repeat(sigma, K))
        base = sum(len(i) for i in index)
        node.rows = (base + np.arange(len(acts) * K)).reshape(len(acts), K)
        starts.extend(g.balls.positions for g in node.stances)
        index.append(n_start + np.repeat(acts.stance, K))
        strokes.append(executed)
        n_start += len(node.stances)
    if not live:
        return []
    batch = ctx.run(np.stack(starts), np.concatenate(index), np.concatenate(strokes))
    n_rows = len(batch)
    reward = np.zeros(n_rows)
    over = np.zeros(n_rows, bool)
    mover = np.zeros(n_rows, np.int64)
    groups = np.zeros((n_rows, 2), np.int8)
    bih = np.zeros(n_rows, bool)
    fouled = np.zeros(n_rows, bool)
    children: list[Node] = []
    r = ctx.robot
    w = ctx.cfg.w
    for node in live:
        ctx.check_time()
        K = node.rows.shape[1]
        kids: list[Node | None] = [None] * node.rows.size
        for s, stance in enumerate(node.stances):
            acts_s = np.flatnonzero(node.actions.stance == s)
            rows = node.rows[acts_s].ravel()
            sub = batch.take(rows)
            j = judge_batch(stance, sub)
            pbg = j.pocketed_by_group.astype(np.float64)
            reward[rows] = pbg[:, r] - pbg[:, 1 - r] + w * ((j.winner == r).astype(float) - (j.winner == 1 - r))
            over[rows] = j.over
            me = stance.to_move
            mover[rows] = np.where(j.keeps_turn, me, 1 - me)
            groups[rows] = j.groups
            bih[rows] = j.ball_in_hand_next
            fouled[rows] = j.foul != Foul.NONE
            if not last:
                for k in range(len(rows)):
                    a, sample = int(acts_s[k // K]), k % K
                    child = next_state(stance, sub, j, k, ctx.cfg.params)
                    kids[a * K + sample] = Node(child, (*node.path, a, sample), child.to_move == r)
        node.reward = reward[node.rows]
        node.fouled = fouled[node.rows]
        if not last:
            node.children = kids
            children.extend(kids)
    if last:
        values = np.zeros(n_rows)
        live_rows = ~over
        values[live_rows] = leaf_values(ctx, 
            batch.final_positions[live_rows], groups[live_rows], mover[live_rows], bih[live_rows],
            np.zeros(int(live_rows.sum()), bool),
        )
        for node in live:
            node.child_values = values[node.rows]
    _predict_human(ctx, live, batch)
    return children


def _predict_human(ctx: SearchContext, live: list[Node], batch: BatchResult) -> None:
    """Predictive mode: the human's predicted stroke at each human node (SPEC §7)."""
    if ctx.cfg.opponent_mode != OpponentMode.PREDICTIVE:
        return
    mid = min(range(len(ctx.cfg.intensities)), key=lambda i: abs(ctx.cfg.intensities[i] - 1.0))
    m = len(ctx.cfg.intensities)
    for node in live:
        if node.robot_turn:
            continue
        acts = node.actions
        pots = np.flatnonzero((acts.kind == KIND_POT) & (acts.stance == 0))
        pots = pots[(np.arange(len(pots)) % m) == mid]
        if len(pots) == 0:
            continue
        terms = choice_terms(node.stances[0], acts.strokes[pots], acts.prob[pots], ctx.cfg.human,
                             ctx.backend, ctx.geom, ctx.cfg.params)
        ctx.simulations += len(pots)
        node.predicted = int(pots[terms.choose(ctx.cfg.human.gamma)])

"""Safeties that are legal by construction (SPEC §8, control of the table): strokes that
meet an own ball first and send a ball to a cushion, over a spread of contact thickness,
speed and kicks, kept where simulation says they are legal.

Candidates per stance, for each target ball (nearest first, ``BALLS``): a direct hit at
each of ``THICKNESS`` (the ball's centre that far, × 2R, to the side of the cue ball's
path; the path to the contact clear of every other ball); where no direct row is left — no
clear path, or for a constrained robot none within its reach — kicks off one cushion or
off two adjacent ones (the ball mirrored in the cushion lines, every leg clear) at
``KICK_THICKNESS`` and ``KICK_SPEEDS``; the direct rows at every impulse of ``SPEEDS``; and
where fewer than the wanted number of those are legal, a fan of ``FAN`` directions, so a
stance is never without a try.
A constrained robot keeps only the angles it can reach.  Every candidate is simulated as
planned (one stroke each) and judged by the rules: only those without a foul stay.  With
``screen`` > 0 (the root) each survivor is also played ``screen`` times with the mover's
noise, and those legal in at least ``MIN_LEGAL`` of them stay, most legal first (where
none is, the ``FALLBACK`` most often legal: a chance of a legal stroke beats a foul); the
share is kept with each row (``Actions.legal``), and ``verified`` measures it longer where
it decides whether the player has a legal stroke at all (``plays_legally``).  The search
values what is left like every other stroke: by what it leaves the opponent.
The noise of the screen is one Philox stream keyed by (seed, ``SCREEN_KEY``) read by
candidate, so a stance's safeties do not depend on what else is in the batch.
"""

from __future__ import annotations

import math

import numpy as np

from physics import CUE, DEFAULT_PARAMS, EIGHT, Params, Table
from planner.game.rules import Foul, judge_batch
from planner.game.skill import noisy_strokes
from planner.game.state import GameState
from planner.robot.reach import admissible, admissible_intervals
from planner.shots.actions import KIND_SAFETY, Actions
from planner.shots.candidates import segment_blocked
from planner.shots.judge import Judge
from planner.simulation import SimulationBackend

THICKNESS = (-0.75, -0.4, 0.0, 0.4, 0.75)  # × 2R: the object ball's centre beside the cue ball's path
SPEEDS = (0.12, 0.22, 0.4)  # N·s, clipped to the player's range
BALLS = 4  # nearest target balls tried per stance
KICK_THICKNESS = (-0.4, 0.0, 0.4)  # × 2R, beside the path to the ball's image
KICK_SPEEDS = (0.22, 0.4, 0.6)  # N·s: a kick's path is longer
FAN = 24  # directions of the fallback fan
FAN_SPEEDS = (0.2, 0.4, 0.6)
MIN_LEGAL = 0.8  # the share of noisy plays a screened safety must keep legal …
FALLBACK = 2  # … or, where none does, the safeties kept (the most often legal)
SCREEN_KEY = 0x5AFE
VERIFY = 8  # more noisy plays of a stance's first safeties before it is judged without a legal stroke …
VERIFY_ROWS = 6  # … for at most this many of them
VERIFY_KEY = 0x5AFF


def _kick_rails(table: Table, R: float) -> list[tuple[int, float]]:
    """The cushion lines the cue ball's centre bounces on: (axis, coordinate)."""
    return [(0, R), (0, table.length - R), (1, R), (1, table.width - R)]


def _direct(cue: np.ndarray, pos: np.ndarray, b: int, R: float, thickness) -> list[float]:
    """Stroke angles that meet ball ``b`` at each contact thickness on a clear path."""
    rel = pos[b] - cue
    d = math.hypot(*rel)
    base = math.atan2(rel[1], rel[0])
    exclude = np.zeros((1, 16), bool)
    exclude[0, [CUE, b]] = True
    out = []
    for t in thickness:
        e = 2 * R * t
        if d <= abs(e):
            continue
        phi = base + math.asin(e / d)
        reach = d * math.cos(phi - base) - math.sqrt(max(4 * R * R - e * e, 0.0))
        end = cue + reach * np.array([math.cos(phi), math.sin(phi)])
        if not segment_blocked(cue[None], end[None], pos, exclude, 2 * R)[0]:
            out.append(phi)
    return out


def _kicks(table: Table, cue: np.ndarray, pos: np.ndarray, b: int, R: float, thickness) -> list[float]:
    """Stroke angles that reach ball ``b`` off one cushion, or off two adjacent ones (a
    corner), every leg clear: the ball mirrored in the cushion lines (ideal reflection; the
    simulation decides), each at ``thickness`` (the image's contact point beside the path)."""
    exclude = np.zeros((1, 16), bool)
    exclude[0, [CUE, b]] = True
    rails = _kick_rails(table, R)
    paths = [(r,) for r in rails] + [(x, y) for x in rails[:2] for y in rails[2:]]
    out = []
    for path in paths:
        image = pos[b].copy()
        for axis, c in path:
            image[axis] = 2 * c - image[axis]
        cross = []  # where the straight line cue → image crosses each cushion line
        for axis, c in path:
            span = image[axis] - cue[axis]
            cross.append((c - cue[axis]) / span if abs(span) > 1e-9 else -1.0)
        if not all(0 < s < 1 for s in cross):
            continue
        order = np.argsort(cross)
        points, mirrored = [cue], []
        for k in order:  # the bounce points on the real table: each unfolded by the cushions before it
            q = cue + cross[k] * (image - cue)
            for axis, c in mirrored:
                q[axis] = 2 * c - q[axis]
            points.append(q)
            mirrored.append(path[k])
        points.append(pos[b])
        if any(segment_blocked(a[None], e[None], pos, exclude, 2 * R)[0] for a, e in zip(points[:-1], points[1:])):
            continue
        rel = image - cue
        d = math.hypot(*rel)
        base = math.atan2(rel[1], rel[0])
        out += [base + math.asin(2 * R * t / d) for t in thickness if d > abs(2 * R * t)]
    return out


def candidates(table: Table, game: GameState, judge: Judge, params: Params = DEFAULT_PARAMS,
               balls: int = BALLS, thickness: tuple[float, ...] = THICKNESS,
               speeds: tuple[float, ...] = SPEEDS, fan: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(strokes (n, 4), ball (n,)) safety candidates of one stance before any simulation:
    the aimed ones, or with ``fan`` the fan (ball −1).  A ball whose direct rows are all
    blocked — or, for a constrained robot, all out of its reach — is kicked at instead
    (``_kicks``, at ``KICK_THICKNESS`` and ``KICK_SPEEDS``)."""
    R = params.radius
    pos = game.balls.positions
    cue = pos[CUE]
    if fan:
        return _rows(table, game, judge, params, _fan(table, game, judge, params), [-1] * FAN, FAN_SPEEDS)
    mask = game.target_mask()
    targets = [b for b in range(1, 16) if (mask >> b) & 1 and not np.isnan(pos[b, 0])]
    if not targets and not np.isnan(pos[EIGHT, 0]):
        targets = [EIGHT]
    targets.sort(key=lambda b: math.hypot(*(pos[b] - cue)))
    targets = targets[:balls]
    direct = [_direct(cue, pos, b, R, thickness) for b in targets]
    strokes, ball = _rows(table, game, judge, params, sum(direct, []),
                          [b for b, a in zip(targets, direct) for _ in a], speeds)
    missing = [b for b in targets if not (ball == b).any()]
    kicks = [_kicks(table, cue, pos, b, R, KICK_THICKNESS) for b in missing]
    more, more_ball = _rows(table, game, judge, params, sum(kicks, []),
                            [b for b, a in zip(missing, kicks) for _ in a], KICK_SPEEDS)
    return np.concatenate([strokes, more]), np.concatenate([ball, more_ball])


def _rows(table: Table, game: GameState, judge: Judge, params: Params, angles: list[float], owner: list[int],
          speeds: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(strokes, ball) of each angle at each of ``speeds`` (clipped to the player's range),
    for a constrained robot only those it can reach."""
    n = len(angles)
    strokes = np.zeros((n * len(speeds), 4))
    strokes[:, 0] = np.repeat(np.asarray(angles, np.float64), len(speeds))
    strokes[:, 1] = judge.skill.clip_impulse(np.tile(np.asarray(speeds), n))
    ball = np.repeat(np.asarray(owner, np.int64), len(speeds))
    if judge.constrained and n:
        ok = admissible(table, game.balls, strokes[:, 0], judge.profile, params)
        strokes, ball = strokes[ok], ball[ok]
    return strokes, ball


def _fan(table: Table, game: GameState, judge: Judge, params: Params) -> np.ndarray:
    """``FAN`` directions spread over the whole circle, or for a constrained robot over the
    angles it can reach (an empty reach: the whole circle, which ``admissible`` then drops)."""
    if judge.constrained:
        sectors = admissible_intervals(table, game.balls, judge.profile, params)
        if len(sectors):
            widths = sectors[:, 1] - sectors[:, 0]
            edges = np.concatenate([[0.0], np.cumsum(widths)])
            u = (np.arange(FAN) + 0.5) / FAN * edges[-1]
            k = np.clip(np.searchsorted(edges, u, side="right") - 1, 0, len(sectors) - 1)
            return sectors[k, 0] + (u - edges[k])
    return np.linspace(-math.pi, math.pi, FAN, endpoint=False)


def legal_safeties_many(table: Table, games: list[GameState], judge: Judge, limit: int, backend: SimulationBackend,
                        params: Params = DEFAULT_PARAMS, screen: int = 0, seed: int = 0,
                        **shape) -> list[Actions]:
    """Up to ``limit`` legal safeties of each stance of ``games`` (the module docstring):
    every stance's candidates simulated together as planned, then with ``screen`` > 0
    the survivors played ``screen`` times each with the mover's noise."""
    if limit <= 0 or not games:
        return [Actions.empty() for _ in games]
    found = [candidates(table, g, judge, params, **shape) for g in games]
    out = _planned_legal(table, games, found, backend, params)
    simulated = [len(s) for s, _ in found]
    short = [i for i, (s, _) in enumerate(out) if len(s) < limit]
    if short:
        fans = [candidates(table, games[i], judge, params, fan=True) for i in short]
        for i, f, (s, b) in zip(short, fans, _planned_legal(table, [games[i] for i in short], fans, backend, params)):
            out[i] = (np.concatenate([out[i][0], s]), np.concatenate([out[i][1], b]))
            simulated[i] += len(f[0])
    if screen <= 0:
        return [_actions(s[_spread(b)[:limit]], n) for (s, b), n in zip(out, simulated)]
    screened = _screened(table, games, out, judge, backend, params, screen, seed)
    return [_actions(s[k], n + screen * len(s0), share[k])
            for (s, b, share), (s0, _), n in zip(screened, out, simulated) for k in [_spread(b)[:limit]]]


def _planned_legal(table, games, found, backend, params) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each stance's candidates (strokes, ball) that are legal when played as planned."""
    starts = np.stack([g.balls.positions for g in games])
    index = np.concatenate([np.full(len(s), i, np.int64) for i, (s, _) in enumerate(found)])
    strokes = np.concatenate([s for s, _ in found])
    legal = _legal(games, index, backend.run(table, params, starts, index, strokes)) if len(strokes) else []
    out, lo = [], 0
    for s, b in found:
        ok = np.flatnonzero(legal[lo:lo + len(s)]) if len(s) else np.zeros(0, np.int64)
        lo += len(s)
        out.append((s[ok], b[ok]))
    return out


def _spread(ball: np.ndarray) -> np.ndarray:
    """Row order taking each ball's first row, then each ball's second, … (stable)."""
    rank = np.zeros(len(ball), np.int64)
    for b in np.unique(ball):
        mine = np.flatnonzero(ball == b)
        rank[mine] = np.arange(len(mine))
    return np.lexsort((np.arange(len(ball)), rank))


def fallback_safeties(table: Table, games: list[GameState], judge: Judge, params: Params = DEFAULT_PARAMS,
                      count: int = FALLBACK) -> Actions:
    """The first ``count`` strokes of each stance's fan (stance = its index), unjudged: what
    a player plays when nothing is legal, so a player who can reach a stroke is never
    without one (a foul either way; a chance under noise)."""
    parts = []
    for i, game in enumerate(games):
        strokes, _ = candidates(table, game, judge, params, fan=True)
        parts.append(_actions(strokes[:count], 0).with_stance(i))
    return Actions.concat(parts)


def _legal(games: list[GameState], index: np.ndarray, batch) -> np.ndarray:
    """(n,) whether each row of the batch (played from games[index]) is free of fouls."""
    legal = np.zeros(len(index), bool)
    for i, game in enumerate(games):
        rows = np.flatnonzero(index == i)
        if len(rows):
            legal[rows] = judge_batch(game, batch.take(rows)).foul == Foul.NONE
    return legal


def _screened(table, games, found, judge: Judge, backend, params, screen: int, seed: int):
    """Each stance's survivors played ``screen`` times with noise; those legal in at least
    ``MIN_LEGAL`` of the plays (else the ``FALLBACK`` best), most legal first (ties in
    candidate order): (strokes, ball, legal share) per stance."""
    starts = np.stack([g.balls.positions for g in games])
    index, planned = [], []
    for i, (s, _) in enumerate(found):
        index.append(np.full(len(s) * screen, i, np.int64))
        planned.append(np.repeat(s, screen, axis=0))
    index_a = np.concatenate(index)
    if not len(index_a):
        return [(s, b, np.zeros(0)) for s, b in found]
    normals = _screen_noise(seed, max(len(s) for s, _ in found) * screen)
    executed = np.concatenate([noisy_strokes(p, judge.skill, normals[:len(p)]) for p in planned if len(p)])
    legal = _legal(games, index_a, backend.run(table, params, starts, index_a, executed))
    out, lo = [], 0
    for s, b in found:
        share = legal[lo:lo + len(s) * screen].reshape(len(s), screen).mean(axis=1) if len(s) else np.zeros(0)
        lo += len(s) * screen
        order = np.argsort(-share, kind="stable")
        sure = order[share[order] >= MIN_LEGAL]
        order = sure if len(sure) else order[:FALLBACK]
        out.append((s[order], b[order], share[order]))
    return out


def _screen_noise(seed: int, rows: int, key: int = SCREEN_KEY) -> np.ndarray:
    ss = np.random.SeedSequence(seed, spawn_key=(key,))
    return np.random.Generator(np.random.Philox(ss)).standard_normal((rows, 4))


def verified(table: Table, stances: list[GameState], actions: Actions, judge: Judge, backend: SimulationBackend,
             params: Params = DEFAULT_PARAMS, screen: int = 2, seed: int = 0, plays: int = VERIFY,
             rows: int = VERIFY_ROWS) -> Actions:
    """``actions`` with the legal shares of their first ``rows`` screened safeties measured
    again over ``plays`` more noisy plays each (pooled with the ``screen`` plays that made
    the share; one Philox stream keyed by (seed, ``VERIFY_KEY``) read by row), and, where
    any row is then legal in ``MIN_LEGAL`` of its plays, the verified rows below it dropped:
    two plays cannot tell a stroke legal one time in three from one always legal, and
    whether the player has a legal stroke at all (``plays_legally``) decides whether the
    robot may move the cue ball."""
    share = actions.legal_shares()
    check = np.flatnonzero((actions.kind == KIND_SAFETY) & ~np.isnan(share))[:rows]
    if not len(check) or plays <= 0:
        return actions
    normals = _screen_noise(seed, len(check) * plays, VERIFY_KEY)
    planned = np.repeat(actions.strokes[check], plays, axis=0)
    index = np.repeat(actions.stance[check], plays)
    starts = np.stack([g.balls.positions for g in stances])
    legal = _legal(stances, index, backend.run(table, params, starts, index, noisy_strokes(planned, judge.skill, normals)))
    share = share.copy()
    share[check] = (share[check] * screen + legal.reshape(len(check), plays).sum(axis=1)) / (screen + plays)
    out = Actions(actions.strokes, actions.ball, actions.pocket, actions.prob, actions.kind, actions.stance,
                  actions.simulations + len(planned), actions.half_width, share)
    weak = check[share[check] < MIN_LEGAL]
    if len(weak) and (share[check] >= MIN_LEGAL).any():
        out = out.take(np.setdiff1d(np.arange(len(out)), weak))
    return out


def _actions(strokes: np.ndarray, simulations: int, legal: np.ndarray | None = None) -> Actions:
    n = len(strokes)
    return Actions(strokes, np.full(n, -1, np.int64), np.full(n, -1, np.int64), np.zeros(n),
                   np.full(n, KIND_SAFETY, np.int8), np.zeros(n, np.int64), simulations, legal=legal)


def plays_legally(actions: Actions) -> bool:
    """Whether ``actions`` hold a stroke the player can play legally: a pot (whose miss is
    legal when it meets its ball), or a safety legal as planned that no screen found
    fouling in more than 1 − ``MIN_LEGAL`` of its noisy plays (no actions: False)."""
    if (actions.kind != KIND_SAFETY).any():
        return True
    share = actions.legal_shares()
    return bool((np.isnan(share) | (share >= MIN_LEGAL)).any())

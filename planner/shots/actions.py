"""The strokes a player considers at a decision node (SPEC §8 pruning).

Pots: direct shots at the player's own balls (``shots.candidate_shots``), aimed at the
centre of the AAD with throw compensated (``aad.geometric_aad`` with the stroke's impulse;
the simulated AAD ``aad.simulated_aad`` at the root when asked), ranked by the player's
pocket probability and cut to the best ``limit``.  Safeties: full-ball hits on own balls
whose path is clear — legal contact, no intended pot — so a player is never without a move.
Ball in hand: a few cue-ball spots straight behind an own ball, in line with a pocket.

Who judges a pot's chance (``Judge``): the robot by Ps (11) with its σθ, over the angles
it can reach when constrained; the human by Ph = fp(κh) (16) — or, in the ``rational``
opponent mode, by Ps (11) with the human's σθ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, Table, TableState
from planner.robot.reach import (
    admissible,
    admissible_intervals,
    reach_measure,
)
from planner.shots.candidates import (
    MAX_CUT_DEFAULT,
    candidate_shots,
    pocket_outward,
    segment_blocked,
)
from planner.shots.geometric_aad import default_impulse, geometric_aad
from planner.shots.grid import GridGeometry, best_shot, best_shot_hand
from planner.shots.judge import Judge, JudgeKind
from planner.shots.probability import pocket_probability, pocket_probability_within_rows
from planner.shots.simulated_aad import simulated_aad

KIND_POT, KIND_SAFETY = 0, 1
SAFETY_IMPULSES = (0.25, 0.45)  # N·s, clipped to the player's range
SAFETY_FANS = 16  # directions tried when no own ball can be hit straight
PLACEMENT_BACKOFF = (0.15, 0.35)  # m behind the object ball, beyond the ghost ball


@dataclass(frozen=True, eq=False)
class Actions:
    """Candidate strokes at one node, one row each (n rows).

    strokes (n, 4) planned [angle, impulse, side, top]; ball, pocket (n,) the intended pot
    (−1 for safeties); prob (n,) the player's pot probability as judged; kind (n,) int8;
    stance (n,) which cue-ball placement the row is played from (0 without ball in hand);
    half_width (n,) half the AAD a pot is aimed in, rad (NaN for safeties; None: all NaN).
    """

    strokes: np.ndarray
    ball: np.ndarray
    pocket: np.ndarray
    prob: np.ndarray
    kind: np.ndarray
    stance: np.ndarray
    simulations: int = 0  # strokes simulated to find them (the simulated AAD)
    half_width: np.ndarray | None = None

    def half_widths(self) -> np.ndarray:
        return np.full(len(self), np.nan) if self.half_width is None else self.half_width

    def __len__(self) -> int:
        return int(self.strokes.shape[0])

    @classmethod
    def empty(cls) -> Actions:
        return cls(np.zeros((0, 4)), *(np.zeros(0, np.int64) for _ in range(2)), np.zeros(0),
                   np.zeros(0, np.int8), np.zeros(0, np.int64))

    @classmethod
    def concat(cls, parts: list[Actions]) -> Actions:
        if not parts:
            return cls.empty()
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("strokes", "ball", "pocket", "prob", "kind", "stance")),
                   simulations=sum(p.simulations for p in parts),
                   half_width=np.concatenate([p.half_widths() for p in parts]))

    def with_stance(self, stance: int) -> Actions:
        return Actions(self.strokes, self.ball, self.pocket, self.prob, self.kind,
                       np.full(len(self), stance, np.int64), self.simulations, self.half_width)


def _targets(mask: int) -> list[int]:
    return [b for b in range(1, 16) if (mask >> b) & 1]


def pot_actions(
    table: Table,
    state: TableState,
    target_mask: int,
    judge: Judge,
    limit: int,
    intensities: tuple[float, ...] = (1.0,),
    params: Params = DEFAULT_PARAMS,
    simulated: bool = False,
    max_cut: float = MAX_CUT_DEFAULT,
    threads: int = 1,
) -> Actions:
    """The ``limit`` most probable direct pots of ``state`` (cue ball on the table), each at
    ``intensities`` × the default impulse (clipped to the player's range)."""
    targets = [b for b in _targets(target_mask) if state.has(b)]
    if not targets or limit <= 0:
        return Actions.empty()
    cands = candidate_shots(table, state, targets, params, max_cut=max_cut)
    imp = default_impulse(cands, params, judge.skill)
    lo, hi, aim = geometric_aad(table, cands, params, imp)
    mouth = table.geometry(params.radius).mouths[cands.pocket, :2]
    table_side = np.einsum("ij,ij->i", cands.object_xy - mouth, pocket_outward(table, params.radius)[cands.pocket]) < 0
    ok = table_side & cands.ghost_legal & ~np.isnan(aim) & ~cands.cue_blocked & ~cands.object_blocked
    ok &= cands.cut_angle < max_cut
    rows = np.flatnonzero(ok)
    if len(rows) == 0:
        return Actions.empty()
    simulations = 0
    if simulated:
        res = simulated_aad(table, state, cands, params, impulse=imp, rows=rows, threads=threads)
        found = ~res.empty[rows]
        rows = rows[found]
        lo, hi, aim = res.theta_l, res.theta_u, res.theta_m
        simulations = res.n_simulations
    prob = _judge_rows(table, state, cands, rows, lo, hi, aim, judge, params)
    keep = prob > 0
    rows, prob = rows[keep], prob[keep]
    order = np.argsort(-prob, kind="stable")[:limit]
    rows, prob = rows[order], prob[order]
    n, m = len(rows), len(intensities)
    strokes = np.zeros((n * m, 4))
    strokes[:, 0] = np.repeat(aim[rows], m)
    strokes[:, 1] = judge.skill.clip_impulse(np.repeat(imp[rows], m) * np.tile(np.asarray(intensities), n))
    return Actions(
        strokes=strokes,
        ball=np.repeat(cands.ball[rows], m),
        pocket=np.repeat(cands.pocket[rows], m),
        prob=np.repeat(prob, m),
        kind=np.full(n * m, KIND_POT, np.int8),
        stance=np.zeros(n * m, np.int64),
        simulations=simulations,
        half_width=np.repeat(0.5 * (hi[rows] - lo[rows]), m),
    )


def _judge_rows(table, state, cands, rows, lo, hi, aim, judge: Judge, params: Params) -> np.ndarray:
    if judge.kind == JudgeKind.HUMAN:
        return judge.model.pocket_probability(cands.d1[rows], cands.d2[rows], cands.cut_angle[rows])
    sigma = judge.skill.sigma_theta
    if not judge.constrained:
        return pocket_probability(lo[rows], hi[rows], aim[rows], sigma)
    adm = admissible_intervals(table, state, judge.profile, params)
    return pocket_probability_within_rows(lo[rows], hi[rows], aim[rows], sigma, adm)


def safety_actions(
    table: Table, state: TableState, target_mask: int, judge: Judge, limit: int, params: Params = DEFAULT_PARAMS
) -> Actions:
    """Up to ``limit`` × len(SAFETY_IMPULSES) legal-contact strokes: full-ball hits on the
    nearest own balls with a clear path (any direction fan when there is none); for a
    constrained robot only angles it can reach."""
    if limit <= 0:
        return Actions.empty()
    R = params.radius
    pos = state.positions
    cue = pos[CUE]
    angles = []
    balls = []
    own = np.array([b for b in _targets(target_mask) if state.has(b)], np.int64)
    if len(own):
        own = own[np.argsort(np.hypot(*(pos[own] - cue).T), kind="stable")]
        ids = np.arange(16)
        exclude = (ids[None, :] == own[:, None]) | (ids[None, :] == CUE)
        blocked = segment_blocked(np.broadcast_to(cue, (len(own), 2)), pos[own], pos, exclude, 2 * R)
        own = own[~blocked]
    angles = [math.atan2(pos[b, 1] - cue[1], pos[b, 0] - cue[0]) for b in own]
    balls = list(own)
    if not angles:
        angles = list(np.linspace(-math.pi, math.pi, SAFETY_FANS, endpoint=False))
        balls = [-1] * len(angles)
    angles = np.array(angles)
    balls = np.array(balls, np.int64)
    if judge.constrained:
        reach = admissible(table, state, angles, judge.profile, params)
        angles, balls = angles[reach], balls[reach]
        if len(angles) == 0:  # the middle of each reachable sector
            sectors = admissible_intervals(table, state, judge.profile, params)
            angles = 0.5 * (sectors[:, 0] + sectors[:, 1])
            balls = np.full(len(angles), -1, np.int64)
    angles, balls = angles[:limit], balls[:limit]
    m = len(SAFETY_IMPULSES)
    n = len(angles)
    strokes = np.zeros((n * m, 4))
    strokes[:, 0] = np.repeat(angles, m)
    strokes[:, 1] = judge.skill.clip_impulse(np.tile(np.array(SAFETY_IMPULSES), n))
    return Actions(strokes, np.full(n * m, -1, np.int64), np.full(n * m, -1, np.int64), np.zeros(n * m),
                   np.full(n * m, KIND_SAFETY, np.int8), np.zeros(n * m, np.int64))


def placement_spots(
    table: Table,
    positions: np.ndarray,
    target_masks: np.ndarray,
    params: Params = DEFAULT_PARAMS,
    backoffs: tuple[float, ...] = PLACEMENT_BACKOFF,
    nearest_pocket: bool = False,
    cushion_gap: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Ball-in-hand spots for K positions (K, 16, 2): for each target ball and each pocket
    (only the nearest with ``nearest_pocket``), the cue ball straight behind the ball at
    each of ``backoffs`` beyond the ghost ball, and with ``cushion_gap`` also that far short
    of the cushion behind (where a robot of limited reach can stand).

    Returns (owner (M,) index of the position, spots (M, 2)) for the spots that lie on the
    cloth (R from the cushion noses, outside the pocket mouths' reach) and overlap no ball.
    """
    R = params.radius
    geo = table.geometry(R)
    mouths = geo.mouths[:, :2]
    balls = np.arange(16)
    is_target = ((target_masks[:, None] >> balls[None, :]) & 1).astype(bool) & ~np.isnan(positions[:, :, 0])
    k_idx, b_idx = np.nonzero(is_target)
    obj = positions[k_idx, b_idx]  # (T, 2)
    u = mouths[None, :, :] - obj[:, None, :]  # (T, 6, 2)
    dist = np.hypot(u[..., 0], u[..., 1])
    u /= dist[..., None]
    pockets = np.arange(6)[None, :].repeat(len(obj), axis=0)
    if nearest_pocket:
        pockets = dist.argmin(axis=1)[:, None]
    u = np.take_along_axis(u, pockets[..., None], axis=1)  # (T, P, 2)
    owner = [np.repeat(k_idx, u.shape[1]) for _ in backoffs]
    spots = [(obj[:, None, :] - (2 * R + back) * u).reshape(-1, 2) for back in backoffs]
    if cushion_gap is not None:  # on the same line, cushion_gap short of the cushion behind
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(u[..., 0] > 0, obj[:, None, 0] / u[..., 0],
                          np.where(u[..., 0] < 0, (obj[:, None, 0] - table.length) / u[..., 0], np.inf))
            ty = np.where(u[..., 1] > 0, obj[:, None, 1] / u[..., 1],
                          np.where(u[..., 1] < 0, (obj[:, None, 1] - table.width) / u[..., 1], np.inf))
        back = np.maximum(np.minimum(tx, ty) - cushion_gap, 2 * R + PLACEMENT_BACKOFF[0])
        owner.append(np.repeat(k_idx, u.shape[1]))
        spots.append((obj[:, None, :] - back[..., None] * u).reshape(-1, 2))
    owner = np.concatenate(owner)
    spots = np.concatenate(spots)
    margin = R + 1e-4
    inside = (spots[:, 0] > margin) & (spots[:, 0] < table.length - margin)
    inside &= (spots[:, 1] > margin) & (spots[:, 1] < table.width - margin)
    near_mouth = np.hypot(spots[:, None, 0] - mouths[None, :, 0], spots[:, None, 1] - mouths[None, :, 1]).min(axis=1)
    inside &= near_mouth > 3 * R
    others = positions[owner]  # (M, 16, 2)
    gap = np.hypot(others[:, 1:, 0] - spots[:, None, 0], others[:, 1:, 1] - spots[:, None, 1])
    free = np.all(np.nan_to_num(gap, nan=np.inf) > 2 * R + 1e-6, axis=1)
    keep = inside & free
    return owner[keep], spots[keep]


def best_probability(
    judge: Judge, geom: GridGeometry, positions: np.ndarray, masks: np.ndarray, threads: int = 1
) -> np.ndarray:
    """(K,) the best pot probability of K positions for the given target masks, as the
    judge sees it (the leaf value (24)/(25) before its reward); reach checked for a
    constrained robot; ``threads`` numba threads (the same numbers)."""
    if len(positions) == 0:
        return np.zeros(0)
    reach = np.full(len(positions), judge.constrained)
    return best_shot(geom, positions, masks, reach, judge.kernel_code(), threads)


def best_probability_hand(
    judge: Judge, geom: GridGeometry, positions: np.ndarray, masks: np.ndarray, owner: np.ndarray, spots: np.ndarray,
    threads: int = 1,
) -> np.ndarray:
    """(M,) ``best_probability`` of positions[owner[t]] with the cue ball at spots[t] (the
    ``placement_spots`` trials of ball-in-hand states; owner sorted), each state's shots
    prepared once for all its trials: the same numbers."""
    if len(owner) == 0:
        return np.zeros(0)
    reach = np.full(len(positions), judge.constrained)
    return best_shot_hand(geom, positions, masks, reach, judge.kernel_code(), owner, spots, threads)


def best_placements(
    table: Table, state: TableState, target_mask: int, judge: Judge, geom: GridGeometry, limit: int,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """(≤ limit, 2) the ball-in-hand spots with the best pot probability, best first."""
    pos = state.positions.copy()
    gap = 0.5 * (judge.profile.l_min + judge.profile.l_max) if judge.constrained else None
    _, spots = placement_spots(table, pos[None], np.array([target_mask], np.int64), params, cushion_gap=gap)
    if len(spots) == 0:
        return spots
    value = best_probability_hand(judge, geom, pos[None], np.array([target_mask], np.int64),
                                  np.zeros(len(spots), np.int64), spots)
    order = np.argsort(-value, kind="stable")
    return spots[order[:limit]]


def reach_of(table: Table, state: TableState, judge: Judge, params: Params = DEFAULT_PARAMS) -> float:
    """θr of the cue ball for this judge: 2π for anyone but a constrained robot."""
    if not judge.constrained:
        return 2 * math.pi
    return reach_measure(admissible_intervals(table, state, judge.profile, params))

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

import itertools
import math
from dataclasses import dataclass

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, Table, TableState
from planner.robot.reach import (
    admissible,
    admissible_intervals,
    reach_measure,
)
from planner.shots.banks import bank_shots
from planner.shots.candidates import (
    MAX_CUT_DEFAULT,
    candidate_shots,
    candidate_shots_many,
    combination_shots,
    pocket_outward,
    segment_blocked,
)
from planner.shots.difficulty import human_difficulty
from planner.shots.features import shot_features
from planner.shots.geometric_aad import default_impulse, geometric_aad
from planner.shots.grid import GridGeometry, best_shot, best_shot_hand, shot_grid
from planner.shots.judge import Judge, JudgeKind
from planner.shots.probability import pocket_probability, pocket_probability_within_rows
from planner.shots.simulated_aad import simulated_aad

KIND_POT, KIND_SAFETY = 0, 1
SAFETY_IMPULSES = (0.25, 0.45)  # N·s, clipped to the player's range
SAFETY_FANS = 16  # directions tried when no own ball can be hit straight
INDIRECT = 6  # combinations, and banks, searched at most per state (the best by the geometric AAD)
PLACEMENT_BACKOFF = (0.15, 0.35)  # m behind the object ball, beyond the ghost ball


@dataclass(frozen=True, eq=False)
class Actions:
    """Candidate strokes at one node, one row each (n rows).

    strokes (n, 4) planned [angle, impulse, side, top]; ball, pocket (n,) the intended pot
    (−1 for safeties); prob (n,) the player's pot probability as judged; kind (n,) int8;
    stance (n,) which cue-ball placement the row is played from (0 without ball in hand);
    half_width (n,) half the AAD a pot is aimed in, rad (NaN for safeties; None: all NaN);
    legal (n,) the share of a safety's noisy plays that were legal where a screen measured it
    (``planner.shots.safeties``; NaN where none did; None: all NaN).
    """

    strokes: np.ndarray
    ball: np.ndarray
    pocket: np.ndarray
    prob: np.ndarray
    kind: np.ndarray
    stance: np.ndarray
    simulations: int = 0  # strokes simulated to find them (the simulated AAD)
    half_width: np.ndarray | None = None
    legal: np.ndarray | None = None

    def half_widths(self) -> np.ndarray:
        return np.full(len(self), np.nan) if self.half_width is None else self.half_width

    def legal_shares(self) -> np.ndarray:
        return np.full(len(self), np.nan) if self.legal is None else self.legal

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
                   half_width=np.concatenate([p.half_widths() for p in parts]),
                   legal=None if all(p.legal is None for p in parts) else np.concatenate([p.legal_shares() for p in parts]))

    def take(self, rows: np.ndarray) -> Actions:
        """The given rows, in that order."""
        return Actions(self.strokes[rows], self.ball[rows], self.pocket[rows], self.prob[rows], self.kind[rows],
                       self.stance[rows], self.simulations, self.half_widths()[rows],
                       None if self.legal is None else self.legal[rows])

    def with_stance(self, stance: int) -> Actions:
        return Actions(self.strokes, self.ball, self.pocket, self.prob, self.kind,
                       np.full(len(self), stance, np.int64), self.simulations, self.half_width, self.legal)


def with_spins(acts: Actions, spins: tuple[float, ...], every: int = 1) -> Actions:
    """``acts`` followed by a copy of every ``every``-th row from ``every // 2`` (the middle
    intensity of each pot) for each top offset of ``spins`` (draw < 0 < follow, units of R;
    the aim and the judged chance of the centre-ball stroke)."""
    if not spins or not len(acts):
        return acts
    rows = np.arange(every // 2, len(acts), every)
    base = acts.take(rows)
    parts = [acts]
    for top in spins:
        strokes = base.strokes.copy()
        strokes[:, 3] = top
        parts.append(Actions(strokes, base.ball, base.pocket, base.prob, base.kind, base.stance,
                             half_width=base.half_width))
    return Actions.concat(parts)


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
    indirect_below: float | None = None,
) -> Actions:
    """The ``limit`` most probable direct pots of ``state`` (cue ball on the table), each at
    ``intensities`` × the default impulse (clipped to the player's range); with
    ``simulated`` aimed in the simulated AAD (``simulated_aad``) instead of the geometric,
    and with ``indirect_below`` also two-ball combinations (the first ball an own one, the
    second pocketed) and one-rail banks — the ``INDIRECT`` best of each by the geometric
    AAD — where no direct pot reaches that chance, ranked with them."""
    if not simulated:
        return pot_actions_many(table, [state], np.array([target_mask]), judge, limit, intensities, params,
                                max_cut)[0]
    targets = [b for b in _targets(target_mask) if state.has(b)]
    if not targets or limit <= 0:
        return Actions.empty()
    acts = _simulated_pots(table, state, candidate_shots(table, state, targets, params, max_cut=max_cut), judge,
                           limit, intensities, params, max_cut, threads)
    if indirect_below is None or (len(acts) and acts.prob.max() >= indirect_below):
        return acts
    found = [acts]
    for shots in (combination_shots, bank_shots):
        cands = shots(table, state, targets, params, max_cut=max_cut)
        if len(cands):
            found.append(_simulated_pots(table, state, cands, judge, INDIRECT, intensities, params, max_cut, threads,
                                         preselect=True))
    both = Actions.concat(found)
    m = len(intensities)  # every pot comes as m consecutive rows
    order = np.argsort(-both.prob[::m], kind="stable")[:limit]
    return both.take((order[:, None] * m + np.arange(m)).ravel())


def _simulated_pots(table: Table, state: TableState, cands, judge: Judge, limit: int, intensities, params: Params,
                    max_cut: float, threads: int, preselect: bool = False) -> Actions:
    """``pot_actions`` of ``cands`` aimed in the simulated AAD; with ``preselect`` only the
    ``limit`` best by the geometric AAD are searched (each costs a search)."""
    imp = default_impulse(cands, params, judge.skill)
    rows, lo, hi, aim = _plannable(table, cands, imp, max_cut, params)
    owner = np.zeros(len(cands), np.int64)
    if preselect and len(rows):
        geometric = _judge_rows(table, [state], owner, cands, rows, lo, hi, aim, imp, judge, params)
        best = np.argsort(-geometric, kind="stable")[:limit]
        rows = np.sort(rows[best[geometric[best] > 0]])
    if len(rows) == 0:
        return Actions.empty()
    res = simulated_aad(table, state, cands, params, impulse=imp, rows=rows, threads=threads)
    rows = rows[~res.empty[rows]]
    return _ranked(table, [state], owner, cands, rows, res.theta_l, res.theta_u, res.theta_m, imp, judge, limit,
                   intensities, params, res.n_simulations)[0]


def pot_actions_many(
    table: Table,
    states: list[TableState],
    target_masks: np.ndarray,
    judge: Judge,
    limit: int,
    intensities: tuple[float, ...] = (1.0,),
    params: Params = DEFAULT_PARAMS,
    max_cut: float = MAX_CUT_DEFAULT,
) -> list[Actions]:
    """``pot_actions`` (geometric AAD) of many states at once — a search level's nodes —
    one Actions per state, the same numbers as each state's own call, in one vectorised
    pass over all their candidates."""
    if limit <= 0 or not states:
        return [Actions.empty() for _ in states]
    positions = np.stack([st.positions for st in states])
    owner, cands = candidate_shots_many(table, positions, target_masks, params, max_cut=max_cut)
    imp = default_impulse(cands, params, judge.skill)
    rows, lo, hi, aim = _plannable(table, cands, imp, max_cut, params)
    return _ranked(table, states, owner, cands, rows, lo, hi, aim, imp, judge, limit, intensities, params, 0)


def _plannable(table: Table, cands, imp: np.ndarray, max_cut: float, params: Params):
    """The candidates worth judging — the object ball on the table side of the mouth, a
    legal ghost ball, neither path blocked, a cut thinner than ``max_cut``, and an aim —
    and the geometric AAD with throw (θl, θu, θaim, each (n,), NaN elsewhere), computed for
    the rows that pass the other tests only (row by row: the same numbers)."""
    mouth = table.geometry(params.radius).mouths[cands.pocket, :2]
    table_side = np.einsum("ij,ij->i", cands.object_xy - mouth, pocket_outward(table, params.radius)[cands.pocket]) < 0
    ok = table_side & cands.ghost_legal & ~cands.cue_blocked & ~cands.object_blocked & (cands.cut_angle < max_cut)
    rows = np.flatnonzero(ok)
    lo, hi, aim = (np.full(len(cands), np.nan) for _ in range(3))
    lo[rows], hi[rows], aim[rows] = geometric_aad(table, cands.take(rows), params, imp[rows])
    return rows[~np.isnan(aim[rows])], lo, hi, aim


def _ranked(table, states, owner, cands, rows, lo, hi, aim, imp, judge: Judge, limit: int, intensities,
            params: Params, simulations: int) -> list[Actions]:
    """Each state's Actions: its candidates ``rows`` judged, those with a chance kept, best
    first (a human's ties, at fp's cap of 1, the larger κh first; other ties in row
    order), cut to ``limit``, each at every intensity."""
    prob = _judge_rows(table, states, owner, cands, rows, lo, hi, aim, imp, judge, params)
    keep = prob > 0
    rows, prob = rows[keep], prob[keep]
    order = np.lexsort((-_ease(cands, rows, judge), -prob, owner[rows]))  # by state, then best first; stable
    rows, prob = rows[order], prob[order]
    own = owner[rows]
    first = np.searchsorted(own, np.arange(len(states)))
    best = np.arange(len(rows)) - first[own] < limit
    rows, prob, own = rows[best], prob[best], own[best]
    n, m = len(rows), len(intensities)
    strokes = np.zeros((n * m, 4))
    strokes[:, 0] = np.repeat(aim[rows], m)
    strokes[:, 1] = judge.skill.clip_impulse(np.repeat(imp[rows], m) * np.tile(np.asarray(intensities), n))
    ball, pocket = np.repeat(cands.ball[rows], m), np.repeat(cands.pocket[rows], m)
    prob, half = np.repeat(prob, m), np.repeat(0.5 * (hi[rows] - lo[rows]), m)
    kind, stance = np.full(n * m, KIND_POT, np.int8), np.zeros(n * m, np.int64)
    cut = np.searchsorted(own, np.arange(len(states) + 1)) * m
    return [Actions(strokes[a:b], ball[a:b], pocket[a:b], prob[a:b], kind[a:b], stance[a:b],
                    simulations=simulations, half_width=half[a:b]) for a, b in itertools.pairwise(cut)]


def _ease(cands, rows, judge: Judge) -> np.ndarray:
    """How easy a human perceives each pot, κh (15): fp caps Ph at its ceiling for every κh
    past its saturation, and among those the human takes the one that looks easiest (SPEC §7:
    with γh = 0, the largest κh).  Zeros for the robot (Ps has no cap to tie at)."""
    if judge.kind != JudgeKind.HUMAN:
        return np.zeros(len(rows))
    return human_difficulty(cands.d1[rows], cands.d2[rows], cands.cut_angle[rows], judge.model.coeffs)


def _judge_rows(table, states, owner, cands, rows, lo, hi, aim, imp, judge: Judge, params: Params) -> np.ndarray:
    if judge.kind == JudgeKind.HUMAN:
        ph = judge.model.pocket_probability(cands.d1[rows], cands.d2[rows], cands.cut_angle[rows])
        if not judge.model.weaknesses:
            return ph
        return judge.model.weighed(ph, shot_features(table, cands, rows, aim[rows], imp[rows], params))
    sigma = judge.skill.sigma_theta
    if not judge.constrained:
        return pocket_probability(lo[rows], hi[rows], aim[rows], sigma)
    out = np.zeros(len(rows))
    own = owner[rows]
    for s in np.unique(own).tolist():  # the robot's reach is one interval set per state
        mine = np.flatnonzero(own == s)
        adm = admissible_intervals(table, states[s], judge.profile, params)
        r = rows[mine]
        out[mine] = pocket_probability_within_rows(lo[r], hi[r], aim[r], sigma, adm)
    return out


def safety_actions(
    table: Table, state: TableState, target_mask: int, judge: Judge, limit: int, params: Params = DEFAULT_PARAMS
) -> Actions:
    """Up to ``limit`` × len(SAFETY_IMPULSES) legal-contact strokes: full-ball hits on the
    nearest own balls with a clear path (any direction fan when there is none); for a
    constrained robot only angles it can reach."""
    return safety_actions_many(table, [state], np.array([target_mask]), judge, limit, params)[0]


def safety_actions_many(
    table: Table, states: list[TableState], target_masks: np.ndarray, judge: Judge, limit: int,
    params: Params = DEFAULT_PARAMS,
) -> list[Actions]:
    """``safety_actions`` of many states at once, one Actions each (the same numbers): the
    clear paths of all their own balls are found in one vectorised pass."""
    if limit <= 0 or not states:
        return [Actions.empty() for _ in states]
    R = params.radius
    pos = np.stack([st.positions for st in states])
    ids = np.arange(16)
    masks = np.asarray(target_masks, dtype=np.int64)
    own = ((masks[:, None] >> ids[None, :]) & 1).astype(bool) & ~np.isnan(pos[:, :, 0]) & (ids != CUE)
    owner, ball = np.nonzero(own)
    cue, obj = pos[owner, CUE], pos[owner, ball]
    order = np.lexsort((np.hypot(*(obj - cue).T), owner))  # each state's nearest first
    owner, ball, cue, obj = owner[order], ball[order], cue[order], obj[order]
    exclude = (ids[None, :] == ball[:, None]) | (ids[None, :] == CUE)
    clear = ~segment_blocked(cue, obj, pos[owner], exclude, 2 * R)
    owner, ball = owner[clear], ball[clear]
    rel = (obj[clear] - cue[clear]).tolist()
    angle = np.array([math.atan2(dy, dx) for dx, dy in rel])  # (libm's atan2, as ever)
    cut = np.searchsorted(owner, np.arange(len(states) + 1))
    return [_safeties(table, st, angle[a:b], ball[a:b], judge, limit, params)
            for st, a, b in zip(states, cut[:-1], cut[1:])]


def _safeties(table: Table, state: TableState, angles: np.ndarray, balls: np.ndarray, judge: Judge, limit: int,
              params: Params) -> Actions:
    """One state's safeties from the angles of its clear full-ball hits (nearest first)."""
    if not len(angles):
        angles = np.linspace(-math.pi, math.pi, SAFETY_FANS, endpoint=False)
        balls = np.full(len(angles), -1, np.int64)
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


def leaf_probability(
    judge: Judge, geom: GridGeometry, table: Table, positions: np.ndarray, masks: np.ndarray, threads: int = 1
) -> np.ndarray:
    """``best_probability`` as the judge's model weighs it: a human model's weaknesses of
    the cue ball's position per state (the best shot × ``stance_factor``: the same maximum),
    its weaknesses of the stroke per shot over each state's whole grid (``per_shot``)."""
    model = judge.model if judge.kind == JudgeKind.HUMAN else None
    if model is None or not model.weaknesses:
        return best_probability(judge, geom, positions, masks, threads)
    if not model.per_shot:
        best = best_probability(judge, geom, positions, masks, threads)
        return np.minimum(best * model.stance_factor(table, positions[:, CUE]), 1.0)
    if len(positions) == 0:
        return np.zeros(0)
    grid = shot_grid(geom, positions, masks, np.zeros(len(positions), bool))
    return model.grid_probability(grid, table, positions).max(axis=(1, 2))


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

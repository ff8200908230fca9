"""Candidate shots for a table state: ghost-ball geometry, cut angle, blocking (SPEC §4).

A direct shot sends the cue ball straight at one object ball, which goes into one pocket.
For every target ball × every pocket ``candidate_shots`` computes, vectorised:

- the aim point: the midpoint of the pocket's jaw gap (``geometry.mouths[:, :2]``).
  **Decision**: the jaw-gap midpoint rather than a point inside the pocket, so that d2 is
  the distance the object ball must travel to be safely past the jaws, and a ball aimed at
  it passes the two jaws symmetrically when it approaches square on;
- the ghost ball (where the cue ball's centre is at contact): object − 2R û, û the unit
  vector object → aim;
- the aim angle θ0 (cue ball → ghost ball, radians from +x) and the cut angle θc (between
  cue → ghost and object → aim), d1 = |cue − object|, d2 = |object − aim|;
- ``cue_blocked`` / ``object_blocked``: another ball's centre lies closer than 2R to the
  cue ball's path to the ghost ball / to the object ball's path to the aim point;
- ``window``: the object-ball directions that pass between the two jaw arcs of the pocket
  without touching them (the jaw-tangent window, frictionless straight-line geometry);
  ``reachable``: that window is not empty and the object ball lies on the table side of
  the mouth;
- ``ghost_legal``: a ball may stand at the ghost position (inside the cushions, clear of
  the jaws — the region the simulator enforces) for the aim point or for one of the
  window's edge directions (a ball frozen on a rail is played along it); a ball on a rail
  cannot be cut away from it;
- ``playable``: θc < ``max_cut``, reachable and ghost_legal (blocking aside: a partly
  blocked shot may still pot, which the simulated AAD finds out);
- ``feasible``: playable and neither path blocked.

Combination shots (cue → ball A → ball B → pocket) come in the same structure when
``combinations=True``: ``ball`` is B (the ball to pocket), ``via`` is A (the ball the cue
ball hits first, −1 for a direct shot), ``cut_angle`` is the cut on A, ``cut_angle2`` the
cut of A on B, ``d1`` = |cue − A|, ``d_via`` = |A − B|, ``d2`` = |B − aim|.
One-rail banks (the object ball off one cushion into a pocket) come from
``planner.shots.banks.bank_shots``:
``bank`` is the cushion line the object ball's centre bounces on (``CUSHION_LINES``: 0
x = R, 1 x = L − R, 2 y = R, 3 y = W − R; −1 for every other shot), the object ball aimed
at the pocket's aim point mirrored in that line (ideal reflection; the simulated AAD finds
where the real rebound pots), ``d2`` the whole path, ``window`` the directions from the
object ball whose mirror images pass the jaws (``banks.object_window``).
All lengths in metres, angles in radians.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit

from physics import CUE, DEFAULT_PARAMS, OVERLAP_TOL, Params, Table, TableState, outside_depth

MAX_CUT_DEFAULT = math.radians(80.0)  # Decision: thinner cuts are not planned
BLOCK_TOL = 1e-9  # m: balls exactly 2R from a path (frozen balls) do not block it


@dataclass(frozen=True, eq=False)
class ShotCandidates:
    """Structure of arrays, one row per candidate shot (n rows).

    ball, pocket, via: (n,) int64 — ball to pocket, pocket id, first object ball (−1 direct)
    bank: (n,) int64 — the cushion line the ball banks off (−1: none)
    aim_angle: (n,) θ0, stroke angle of the cue ball towards the ghost ball, in (−π, π]
    cut_angle: (n,) θc ∈ [0, π]; cut_angle2: (n,) cut of A on B (0 for direct shots)
    object_angle: (n,) φ0, direction ball → aim point
    window: (n, 2) [φlo, φhi] directions of ``ball`` that clear both jaws (φlo ≤ φhi,
        unwrapped around φ0; NaN when empty)
    d1, d2, d_via: (n,) metres
    cue_xy, object_xy, via_xy, ghost, aim_point: (n, 2) (via_xy NaN for direct shots; cue_xy
        the cue ball of the row's state — one state's rows share it)
    cue_blocked, object_blocked, reachable, ghost_legal, playable, feasible: (n,) bool
    """

    ball: np.ndarray
    pocket: np.ndarray
    via: np.ndarray
    bank: np.ndarray
    aim_angle: np.ndarray
    cut_angle: np.ndarray
    cut_angle2: np.ndarray
    object_angle: np.ndarray
    window: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    d_via: np.ndarray
    cue_xy: np.ndarray
    object_xy: np.ndarray
    via_xy: np.ndarray
    ghost: np.ndarray
    aim_point: np.ndarray
    cue_blocked: np.ndarray
    object_blocked: np.ndarray
    reachable: np.ndarray
    ghost_legal: np.ndarray
    playable: np.ndarray
    feasible: np.ndarray

    def __len__(self) -> int:
        return int(self.ball.shape[0])

    @property
    def first_ball(self) -> np.ndarray:
        """(n,) the ball the cue ball must hit first: ``via`` for combinations, else ``ball``."""
        return np.where(self.via >= 0, self.via, self.ball)

    @property
    def is_combination(self) -> np.ndarray:
        return self.via >= 0

    def take(self, rows: np.ndarray | slice) -> ShotCandidates:
        """The candidates of the given rows (index array, boolean mask or slice)."""
        return ShotCandidates(**{f.name: getattr(self, f.name)[rows] for f in dataclasses.fields(self)})

    @classmethod
    def concat(cls, parts: list[ShotCandidates]) -> ShotCandidates:
        if not parts:
            raise ValueError("concat needs at least one ShotCandidates")
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(cls)})


def _per_table(table: Table, name: str, radius: float, build) -> np.ndarray:
    """A read-only array derived from the table geometry, built once per (table, radius)."""
    key = (name, radius)
    if key not in table._cache:
        arr = build(table, radius)
        arr.flags.writeable = False
        table._cache[key] = arr
    return table._cache[key]


def pocket_jaws(table: Table, radius: float) -> np.ndarray:
    """(6, 2, 2) centres of the two jaw arcs bounding each pocket's gap (read-only)."""
    return _per_table(table, "pocket_jaws", radius, _pocket_jaws)


def _pocket_jaws(table: Table, radius: float) -> np.ndarray:
    geo = table.geometry(radius)
    jaws = geo.jaws[:, :2]
    out = np.empty((geo.mouths.shape[0], 2, 2))
    for p, (mx, my, _half) in enumerate(geo.mouths):
        d = np.hypot(jaws[:, 0] - mx, jaws[:, 1] - my)
        out[p] = jaws[np.argsort(d, kind="stable")[:2]]
    return out


def pocket_outward(table: Table, radius: float) -> np.ndarray:
    """(6, 2) unit vectors from each jaw-gap midpoint into the pocket (read-only)."""
    return _per_table(table, "pocket_outward", radius, _pocket_outward)


def _pocket_outward(table: Table, radius: float) -> np.ndarray:
    geo = table.geometry(radius)
    v = geo.pockets[:, :2] - geo.mouths[:, :2]
    return v / np.hypot(v[:, 0], v[:, 1])[:, None]


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into (−π, π]."""
    a = np.asarray(a, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def unit_vectors(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.hypot(v[..., 0], v[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        u = v / n[..., None]
    return u, n


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unsigned angle between rows of a and b (n, 2), in [0, π]."""
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    return np.abs(np.arctan2(cross, dot))


def segment_blocked(start: np.ndarray, end: np.ndarray, balls: np.ndarray, exclude: np.ndarray, clearance: float) -> np.ndarray:
    """(n,) True where some ball centre (balls (16, 2), or (n, 16, 2) one table per row;
    NaN off the table) not excluded ((n, 16) bool, or one row for all) lies closer than
    ``clearance`` to the segment start → end (n, 2)."""
    balls = balls if balls.ndim == 3 else balls[None, :, :]
    exclude = exclude if exclude.ndim == 2 else exclude[None, :]
    return _segment_blocked(start, end, balls, exclude, float(clearance) - BLOCK_TOL)


@njit(nogil=True, cache=True)
def _segment_blocked(start, end, balls, exclude, reach):  # pragma: no cover - compiled
    """The loop of ``segment_blocked``: a ball blocks where its distance to the segment is
    below ``reach`` (NaN compares False: balls off the table never block)."""
    n = start.shape[0]
    out = np.zeros(n, np.bool_)
    for i in range(n):
        sx, sy = end[i, 0] - start[i, 0], end[i, 1] - start[i, 1]
        L2 = sx * sx + sy * sy
        den = L2 if L2 > 0 else 1.0
        table = balls[i if balls.shape[0] > 1 else 0]
        skip = exclude[i if exclude.shape[0] > 1 else 0]
        for b in range(table.shape[0]):
            if skip[b]:
                continue
            t = ((table[b, 0] - start[i, 0]) * sx + (table[b, 1] - start[i, 1]) * sy) / den
            t = min(max(t, 0.0), 1.0)
            if math.hypot(table[b, 0] - (start[i, 0] + t * sx), table[b, 1] - (start[i, 1] + t * sy)) < reach:
                out[i] = True
                break
    return out


def jaw_window(
    obj: np.ndarray, pockets: np.ndarray, phi0: np.ndarray, table: Table, params: Params, overlap: float = 0.0
) -> np.ndarray:
    """(n, 2) directions [φlo, φhi] from ``obj`` (n, 2) whose line passes between the jaw
    arcs of ``pockets`` (n,) at a clearance of R + jaw radius − ``overlap`` from the arc
    centres (overlap 0: without touching a jaw), unwrapped around ``phi0``; NaN rows where
    the gap is closed as seen from obj."""
    R = params.radius
    geo = table.geometry(R)
    jaws = pocket_jaws(table, R)[pockets]  # (n, 2, 2)
    r = R + geo.jaws[0, 2] - overlap
    rel = jaws - obj[:, None, :]
    dist = np.hypot(rel[..., 0], rel[..., 1])
    ang = wrap_angle(np.arctan2(rel[..., 1], rel[..., 0]) - phi0[:, None])  # (n, 2) around φ0
    first = np.argmin(ang, axis=1)  # the jaw clockwise of the other, seen from obj
    rows = np.arange(len(obj))
    a_lo, a_hi = ang[rows, first], ang[rows, 1 - first]
    d_lo, d_hi = dist[rows, first], dist[rows, 1 - first]
    with np.errstate(invalid="ignore"):
        lo = a_lo + np.arcsin(np.minimum(1.0, r / d_lo))
        hi = a_hi - np.arcsin(np.minimum(1.0, r / d_hi))
    ok = (hi > lo) & (a_hi - a_lo < np.pi)
    out = np.full((len(obj), 2), np.nan)
    out[ok, 0] = phi0[ok] + lo[ok]
    out[ok, 1] = phi0[ok] + hi[ok]
    return out


def shot_layout(
    table: Table,
    pocket: int,
    d2: float,
    cut: float,
    d1: float,
    approach: float | None = None,
    params: Params = DEFAULT_PARAMS,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Cue-ball and object-ball positions ((x, y), (x, y)) of a direct shot into ``pocket``
    with the given geometry — the inverse of ``candidate_shots``: the object ball lies
    ``d2`` m from the pocket's jaw-gap midpoint, in the direction ``approach`` (rad, the
    object ball's path to the pocket; default from the table centre towards the mouth,
    for a side pocket from 0.3 m beside the centre); the cue ball lies ``d1`` m from it so
    that the cut angle is |``cut``| (rad, the sign picks the side: positive turns the cue
    ball's path counter-clockwise of the object ball's).  The positions are not checked
    against the table (``physics.validate_state`` does that)."""
    R = params.radius
    if not (math.isfinite(d1) and d1 > 2 * R):
        raise ValueError(f"d1 must exceed 2R = {2 * R} m, got {d1!r}")
    if not (math.isfinite(d2) and d2 > 0):
        raise ValueError(f"d2 must be a positive distance (m), got {d2!r}")
    if not (math.isfinite(cut) and abs(cut) < math.pi / 2):
        raise ValueError(f"cut must lie in (−π/2, π/2) radians, got {cut!r}")
    mouth = table.geometry(R).mouths[pocket, :2]
    if approach is None:
        centre = np.array([0.5 * table.length, 0.5 * table.width])
        if pocket in (1, 4):
            centre[0] += 0.3
        approach = math.atan2(*(mouth - centre)[::-1])
    u = np.array([math.cos(approach), math.sin(approach)])
    obj = mouth - d2 * u
    ghost = obj - 2 * R * u
    a = approach + cut
    s = -2 * R * math.cos(cut) + math.sqrt(d1**2 - (2 * R * math.sin(cut)) ** 2)
    cue = ghost - s * np.array([math.cos(a), math.sin(a)])
    return (float(cue[0]), float(cue[1])), (float(obj[0]), float(obj[1]))


def candidate_shots(
    table: Table,
    state: TableState,
    targets: Iterable[int],
    params: Params = DEFAULT_PARAMS,
    *,
    max_cut: float = MAX_CUT_DEFAULT,
    combinations: bool = False,
) -> ShotCandidates:
    """All direct shots (and, with ``combinations=True``, all two-ball combinations) at
    the ``targets`` into the six pockets: target-major order, pockets 0–5 within a target;
    combinations follow the direct shots, ordered by (via, ball, pocket).

    Raises ValueError when the cue ball is off the table, a target is the cue ball or not
    on the table, or ``max_cut`` is not in (0, π/2].
    """
    tg = target_ids(state, targets, max_cut)
    pos = state.positions
    parts = [_direct(table, pos[None], np.zeros(len(tg), np.int64), tg, params, max_cut)]
    if combinations and len(tg) >= 2:
        parts.append(_combinations(table, pos, tg, params, max_cut))
    return ShotCandidates.concat(parts)


def target_ids(state: TableState, targets: Iterable[int], max_cut: float = MAX_CUT_DEFAULT) -> np.ndarray:
    """The distinct ``targets`` in their order, checked as every shot generator takes them:
    the cue ball on the table, each target an object ball id (1–15) on the table, and
    ``max_cut`` in (0, π/2].  Raises ValueError naming the field."""
    if not state.has(CUE):
        raise ValueError("state: ball 0 (the cue ball) must be on the table")
    tg = []
    for b in targets:
        ball = int(b)
        if ball != b or not 1 <= ball <= 15:
            raise ValueError(f"targets: {b!r} is not an object ball id (1–15)")
        if not state.has(ball):
            raise ValueError(f"targets: ball {ball} is not on the table")
        if ball not in tg:
            tg.append(ball)
    if not (math.isfinite(max_cut) and 0.0 < max_cut <= math.pi / 2):
        raise ValueError(f"max_cut must lie in (0, π/2] radians, got {max_cut!r}")
    return np.array(tg, dtype=np.int64)


def combination_shots(
    table: Table,
    state: TableState,
    targets: Iterable[int],
    params: Params = DEFAULT_PARAMS,
    *,
    max_cut: float = MAX_CUT_DEFAULT,
) -> ShotCandidates:
    """The two-ball combinations of ``candidate_shots(..., combinations=True)`` alone (the
    same rows, in the same order, without the direct shots before them)."""
    return _combinations(table, state.positions, target_ids(state, targets, max_cut), params, max_cut)


def candidate_shots_many(
    table: Table,
    positions: np.ndarray,
    target_masks: np.ndarray,
    params: Params = DEFAULT_PARAMS,
    *,
    max_cut: float = MAX_CUT_DEFAULT,
) -> tuple[np.ndarray, ShotCandidates]:
    """The direct shots of S states at once (a search level's nodes): positions (S, 16, 2),
    target_masks (S,) — each state's targets are the masked balls on its table.

    Returns (owner (n,) the state of each row, the candidates), state-major, each state's
    rows as ``candidate_shots`` orders them for its targets, with the same numbers.
    Raises ValueError when a state's cue ball is off the table or ``max_cut`` is not in
    (0, π/2].
    """
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[1:] != (16, 2):
        raise ValueError(f"positions must have shape (S, 16, 2), got {pos.shape}")
    off = np.flatnonzero(np.isnan(pos[:, CUE, 0]))
    if len(off):
        raise ValueError(f"positions[{int(off[0])}]: ball 0 (the cue ball) must be on the table")
    if not (math.isfinite(max_cut) and 0.0 < max_cut <= math.pi / 2):
        raise ValueError(f"max_cut must lie in (0, π/2] radians, got {max_cut!r}")
    ids = np.arange(16)
    masks = np.asarray(target_masks, dtype=np.int64)
    is_target = ((masks[:, None] >> ids[None, :]) & 1).astype(bool) & ~np.isnan(pos[:, :, 0]) & (ids != CUE)
    owner, balls = np.nonzero(is_target)
    cands = _direct(table, pos, owner, balls, params, max_cut)
    return np.repeat(owner, table.geometry(params.radius).mouths.shape[0]), cands


def pocket_rows(table: Table, balls: np.ndarray, R: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_pockets = table.geometry(R).mouths.shape[0]
    ball = np.repeat(balls, n_pockets)
    pocket = np.tile(np.arange(n_pockets, dtype=np.int64), len(balls))
    return ball, pocket, table.geometry(R).mouths[pocket, :2]


def _direct(table: Table, positions: np.ndarray, owner: np.ndarray, targets: np.ndarray, params: Params,
            max_cut: float) -> ShotCandidates:
    """The direct shots at targets[k] of the state positions[owner[k]] (S, 16, 2), into
    each pocket."""
    R = params.radius
    ball, pocket, aim = pocket_rows(table, targets, R)
    n = len(ball)
    pos = positions[np.repeat(owner, table.geometry(R).mouths.shape[0])]  # (n, 16, 2): each row's table
    rows = np.arange(n)
    cue = pos[:, CUE].copy()
    obj = pos[rows, ball]
    u, d2 = unit_vectors(aim - obj)
    ghost = obj - 2 * R * u
    v, dist_cg = unit_vectors(ghost - cue)
    v = np.where((dist_cg > 1e-12)[:, None], v, u)  # cue ball already at the ghost: aim along û
    aim_angle = np.arctan2(v[:, 1], v[:, 0])
    cut = angle_between(v, u)
    d1 = np.hypot(obj[:, 0] - cue[:, 0], obj[:, 1] - cue[:, 1])
    ids = np.arange(16)
    not_obj = ids[None, :] == ball[:, None]
    cue_col = (ids == CUE)[None, :]
    cue_blocked = segment_blocked(cue, ghost, pos, not_obj | cue_col, 2 * R)
    object_blocked = segment_blocked(obj, aim, pos, not_obj | cue_col, 2 * R)
    phi0 = np.arctan2(u[:, 1], u[:, 0])
    window = jaw_window(obj, pocket, phi0, table, params)
    reachable = pocket_reachable(table, R, obj, pocket, window)
    ghost_legal = _ghost_legal(table, R, obj, ghost, window)
    playable = (cut < max_cut) & reachable & ghost_legal
    feasible = playable & ~cue_blocked & ~object_blocked
    return ShotCandidates(
        ball=ball, pocket=pocket, via=np.full(n, -1, np.int64), bank=np.full(n, -1, np.int64), aim_angle=aim_angle,
        cut_angle=cut,
        cut_angle2=np.zeros(n), object_angle=phi0, window=window, d1=d1, d2=d2, d_via=np.zeros(n),
        cue_xy=cue, object_xy=obj, via_xy=np.full((n, 2), np.nan), ghost=ghost, aim_point=aim,
        cue_blocked=cue_blocked, object_blocked=object_blocked, reachable=reachable, ghost_legal=ghost_legal,
        playable=playable, feasible=feasible,
    )


def legal_positions(table: Table, R: float, xy: np.ndarray) -> np.ndarray:
    """(n,) a ball centre may stand at each of ``xy`` (n, 2) (``physics.engine.outside_depth``;
    points inside the rectangle shrunk by R and clear of the jaws are legal without asking)."""
    geo = table.geometry(R)
    x, y = xy[:, 0], xy[:, 1]
    jaw = np.hypot(x[:, None] - geo.jaws[None, :, 0], y[:, None] - geo.jaws[None, :, 1]) - geo.jaws[None, :, 2]
    ok = (x >= R) & (x <= geo.length - R) & (y >= R) & (y <= geo.width - R) & (jaw >= R).all(axis=1)
    for k in np.flatnonzero(~ok):
        depth = outside_depth(x[k], y[k], R, geo.length, geo.width, geo.cushions, geo.jaws, geo.mouths)
        ok[k] = depth <= OVERLAP_TOL
    return ok


def _ghost_legal(table: Table, R: float, obj: np.ndarray, ghost: np.ndarray, window: np.ndarray) -> np.ndarray:
    """(n,) the ghost ball of the aim point, or of a window edge direction, is legal."""
    ok = legal_positions(table, R, ghost)
    rows = np.flatnonzero(~ok & ~np.isnan(window[:, 0]))
    if len(rows):
        phi = window[rows]  # (r, 2) the window's edge directions
        edges = obj[rows, None, :] - 2 * R * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        ok[rows] = legal_positions(table, R, edges.reshape(-1, 2)).reshape(-1, 2).any(axis=1)
    return ok


def pocket_reachable(table: Table, R: float, obj: np.ndarray, pocket: np.ndarray, window: np.ndarray) -> np.ndarray:
    out = pocket_outward(table, R)[pocket]
    mouth = table.geometry(R).mouths[pocket, :2]
    table_side = np.einsum("ij,ij->i", obj - mouth, out) < 0.0
    return table_side & ~np.isnan(window[:, 0])


def _combinations(table: Table, pos: np.ndarray, targets: np.ndarray, params: Params, max_cut: float) -> ShotCandidates:
    R = params.radius
    first = np.repeat(targets, len(targets))
    second = np.tile(targets, len(targets))
    keep = first != second
    first, second = first[keep], second[keep]
    n_pockets = table.geometry(R).mouths.shape[0]
    via = np.repeat(first, n_pockets)
    ball, pocket, aim = pocket_rows(table, second, R)
    n = len(ball)
    cue = pos[CUE].copy()
    a_xy, b_xy = pos[via], pos[ball]
    u, d2 = unit_vectors(aim - b_xy)
    ghost_b = b_xy - 2 * R * u
    w, _ = unit_vectors(ghost_b - a_xy)
    ghost_a = a_xy - 2 * R * w
    v, dist_cg = unit_vectors(ghost_a - cue[None, :])
    v = np.where((dist_cg > 1e-12)[:, None], v, w)
    aim_angle = np.arctan2(v[:, 1], v[:, 0])
    cut1 = angle_between(v, w)
    cut2 = angle_between(w, u)
    d1 = np.hypot(a_xy[:, 0] - cue[0], a_xy[:, 1] - cue[1])
    d_via = np.hypot(b_xy[:, 0] - a_xy[:, 0], b_xy[:, 1] - a_xy[:, 1])
    ids = np.arange(16)
    is_a = ids[None, :] == via[:, None]
    is_b = ids[None, :] == ball[:, None]
    cue_col = (ids == CUE)[None, :]
    cue_blocked = segment_blocked(np.broadcast_to(cue, (n, 2)), ghost_a, pos, is_a | cue_col, 2 * R)
    excl = is_a | is_b | cue_col
    object_blocked = segment_blocked(a_xy, ghost_b, pos, excl, 2 * R) | segment_blocked(b_xy, aim, pos, excl, 2 * R)
    phi0 = np.arctan2(u[:, 1], u[:, 0])
    window = jaw_window(b_xy, pocket, phi0, table, params)
    reachable = pocket_reachable(table, R, b_xy, pocket, window)
    ghost_legal = legal_positions(table, R, ghost_a) & _ghost_legal(table, R, b_xy, ghost_b, window)
    playable = (cut1 < max_cut) & (cut2 < max_cut) & reachable & ghost_legal
    feasible = playable & ~cue_blocked & ~object_blocked
    return ShotCandidates(
        ball=ball, pocket=pocket, via=via, bank=np.full(n, -1, np.int64), aim_angle=aim_angle, cut_angle=cut1,
        cut_angle2=cut2,
        object_angle=phi0, window=window, d1=d1, d2=d2, d_via=d_via, cue_xy=np.tile(cue, (n, 1)), object_xy=b_xy,
        via_xy=a_xy, ghost=ghost_a, aim_point=aim, cue_blocked=cue_blocked, object_blocked=object_blocked,
        reachable=reachable, ghost_legal=ghost_legal, playable=playable, feasible=feasible,
    )

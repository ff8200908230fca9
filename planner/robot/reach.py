"""Robot kinematic constraints: which stroke angles the robot can play (SPEC §6; paper §III-A,
Fig. 3) and how they restrict the pocket probability (SPEC §5: Ps over [θl, θu] ∩ admissible).

The robot stands outside the table behind the cue ball, on the line of the stroke.  For a
stroke angle θ (the direction the cue ball is sent, radians from +x) the robot lies along
−θ.  **Decision** (SPEC §6, parametric model): θ is admissible for the cue ball at b iff

1. the distance t(θ) from b along −θ to the cushion boundary — the nose-line rectangle
   [0, L] × [0, W], also across the pocket mouths — lies in [l_min, l_max]: too close and
   the bridge hand on the cushion cannot reach the ball, too far and the stiff body hits
   the table;
2. the cue's path behind the ball, the segment from b along −θ of length
   s(θ) = min(cue_length, t(θ)), keeps a distance ≥ R + tip_radius from every other ball
   centre and ≥ jaw radius + tip_radius from every jaw centre.

A cue ball whose centre lies outside the nose-line rectangle (deep in a pocket mouth) has no
admissible angle.  Angle sets are arrays of shape (n, 2) of closed intervals [lo, hi] in
radians; ``admissible_intervals`` and ``union`` return them sorted, disjoint and within
[−π, π], an interval through ±π split in two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, Table, TableState, validate_state

TWO_PI = 2.0 * math.pi
REPOSITION_STEP = 0.005  # m; ring spacing and the arc spacing along each ring in `reposition`


@dataclass(frozen=True)
class RobotProfile:
    """The robot's reach (SPEC §6), metres.

    ``l_min``, ``l_max``: admissible distance from the cue ball centre to the cushion along
    −θ (where the robot stands).  ``cue_length``: how far behind the ball the cue's path is
    checked.  ``tip_radius``: the cue's radius; its path keeps R + tip_radius from other
    ball centres and jaw radius + tip_radius from jaw centres.
    """

    l_min: float = 0.08
    l_max: float = 0.45
    cue_length: float = 1.0
    tip_radius: float = 0.006

    def __post_init__(self) -> None:
        for name in ("l_min", "l_max", "cue_length", "tip_radius"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"RobotProfile.{name} must be a finite length ≥ 0 m, got {value!r}")
        if self.l_min > self.l_max:
            raise ValueError(
                f"RobotProfile.l_min ({self.l_min}) must not exceed RobotProfile.l_max ({self.l_max})"
            )


DEFAULT_PROFILE = RobotProfile()


class KinematicMode(str, Enum):
    """What happens when the robot cannot reach the cue ball (SPEC §6, paper §VI)."""

    WITHOUT_REPOSITIONING = "without-repositioning"  # unreachable cue ball: the robot fouls
    WITH_REPOSITIONING = "with-repositioning"  # cue ball moved the smallest distance (`reposition`)
    WITHOUT_CONSTRAINTS = "without-constraints"  # the robot reaches every angle
    DECEIVED = "deceived"  # the planner ignores the constraints, execution enforces them


# ---------------------------------------------------------------------------------------------
# Admissibility


def _obstacles(table: Table, state: TableState, profile: RobotProfile, params: Params) -> np.ndarray:
    """(M, 3) obstacle centres x, y and the clearance the cue axis must keep from each."""
    R = params.radius
    others = [b for b in state.on_table if b != CUE]
    balls = np.empty((len(others), 3))
    balls[:, :2] = state.positions[others]
    balls[:, 2] = R + profile.tip_radius
    jaws = table.geometry(R).jaws.copy()
    jaws[:, 2] += profile.tip_radius
    return np.concatenate([balls, jaws])


def _cue_xy(state: TableState) -> np.ndarray:
    if not state.has(CUE):
        raise ValueError("state: ball 0 (the cue ball) must be on the table")
    return state.positions[CUE].copy()


def _admissible_kernel(
    xy: np.ndarray, theta: np.ndarray, length: float, width: float, obstacles: np.ndarray,
    profile: RobotProfile,
) -> np.ndarray:
    """Admissibility (SPEC §6) for cue-ball positions ``xy`` (..., 2) and stroke angles
    ``theta`` (...) broadcast together; ``obstacles`` (M, 3) from `_obstacles`.  Returns a
    new bool array of the broadcast shape."""
    x, y = xy[..., 0], xy[..., 1]
    ux, uy = -np.cos(theta), -np.sin(theta)  # towards the robot
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(ux < 0, x / -ux, np.where(ux > 0, (length - x) / ux, np.inf))
        ty = np.where(uy < 0, y / -uy, np.where(uy > 0, (width - y) / uy, np.inf))
    t = np.minimum(tx, ty)
    inside = (x >= 0) & (x <= length) & (y >= 0) & (y <= width)
    ok = inside & (t >= profile.l_min) & (t <= profile.l_max)
    s = np.minimum(profile.cue_length, t)[..., None]
    wx = obstacles[:, 0] - x[..., None]
    wy = obstacles[:, 1] - y[..., None]
    ux, uy = ux[..., None], uy[..., None]
    p = np.clip(wx * ux + wy * uy, 0.0, s)  # closest point of the cue segment to each obstacle
    gap2 = (wx - p * ux) ** 2 + (wy - p * uy) ** 2
    return ok & np.all(gap2 >= obstacles[:, 2] ** 2, axis=-1)


def admissible(
    table: Table,
    state: TableState,
    angles: np.ndarray | float,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """Whether the robot can play each stroke angle (rad, any shape) with the cue ball
    (ball 0) of ``state`` — SPEC §6, the rule in this module's docstring.

    Returns a bool array of the shape of ``angles``.  Vectorised over angles and obstacles.
    """
    theta = np.asarray(angles, dtype=np.float64)
    if not np.isfinite(theta).all():
        raise ValueError("angles must be finite (radians)")
    xy = _cue_xy(state)
    obstacles = _obstacles(table, state, profile, params)
    return _admissible_kernel(xy, theta, table.length, table.width, obstacles, profile)


def _candidate_angles(
    xy: np.ndarray, length: float, width: float, obstacles: np.ndarray, profile: RobotProfile
) -> np.ndarray:
    """Every stroke angle at which one of the admissibility conditions can switch, closed
    form; returned as robot directions φ = θ + π (unwrapped)."""
    x, y = xy
    # Walls: outward normal angle and the gap g from the ball to the wall.  The robot ray
    # reaches the wall at distance t = g / cos(φ − normal); t = l  ⇔  φ = normal ± acos(g / l).
    normals = np.array([math.pi, 0.0, -math.pi / 2, math.pi / 2])
    gaps = np.array([x, length - x, y, width - y])
    out = []
    for ell in (profile.l_min, profile.l_max, profile.cue_length):
        if ell > 0:
            c = gaps / ell
            keep = np.abs(c) <= 1
            a = np.arccos(c[keep])
            out += [normals[keep] + a, normals[keep] - a]
    if len(obstacles):
        wx, wy = obstacles[:, 0] - x, obstacles[:, 1] - y
        r = obstacles[:, 2]
        d = np.hypot(wx, wy)
        alpha = np.arctan2(wy, wx)
        # The ray grazes the clearance circle: tangent angles.
        ratio = r / np.maximum(d, 1e-300)
        keep = ratio <= 1
        a = np.arcsin(ratio[keep])
        out += [alpha[keep] + a, alpha[keep] - a]
        # The segment end at s = cue_length touches the clearance circle (circle–circle).
        s = profile.cue_length
        if s > 0:
            with np.errstate(divide="ignore", invalid="ignore"):
                c = (s * s + d * d - r * r) / (2 * s * d)
            keep = np.abs(c) <= 1
            a = np.arccos(c[keep])
            out += [alpha[keep] + a, alpha[keep] - a]
        # The segment end on a wall (s = t) touches the clearance circle (line–circle).
        ox, oy = obstacles[:, 0], obstacles[:, 1]
        for axis, v in ((0, 0.0), (0, length), (1, 0.0), (1, width)):
            off = (v - ox) if axis == 0 else (v - oy)
            h2 = r * r - off * off
            keep = h2 >= 0
            h = np.sqrt(h2[keep])
            for sign in (1.0, -1.0):
                if axis == 0:
                    qx, qy = np.full(h.shape, v), oy[keep] + sign * h
                else:
                    qx, qy = ox[keep] + sign * h, np.full(h.shape, v)
                out.append(np.arctan2(qy - y, qx - x))
    return np.concatenate(out) if out else np.empty(0)


def _wrap(theta: np.ndarray) -> np.ndarray:
    """Angles into [−π, π)."""
    return (np.asarray(theta) + math.pi) % TWO_PI - math.pi


def admissible_intervals(
    table: Table,
    state: TableState,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """The admissible stroke angles of the cue ball as sorted disjoint intervals (n, 2)
    [lo, hi] within [−π, π] (SPEC §6: [θlk, θuk] in general a union).

    Exact: every boundary is computed in closed form — the robot distance reaching l_min,
    l_max or cue_length on each cushion (φ = normal ± acos(g / l)), the cue axis tangent to
    an obstacle's clearance circle (α ± asin(r / d)), and the end of the cue segment on that
    circle (at s = cue_length, circle–circle; at s = t(θ), cushion line–circle).  Between
    consecutive candidate angles admissibility is constant; it is decided at the midpoint.
    Boundaries are exact to floating-point rounding (~1e-15 rad), no resolution parameter.
    """
    xy = _cue_xy(state)
    obstacles = _obstacles(table, state, profile, params)
    return _intervals_at(xy, table.length, table.width, obstacles, profile)


def _intervals_at(
    xy: np.ndarray, length: float, width: float, obstacles: np.ndarray, profile: RobotProfile
) -> np.ndarray:
    inside = 0 <= xy[0] <= length and 0 <= xy[1] <= width
    if not inside:
        return np.empty((0, 2))
    phi = _candidate_angles(xy, length, width, obstacles, profile)
    theta = _wrap(phi[np.isfinite(phi)] - math.pi)
    cuts = np.unique(np.concatenate([theta, [-math.pi, math.pi]]))
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    ok = _admissible_kernel(xy, mids, length, width, obstacles, profile)
    return _runs(cuts, ok)


def _runs(cuts: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Merge the pieces [cuts[i], cuts[i+1]] flagged ``ok`` into maximal intervals."""
    if not ok.any():
        return np.empty((0, 2))
    flags = np.concatenate([[False], ok, [False]]).astype(np.int8)
    edges = np.diff(flags)
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return np.column_stack([cuts[starts], cuts[stops]])


# ---------------------------------------------------------------------------------------------
# Interval sets


def _check_intervals(intervals: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(intervals, dtype=np.float64)
    if arr.size == 0:
        return np.empty((0, 2))
    if arr.ndim == 1 and arr.shape == (2,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2) [lo, hi] radians, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    if (arr[:, 1] < arr[:, 0]).any():
        k = int(np.flatnonzero(arr[:, 1] < arr[:, 0])[0])
        raise ValueError(f"{name}[{k}]: hi ({arr[k, 1]}) < lo ({arr[k, 0]})")
    return arr


def _merge(arr: np.ndarray) -> np.ndarray:
    """Union on the real line: sorted, overlapping or touching intervals joined, empty
    (zero-width) ones dropped."""
    arr = arr[arr[:, 1] > arr[:, 0]]
    if len(arr) == 0:
        return np.empty((0, 2))
    arr = arr[np.argsort(arr[:, 0], kind="stable")]
    hi_so_far = np.maximum.accumulate(arr[:, 1])
    new = np.concatenate([[True], arr[1:, 0] > hi_so_far[:-1]])
    lo = arr[new, 0]
    hi = np.maximum.reduceat(arr[:, 1], np.flatnonzero(new))
    return np.column_stack([lo, hi])


def _circle(arr: np.ndarray) -> np.ndarray:
    """The set of angles modulo 2π as sorted disjoint intervals within [−π, π]."""
    arr = arr[arr[:, 1] > arr[:, 0]]
    if len(arr) == 0:
        return np.empty((0, 2))
    if (arr[:, 1] - arr[:, 0] >= TWO_PI).any():
        return np.array([[-math.pi, math.pi]])
    lo = _wrap(arr[:, 0])
    hi = lo + (arr[:, 1] - arr[:, 0])
    over = hi > math.pi
    pieces = [np.column_stack([lo, np.minimum(hi, math.pi)])]
    if over.any():
        pieces.append(np.column_stack([np.full(over.sum(), -math.pi), hi[over] - TWO_PI]))
    return _merge(np.concatenate(pieces))


def reach_measure(intervals: np.ndarray) -> float:
    """θr: the measure (rad) of an angle set taken modulo 2π, in [0, 2π] (SPEC §6).

    0 = unreachable, 2π = every direction.
    """
    arr = _circle(_check_intervals(intervals, "intervals"))
    return float(min(TWO_PI, np.sum(arr[:, 1] - arr[:, 0])))


def union(*interval_sets: np.ndarray) -> np.ndarray:
    """The union of angle sets modulo 2π, as sorted disjoint intervals within [−π, π]."""
    arrs = [_check_intervals(a, f"interval_sets[{i}]") for i, a in enumerate(interval_sets)]
    return _circle(np.concatenate(arrs)) if arrs else np.empty((0, 2))


def intersect(intervals_a: np.ndarray, intervals_b: np.ndarray) -> np.ndarray:
    """The angles of ``intervals_a`` that lie (modulo 2π) in ``intervals_b``, (n, 2).

    The result is expressed in the frame of ``intervals_a`` — pass the AAD interval
    [θl, θu] first and it may lie anywhere, e.g. [3.1, 3.2] across +π: the pieces come back
    in [3.1, 3.2] so a Gaussian centred at θm integrates over them directly (SPEC §5,
    Ps over [θl, θu] ∩ [θlk, θuk]).  ``intervals_b`` (e.g. `admissible_intervals`) is taken
    modulo 2π.  Sorted, disjoint, zero-width pieces dropped.
    """
    a = _merge(_check_intervals(intervals_a, "intervals_a"))
    b = _circle(_check_intervals(intervals_b, "intervals_b"))
    # a's intervals are disjoint with gaps between them, so their pieces never join
    pieces = [piece for lo, hi in a.tolist() for piece in intersect_one(lo, hi, b)]
    return np.array(pieces) if pieces else np.empty((0, 2))


def circle_set(intervals: np.ndarray) -> np.ndarray:
    """``intervals`` as an angle set modulo 2π: sorted disjoint intervals within [−π, π]
    (what ``intersect`` makes of its second argument), for ``intersect_one``."""
    return _circle(_check_intervals(intervals, "intervals"))


def intersect_one(lo: float, hi: float, circle: np.ndarray) -> list[tuple[float, float]]:
    """``intersect(np.array([[lo, hi]]), b)`` with ``circle`` = ``circle_set(b)`` prepared
    once, in plain floats (a level's robot nodes ask it for every candidate): the pieces of
    [lo, hi] in the copies of ``circle`` shifted by whole turns, touching ones joined."""
    if not hi > lo or len(circle) == 0:
        return []
    k_lo = math.floor((lo + math.pi) / TWO_PI) - 1
    k_hi = math.ceil((hi + math.pi) / TWO_PI) + 1
    spans = circle.tolist()
    merged: list[list[float]] = []
    for k in range(k_lo, k_hi + 1):
        off = k * TWO_PI
        for b_lo, b_hi in spans:  # the shifted copies come sorted and disjoint
            p_lo = max(lo, b_lo + off)
            p_hi = min(hi, b_hi + off)
            if p_hi > p_lo:
                if merged and not p_lo > merged[-1][1]:  # touching or overlapping: one piece (_merge)
                    merged[-1][1] = max(merged[-1][1], p_hi)
                else:
                    merged.append([p_lo, p_hi])
    return [(a, b) for a, b in merged]


# ---------------------------------------------------------------------------------------------
# Repositioning (SPEC §6 `with repositioning`)


def _legal_mask(cand: np.ndarray, table: Table, state: TableState, params: Params) -> np.ndarray:
    """Conservative legality of cue-ball candidates (P, 2): inside the rectangle shrunk by R,
    outside the pockets and jaws, no overlap; `validate_state` confirms the chosen one."""
    R = params.radius
    geo = table.geometry(R)
    x, y = cand[:, 0], cand[:, 1]
    ok = (x >= R) & (x <= table.length - R) & (y >= R) & (y <= table.width - R)
    others = [b for b in state.on_table if b != CUE]
    circles = np.concatenate([geo.pockets[:, :2], geo.jaws[:, :2], state.positions[others]])
    clear = np.concatenate([geo.pockets[:, 2], R + geo.jaws[:, 2], np.full(len(others), 2 * R)])
    gaps = np.hypot(x[:, None] - circles[None, :, 0], y[:, None] - circles[None, :, 1])
    return ok & (gaps >= clear[None, :]).all(axis=1)


RING_BLOCK_POINTS = 256  # `reposition` evaluates rings in blocks of about this many points


def _rings(xy: np.ndarray, step: float, n_rings: int, table: Table, state: TableState, angle: float | None,
           obstacles: np.ndarray, profile: RobotProfile, params: Params):
    """(candidates (n, 2), keep (n,)) of `reposition`'s rings k = 0, 1, … in order:
    ring k's ceil(2π k) points and the necessary conditions on them (legal spot; the
    stroke ``angle`` admissible there, or with ``angle`` None a cushion within l_max).
    The conditions are evaluated for consecutive rings together, up to about
    ``RING_BLOCK_POINTS`` points (the small inner rings many at once): every number is the
    one a ring alone gives (they are per point), in fewer calls."""
    L, W = table.length, table.width
    k = 0
    while k < n_rings:
        rings, size = [], 0
        while k < n_rings and (not rings or size + max(1, math.ceil(TWO_PI * k)) <= RING_BLOCK_POINTS):
            n = max(1, math.ceil(TWO_PI * k))
            polar = TWO_PI * np.arange(n) / n
            rings.append(xy + k * step * np.column_stack([np.cos(polar), np.sin(polar)]))
            size += n
            k += 1
        cand = np.concatenate(rings)
        keep = _legal_mask(cand, table, state, params)
        if angle is not None:
            theta = np.full(len(cand), float(angle))
            keep &= _admissible_kernel(cand, theta, L, W, obstacles, profile)
        else:
            # Necessary: t(θ) ≥ distance to the nearest cushion, so that must be ≤ l_max.
            near = np.minimum.reduce([cand[:, 0], L - cand[:, 0], cand[:, 1], W - cand[:, 1]])
            keep &= near <= profile.l_max
        start = 0
        for ring in rings:
            yield ring, keep[start:start + len(ring)]
            start += len(ring)


def admissible_from(
    table: Table,
    state: TableState,
    points: np.ndarray,
    angles: np.ndarray,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """(P,) whether the robot can play stroke angle ``angles[i]`` (rad) with the cue ball at
    ``points[i]`` (m) and the other balls of ``state`` where they are (``admissible`` for
    many cue-ball positions at once)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    theta = np.asarray(angles, dtype=np.float64).reshape(-1)
    if len(points) != len(theta) or not (np.isfinite(points).all() and np.isfinite(theta).all()):
        raise ValueError("points (P, 2) and angles (P,) must be finite and of one length")
    return _admissible_kernel(points, theta, table.length, table.width, _obstacles(table, state, profile, params),
                              profile)


def reposition_where(
    table: Table,
    state: TableState,
    accept,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
    step: float = REPOSITION_STEP,
    max_move: float | None = None,
) -> tuple[float, float] | None:
    """The nearest legal cue-ball position, searched on ``reposition``'s rings (within
    ``max_move`` m; None: the whole table), where ``accept(points (P, 2)) → (P,) bool``
    holds; ties on a ring: the lowest polar angle.  None where no position qualifies."""
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive finite length (m), got {step!r}")
    xy = _cue_xy(state)
    obstacles = _obstacles(table, state, profile, params)
    reach_to = math.hypot(table.length, table.width) if max_move is None else max_move
    for cand, keep in _rings(xy, step, math.ceil(reach_to / step) + 1, table, state, None, obstacles, profile, params):
        rows = np.flatnonzero(keep)
        if not len(rows):
            continue
        pos = _first_legal(table, state, cand, rows[np.asarray(accept(cand[rows]), bool)], params)
        if pos is not None:
            return pos
    return None


def _first_legal(table: Table, state: TableState, cand: np.ndarray, order, params: Params) -> tuple[float, float] | None:
    """The first of ``cand[order]`` where the cue ball may stand (``validate_state``)."""
    for i in order:
        pos = (float(cand[i, 0]), float(cand[i, 1]))
        try:
            validate_state(table, state.with_ball(CUE, pos), params)
        except ValueError:
            continue
        return pos
    return None


def reposition(
    table: Table,
    state: TableState,
    angle: float | None = None,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
    step: float = REPOSITION_STEP,
) -> tuple[float, float]:
    """The nearest cue-ball position (x, y) in metres at which stroke ``angle`` (rad) — or,
    with ``angle`` None, some stroke — is admissible (SPEC §6 `with repositioning`).

    Search: rings of radius k·step (k = 0, 1, …, up to the table diagonal) around the cue
    ball, each with ceil(2π k) points spaced ≤ step along the ring, starting at polar angle
    0; the first ring holding a legal (`validate_state` passes) admissible position wins, so
    the move exceeds the true minimum by at most about one step.  Ties on that ring: with
    ``angle`` None the position of largest θr, else the one where ``angle`` lies deepest
    inside its admissible interval; then the lowest polar angle.  Raises ValueError if no
    position on the table qualifies.
    """
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive finite length (m), got {step!r}")
    if angle is not None and not math.isfinite(angle):
        raise ValueError(f"angle must be finite (radians), got {angle!r}")
    xy = _cue_xy(state)
    obstacles = _obstacles(table, state, profile, params)
    L, W = table.length, table.width
    n_rings = math.ceil(math.hypot(L, W) / step) + 1
    for cand, keep in _rings(xy, step, n_rings, table, state, angle, obstacles, profile, params):
        scored = []
        for i in np.flatnonzero(keep):
            iv = _intervals_at(cand[i], L, W, obstacles, profile)
            if angle is None:
                score = reach_measure(iv)
            else:
                inside = intersect(np.array([[angle, angle]]) + [[-math.pi, math.pi]], iv)
                hit = inside[(inside[:, 0] <= angle) & (inside[:, 1] >= angle)]
                score = float(min(angle - hit[0, 0], hit[0, 1] - angle)) if len(hit) else 0.0
            if angle is None and score <= 0:
                continue
            scored.append((-score, i))
        pos = _first_legal(table, state, cand, [i for _, i in sorted(scored)], params)
        if pos is not None:
            return pos
    what = "any stroke" if angle is None else f"stroke angle {angle!r} rad"
    raise ValueError(f"reposition: no legal cue-ball position on the table admits {what}")

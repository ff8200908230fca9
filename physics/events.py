"""Event times of one ball against the others and the table (SPEC §2.3), compiled.

Each function returns the absolute time of the next event (INF if none) given the state
at ``now``.  A cheap reach test (the farthest a ball can travel in its current segment)
rejects most candidates before any polynomial is formed; the remaining ones go through
``roots.first_entry``.
"""

from __future__ import annotations

import math

from numba import njit

from .collide import cushion_normal, jaw_normal, normal_speed, pair_approach
from .motion import POCKETED, ROLLING, SLIDING, trajectory
from .params import P_RADIUS
from .roots import INF, first_entry
from .table import SEG_AXIS, SEG_HI, SEG_LO, SEG_NOSE, SEG_SIGN

# Within TOUCH of contact and not approaching, a pair or rail contact is only detected
# once it deepens by TOUCH (m): resting contacts never fire zero-time events.
TOUCH = 1e-10
EV_NONE, EV_BALL, EV_CUSHION, EV_JAW, EV_POCKET, EV_ROLL, EV_STOP, EV_SPIN_STOP, EV_STROKE = range(9)
EVENT_NAMES = (
    "none",
    "ball",
    "cushion",
    "jaw",
    "pocket",
    "slide-roll",
    "roll-stop",
    "spin-stop",
    "stroke",
)


@njit(cache=True, inline="always")
def _moving(motion, i) -> bool:
    return motion[i] == SLIDING or motion[i] == ROLLING


@njit(cache=True)
def _axis_range(a, b, c, T):
    """Range of c + b τ + a τ² over τ in [0, T]."""
    e = c + (b + a * T) * T
    lo = min(c, e)
    hi = max(c, e)
    if a != 0.0:
        tv = -b / (2.0 * a)
        if 0.0 < tv < T:
            v = c + (b + a * tv) * tv
            lo = min(lo, v)
            hi = max(hi, v)
    return lo, hi


@njit(cache=True)
def path_box(ax, ay, bx, by, cx, cy, T):
    """Bounding box (x0, x1, y0, y1) of a ball centre's path over the next T seconds."""
    x0, x1 = _axis_range(ax, bx, cx, T)
    y0, y1 = _axis_range(ay, by, cy, T)
    return x0, x1, y0, y1


@njit(cache=True)
def _box_gap(x0, x1, y0, y1, u0, u1, v0, v1) -> float:
    """Distance between two axis-aligned boxes (0 if they overlap)."""
    dx = max(u0 - x1, x0 - u1, 0.0)
    dy = max(v0 - y1, y0 - v1, 0.0)
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _circle_time(ax, ay, bx, by, cx, cy, ox, oy, rad, horizon) -> float:
    """First τ at which the centre, coming from outside, enters a circle."""
    cx -= ox
    cy -= oy
    return first_entry(
        ax * ax + ay * ay,
        2.0 * (ax * bx + ay * by),
        bx * bx + by * by + 2.0 * (ax * cx + ay * cy),
        2.0 * (bx * cx + by * cy),
        cx * cx + cy * cy - rad * rad,
        horizon,
    )


@njit(cache=True, inline="always")
def ball_pair_time(pos, vel, spin, motion, seg_end, i, j, now, prm) -> float:
    """Next contact of balls i and j: |r_i(τ) − r_j(τ)|² = (2R)², a quartic in τ."""
    if motion[i] == POCKETED or motion[j] == POCKETED:
        return INF
    mi = _moving(motion, i)
    mj = _moving(motion, j)
    if not mi and not mj:
        return INF
    horizon = INF
    if mi:
        horizon = seg_end[i] - now
    if mj:
        horizon = min(horizon, seg_end[j] - now)
    if horizon <= 0.0:
        horizon = 0.0
    R = prm[P_RADIUS]
    ax, ay, bx, by, cx, cy = trajectory(pos, vel, spin, motion, i, prm)
    ax2, ay2, bx2, by2, cx2, cy2 = trajectory(pos, vel, spin, motion, j, prm)
    x0, x1, y0, y1 = path_box(ax, ay, bx, by, cx, cy, horizon)
    u0, u1, v0, v1 = path_box(ax2, ay2, bx2, by2, cx2, cy2, horizon)
    if _box_gap(x0, x1, y0, y1, u0, u1, v0, v1) > 2.0 * R:
        return INF
    cx -= cx2
    cy -= cy2
    rad = 2.0 * R
    if cx * cx + cy * cy <= (rad + TOUCH) ** 2 and pair_approach(pos, vel, i, j) <= 0.0:
        rad -= TOUCH
    t = _circle_time(ax - ax2, ay - ay2, bx - bx2, by - by2, cx, cy, 0.0, 0.0, rad, horizon)
    return now + t


@njit(cache=True, inline="always")
def rail_time(pos, vel, spin, motion, seg_end, i, now, prm, cushions, jaws, pockets):
    """Next cushion, jaw or pocket event of ball i: returns (time, kind, index)."""
    best = INF
    kind = EV_NONE
    idx = -1
    if not _moving(motion, i):
        return best, kind, idx
    horizon = max(seg_end[i] - now, 0.0)
    R = prm[P_RADIUS]
    ax, ay, bx, by, cx, cy = trajectory(pos, vel, spin, motion, i, prm)
    x0, x1, y0, y1 = path_box(ax, ay, bx, by, cx, cy, horizon)
    for s in range(cushions.shape[0]):
        axis = cushions[s, SEG_AXIS]
        sign = cushions[s, SEG_SIGN]
        line = cushions[s, SEG_NOSE] + sign * R
        if axis == 0.0:
            a, b, c, oa, ob, oc = ax, bx, cx, ay, by, cy
        else:
            a, b, c, oa, ob, oc = ay, by, cy, ax, bx, cx
        # h(τ) = sign·(coordinate − line) ≥ 0 on the table side.
        h0 = sign * (c - line)
        reach_lo = x0 if axis == 0.0 else y0
        reach_hi = x1 if axis == 0.0 else y1
        if (sign > 0.0 and reach_lo > line) or (sign < 0.0 and reach_hi < line):
            continue
        if h0 <= TOUCH:
            nx, ny = cushion_normal(cushions, s)
            if normal_speed(vel, i, nx, ny) <= 0.0:
                h0 += TOUCH
        t = first_entry(0.0, 0.0, sign * a, sign * b, h0, horizon)
        if t < best:
            along = oc + ob * t + oa * t * t
            if cushions[s, SEG_LO] <= along <= cushions[s, SEG_HI]:
                best = t
                kind = EV_CUSHION
                idx = s
    for k in range(jaws.shape[0]):
        if _box_gap(x0, x1, y0, y1, jaws[k, 0], jaws[k, 0], jaws[k, 1], jaws[k, 1]) > R + jaws[k, 2]:
            continue
        rad = R + jaws[k, 2]
        if (cx - jaws[k, 0]) ** 2 + (cy - jaws[k, 1]) ** 2 <= (rad + TOUCH) ** 2:
            nx, ny = jaw_normal(pos, i, jaws[k, 0], jaws[k, 1])
            if normal_speed(vel, i, nx, ny) <= 0.0:
                rad -= TOUCH
        t = _circle_time(ax, ay, bx, by, cx, cy, jaws[k, 0], jaws[k, 1], rad, horizon)
        if t < best:
            best = t
            kind = EV_JAW
            idx = k
    for p in range(pockets.shape[0]):
        if _box_gap(x0, x1, y0, y1, pockets[p, 0], pockets[p, 0], pockets[p, 1], pockets[p, 1]) > pockets[p, 2]:
            continue
        t = _circle_time(ax, ay, bx, by, cx, cy, pockets[p, 0], pockets[p, 1], pockets[p, 2], horizon)
        if t < best:
            best = t
            kind = EV_POCKET
            idx = p
    return now + best, kind, idx

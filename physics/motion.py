"""Closed-form ball motion between events (SPEC §2.2), compiled.

State is structure-of-arrays over 16 balls: ``pos[16, 2]``, ``vel[16, 2]``,
``spin[16, 3]`` (ω, rad/s), ``motion[16]`` (the codes below).  Functions here mutate the
row of one ball in place; they never allocate.

Sliding: slip u = v + ω × (−R ẑ) keeps its direction û; v' = −μs g û,
ω'_xy = (5 μs g / 2R)(ẑ × û); lasts 2|u|/(7 μs g).  Rolling: |v|' = −μr g, ω_xy locked to
v/R; lasts |v|/(μr g).  ωz decays at 5 μsp g / 2R in every moving state.
"""

from __future__ import annotations

import math

from numba import njit

from .params import P_G, P_MU_R, P_MU_S, P_MU_SP, P_RADIUS

STATIONARY, SPINNING, SLIDING, ROLLING, POCKETED = 0, 1, 2, 3, 4
MOTION_NAMES = ("stationary", "spinning", "sliding", "rolling", "pocketed")

# Below these a slip or a speed is zero (m/s); below SPIN_EPS ωz is zero (rad/s).
SLIP_EPS = 1e-10
SPEED_EPS = 1e-10
SPIN_EPS = 1e-10
INF = math.inf


@njit(nogil=True, cache=True, inline="always")
def slip(vel, spin, i, R):
    """Contact slip velocity (ux, uy) of ball i on the cloth."""
    return vel[i, 0] - R * spin[i, 1], vel[i, 1] + R * spin[i, 0]


@njit(nogil=True, cache=True, inline="always")
def spin_decel(prm) -> float:
    return 2.5 * prm[P_MU_SP] * prm[P_G] / prm[P_RADIUS]


@njit(nogil=True, cache=True, inline="always")
def segment_duration(vel, spin, motion, i, prm) -> float:
    """Time until ball i's next motion transition (INF when stationary or pocketed)."""
    m = motion[i]
    g = prm[P_G]
    if m == SLIDING:
        ux, uy = slip(vel, spin, i, prm[P_RADIUS])
        return 2.0 * math.sqrt(ux * ux + uy * uy) / (7.0 * prm[P_MU_S] * g)
    if m == ROLLING:
        return math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2) / (prm[P_MU_R] * g)
    if m == SPINNING:
        return abs(spin[i, 2]) / spin_decel(prm)
    return INF


@njit(nogil=True, cache=True, inline="always")
def speed_bound(vel, spin, motion, i, T, prm) -> float:
    """An upper bound (m/s) of ball i's speed over the next T ≤ segment-duration seconds.

    The velocity is linear in time within a segment, so its norm is convex and peaks at an
    end: |v| while rolling (it only slows), max(|v(0)|, |v(T)|) while sliding (a slip
    against the motion can speed the ball up), 0 when it does not travel."""
    m = motion[i]
    sp = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
    if m == ROLLING:
        return sp
    if m == SLIDING:
        ux, uy = slip(vel, spin, i, prm[P_RADIUS])
        un = math.sqrt(ux * ux + uy * uy)
        if un > 0.0:
            k = prm[P_MU_S] * prm[P_G] * T / un
            return max(sp, math.hypot(vel[i, 0] - k * ux, vel[i, 1] - k * uy))
        return sp
    return 0.0


@njit(nogil=True, cache=True, inline="always")
def trajectory(pos, vel, spin, motion, i, prm):
    """Ball i's centre as r(τ) = c + b τ + a τ² for the current segment.

    Returns (ax, ay, bx, by, cx, cy).
    """
    ax = 0.0
    ay = 0.0
    bx = 0.0
    by = 0.0
    m = motion[i]
    if m == SLIDING:
        ux, uy = slip(vel, spin, i, prm[P_RADIUS])
        un = math.sqrt(ux * ux + uy * uy)
        # un is 0 only for a ball caught at the very end of its slide (a tie of events).
        k = -0.5 * prm[P_MU_S] * prm[P_G] / un if un > 0.0 else 0.0
        ax = k * ux
        ay = k * uy
        bx = vel[i, 0]
        by = vel[i, 1]
    elif m == ROLLING:
        sp = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
        k = -0.5 * prm[P_MU_R] * prm[P_G] / sp if sp > 0.0 else 0.0
        ax = k * vel[i, 0]
        ay = k * vel[i, 1]
        bx = vel[i, 0]
        by = vel[i, 1]
    return ax, ay, bx, by, pos[i, 0], pos[i, 1]


@njit(nogil=True, cache=True, inline="always")
def advance(pos, vel, spin, motion, i, dt, prm) -> None:
    """Move ball i forward by dt ≥ 0 within its current segment (in place)."""
    m = motion[i]
    if m == POCKETED or m == STATIONARY or dt <= 0.0:
        return
    g = prm[P_G]
    R = prm[P_RADIUS]
    if m == SLIDING:
        ux, uy = slip(vel, spin, i, R)
        un = math.sqrt(ux * ux + uy * uy)
        if un > 0.0:
            ux /= un
            uy /= un
        a = prm[P_MU_S] * g
        pos[i, 0] += vel[i, 0] * dt - 0.5 * a * dt * dt * ux
        pos[i, 1] += vel[i, 1] * dt - 0.5 * a * dt * dt * uy
        vel[i, 0] -= a * dt * ux
        vel[i, 1] -= a * dt * uy
        k = 2.5 * a / R * dt
        spin[i, 0] -= k * uy
        spin[i, 1] += k * ux
    elif m == ROLLING:
        sp = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
        # sp is 0 only for a ball whose roll ran out a rounding error before its stop event
        # (an earlier advance clamped its speed to 0): it stays where it is.
        if sp > 0.0:
            dx = vel[i, 0] / sp
            dy = vel[i, 1] / sp
            a = prm[P_MU_R] * g
            pos[i, 0] += vel[i, 0] * dt - 0.5 * a * dt * dt * dx
            pos[i, 1] += vel[i, 1] * dt - 0.5 * a * dt * dt * dy
            nsp = max(sp - a * dt, 0.0)
            vel[i, 0] = nsp * dx
            vel[i, 1] = nsp * dy
            spin[i, 0] = -vel[i, 1] / R
            spin[i, 1] = vel[i, 0] / R
    w = spin[i, 2]
    if w != 0.0:
        d = spin_decel(prm) * dt
        spin[i, 2] = max(w - d, 0.0) if w > 0.0 else min(w + d, 0.0)


@njit(nogil=True, cache=True, inline="always")
def lock_roll(vel, spin, i, R) -> None:
    """End ball i's slip the way cloth friction does: the angular momentum about the contact
    point is kept, v' = v − (2/7) u = (5 v + 2 R ω × ẑ)/7, and ω_xy locks to v'.  This is
    exact when the slip u has run out (SPEC §2.2: 5/7 v0 after a centre hit) and, for the
    rounding-level slip left at a segment end, never adds energy (locking ω to v would)."""
    ux, uy = slip(vel, spin, i, R)
    vel[i, 0] -= 2.0 / 7.0 * ux
    vel[i, 1] -= 2.0 / 7.0 * uy
    spin[i, 0] = -vel[i, 1] / R
    spin[i, 1] = vel[i, 0] / R


@njit(nogil=True, cache=True)
def classify(vel, spin, motion, i, R) -> None:
    """Set ball i's motion state from its velocities (after an impulse or transition).

    A slip below SLIP_EPS is snapped to rolling (``lock_roll``), a speed below SPEED_EPS
    to rest, so that states are exact and transitions cannot repeat.
    """
    if motion[i] == POCKETED:
        return
    ux, uy = slip(vel, spin, i, R)
    if ux * ux + uy * uy > SLIP_EPS * SLIP_EPS:
        motion[i] = SLIDING
        return
    lock_roll(vel, spin, i, R)
    if vel[i, 0] ** 2 + vel[i, 1] ** 2 > SPEED_EPS * SPEED_EPS:
        motion[i] = ROLLING
        return
    vel[i, 0] = 0.0
    vel[i, 1] = 0.0
    spin[i, 0] = 0.0
    spin[i, 1] = 0.0
    if abs(spin[i, 2]) > SPIN_EPS:
        motion[i] = SPINNING
    else:
        spin[i, 2] = 0.0
        motion[i] = STATIONARY


@njit(nogil=True, cache=True)
def end_segment(vel, spin, motion, i, R) -> int:
    """Apply the transition that ends ball i's segment; returns the event kind code."""
    m = motion[i]
    if m == SLIDING:
        lock_roll(vel, spin, i, R)
        classify(vel, spin, motion, i, R)
        return 5
    if m == ROLLING:
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0
        classify(vel, spin, motion, i, R)
        return 6
    spin[i, 2] = 0.0
    motion[i] = STATIONARY
    return 7

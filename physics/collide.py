"""Impulse models for ball–ball and ball–cushion contacts (SPEC §2.4), compiled.

Both models apply a normal impulse with restitution, then a friction impulse in the
tangent plane of the contact: Coulomb friction opposing the instantaneous contact slip,
integrated over the impact in normal impulse until it is spent or the slip reaches zero
(``friction.slip_friction``, which also states why no contact can add energy).

The table is a rigid support: vertical components of linear impulses are absorbed by it
(balls never leave the cloth), only their moments act on the spin.  With I = 2/5 m R²:
- ball–ball at the equator: K = diag(7, 5)/m in the (horizontal tangent, vertical) basis,
  so the horizontal sticking impulse is m·|slip|/7 (SPEC §2.4), which yields throw.
- cushion nose at height h, contact angle θ with sin θ = (h − R)/R: the normal impulse
  P = (1 + e_c) m v_n / cos θ reverses the horizontal normal speed times e_c exactly;
  K = diag(7/2, 5/2 + sin²θ)/m in the (along-cushion, up-the-nose) basis.  Through the
  table's reaction the normal impulse also moves the up-the-nose slip (by sinθ cosθ/m per
  unit); it is applied first, whole, and friction then integrates over the slip it leaves,
  so the normal and friction parts each remove energy on their own.
All functions mutate rows of ``vel`` and ``spin`` in place.
"""

from __future__ import annotations

import math

from numba import njit

from .friction import slip_friction
from .params import (
    P_BB_MODEL,
    P_CUSH_MODEL,
    P_E_B,
    P_E_C,
    P_F_C,
    P_H,
    P_MASS,
    P_MU_B0,
    P_MU_B1,
    P_MU_B2,
    P_RADIUS,
)


@njit(nogil=True, cache=True, inline="always")
def pair_approach(pos, vel, i, j) -> float:
    """(v_i − v_j)·(r_j − r_i): positive while balls i and j close in (unnormalised).

    Detection and resolution both decide "approaching" with this one expression, so a
    contact the detector reports is always one the resolver acts on (no zero-time loops).
    """
    return (vel[i, 0] - vel[j, 0]) * (pos[j, 0] - pos[i, 0]) + (vel[i, 1] - vel[j, 1]) * (pos[j, 1] - pos[i, 1])


@njit(nogil=True, cache=True, inline="always")
def normal_speed(vel, i, nx, ny) -> float:
    """Speed of ball i towards a cushion or jaw lying in direction (nx, ny)."""
    return vel[i, 0] * nx + vel[i, 1] * ny


@njit(nogil=True, cache=True, inline="always")
def jaw_normal(pos, i, ox, oy):
    """Unit vector from ball i's centre towards a jaw centre (ox, oy)."""
    nx = ox - pos[i, 0]
    ny = oy - pos[i, 1]
    d = math.sqrt(nx * nx + ny * ny)
    return nx / d, ny / d


@njit(nogil=True, cache=True, inline="always")
def cushion_normal(cushions, s):
    """Unit vector from a ball towards cushion segment s (against its inward sign)."""
    sgn = cushions[s, 4]
    if cushions[s, 0] == 0.0:
        return -sgn, 0.0
    return 0.0, -sgn


@njit(nogil=True, cache=True)
def ball_ball(pos, vel, spin, i, j, prm) -> None:
    """Resolve the contact of touching balls i and j (i hits j along their line of centres)."""
    m = prm[P_MASS]
    approach = pair_approach(pos, vel, i, j)
    if approach <= 0.0:
        return
    nx = pos[j, 0] - pos[i, 0]
    ny = pos[j, 1] - pos[i, 1]
    d = math.sqrt(nx * nx + ny * ny)
    nx /= d
    ny /= d
    vn = approach / d
    jn = 0.5 * m * (1.0 + prm[P_E_B]) * vn  # normal impulse on j (−jn on i)
    vel[i, 0] -= jn / m * nx
    vel[i, 1] -= jn / m * ny
    vel[j, 0] += jn / m * nx
    vel[j, 1] += jn / m * ny
    if prm[P_BB_MODEL] == 0:
        pair_friction(pos, vel, spin, i, j, jn, prm)


@njit(nogil=True, cache=True)
def pair_friction(pos, vel, spin, i, j, jn, prm) -> None:
    """Friction of the touching balls i and j over an impact of normal impulse ``jn`` (N·s):
    the slip at the contact, μb at its speed, ``slip_friction`` over K = diag(7, 5)/m."""
    R = prm[P_RADIUS]
    m = prm[P_MASS]
    nx = pos[j, 0] - pos[i, 0]
    ny = pos[j, 1] - pos[i, 1]
    d = math.sqrt(nx * nx + ny * ny)
    nx /= d
    ny /= d
    # Contact slip of i relative to j; contact at +R n on i, −R n on j.
    # v + ω × r for r = ±R n (n horizontal): (ω × n) = (−ωz ny, ωz nx, ωx ny − ωy nx).
    tx = -ny  # horizontal tangent e1 = ẑ × n
    ty = nx
    wz = spin[i, 2] + spin[j, 2]
    wh = (spin[i, 0] + spin[j, 0]) * ny - (spin[i, 1] + spin[j, 1]) * nx
    sx = vel[i, 0] - vel[j, 0] - R * wz * ny
    sy = vel[i, 1] - vel[j, 1] + R * wz * nx
    s1 = sx * tx + sy * ty  # along e1
    s2 = R * wh  # along ẑ
    smag = math.sqrt(s1 * s1 + s2 * s2)
    mu = prm[P_MU_B0] + prm[P_MU_B1] * math.exp(-prm[P_MU_B2] * smag)
    f1, f2 = slip_friction(s1, s2, 7.0 / m, 5.0 / m, mu, jn)
    # Force F = f1 e1 + f2 ẑ on i at +R n, −F on j at −R n.
    vel[i, 0] += f1 * tx / m
    vel[i, 1] += f1 * ty / m
    vel[j, 0] -= f1 * tx / m
    vel[j, 1] -= f1 * ty / m
    # Δω = r × F / I with I = 0.4 m R²; r × e1 = R n × (ẑ × n) = R ẑ; r × ẑ = R (n × ẑ) = R (ny, −nx).
    k = R / (0.4 * m * R * R)
    for b, sgn in ((i, 1.0), (j, 1.0)):
        # for j both r and F flip sign, so r × F is the same as for i
        spin[b, 2] += sgn * k * f1
        spin[b, 0] += sgn * k * f2 * ny
        spin[b, 1] -= sgn * k * f2 * nx


@njit(nogil=True, cache=True)
def tandem(vel, spin, group, n) -> None:
    """Resolve a sustained (pressed, resting) contact: the n balls ``group[:n]`` held
    together continue with their mean velocity and mean horizontal spin, so their cloth
    slips, accelerations and segment ends coincide and they travel on in contact without
    further impacts among them.

    The closed-form motions have no term for a lasting contact force; a perfectly plastic,
    sticking contact is the closest closed-form stand-in.  It conserves linear momentum and
    the summed horizontal spin and, by convexity, never adds energy.  ωz (the spin about the
    vertical, which does not move a ball) is kept per ball.
    """
    for c in range(2):
        v = 0.0
        w = 0.0
        for k in range(n):
            v += vel[group[k], c]
            w += spin[group[k], c]
        v /= n
        w /= n
        for k in range(n):
            vel[group[k], c] = v
            spin[group[k], c] = w


@njit(nogil=True, cache=True)
def rail_stick(vel, spin, i, nx, ny) -> None:
    """Resolve a sustained (pressed, resting) contact of ball i with a cushion or jaw lying
    in direction (nx, ny): the rail holds the ball, so its normal velocity goes to zero and
    so does the part of its spin that drives the cloth slip into the rail
    (u·n = v·n − R ω·(ẑ × n)); the ball slides or rolls on along the rail.

    The stand-in for the rail's lasting reaction force, as ``tandem`` is for two balls:
    both projections remove energy, never add it.
    """
    vn = vel[i, 0] * nx + vel[i, 1] * ny
    vel[i, 0] -= vn * nx
    vel[i, 1] -= vn * ny
    wn = spin[i, 0] * nx + spin[i, 1] * ny
    spin[i, 0] = wn * nx
    spin[i, 1] = wn * ny


@njit(nogil=True, cache=True)
def cushion(vel, spin, i, nx, ny, prm) -> None:
    """Rebound of ball i from a cushion (or jaw) lying in the horizontal direction (nx, ny).

    (nx, ny) is the unit vector from the ball centre towards the cushion contact.
    """
    R = prm[P_RADIUS]
    m = prm[P_MASS]
    e = prm[P_E_C]
    vn = normal_speed(vel, i, nx, ny)
    if vn <= 0.0:
        return
    if prm[P_CUSH_MODEL] != 0:
        vel[i, 0] -= (1.0 + e) * vn * nx
        vel[i, 1] -= (1.0 + e) * vn * ny
        return
    sn = (prm[P_H] - R) / R
    cs = math.sqrt(1.0 - sn * sn)
    p = (1.0 + e) * m * vn / cs  # along −n_c; horizontal part p·cosθ
    vel[i, 0] -= p * cs / m * nx
    vel[i, 1] -= p * cs / m * ny
    # Contact point r_c = R (cs n + sn ẑ); slip s = v + ω × r_c, in basis
    # e1 = ẑ × n = (−ny, nx, 0), e2 = −sn n + cs ẑ.
    wx = spin[i, 0]
    wy = spin[i, 1]
    wz = spin[i, 2]
    rx = R * cs * nx
    ry = R * cs * ny
    rz = R * sn
    sx = vel[i, 0] + wy * rz - wz * ry
    sy = vel[i, 1] + wz * rx - wx * rz
    sz = wx * ry - wy * rx
    s1 = -sx * ny + sy * nx
    s2 = -sn * (sx * nx + sy * ny) + cs * sz
    if s1 == 0.0 and s2 == 0.0:
        return
    f1, f2 = slip_friction(s1, s2, 3.5 / m, (2.5 + sn * sn) / m, prm[P_F_C], p)
    fx = -f1 * ny - f2 * sn * nx
    fy = f1 * nx - f2 * sn * ny
    fz = f2 * cs
    vel[i, 0] += fx / m
    vel[i, 1] += fy / m
    inv_i = 1.0 / (0.4 * m * R * R)
    spin[i, 0] += inv_i * (ry * fz - rz * fy)
    spin[i, 1] += inv_i * (rz * fx - rx * fz)
    spin[i, 2] += inv_i * (rx * fy - ry * fx)

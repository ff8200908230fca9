"""Impacts among balls closer together than an impact lasts (a frozen rack), compiled.

Two balls stay in contact for ``Params.contact_time`` (≈ 0.2 ms).  A third ball lying
closer to them than the closing speed times that is hit while the first contact is still
loaded: the impacts overlap and are one event, not a sequence.  Resolving them pairwise,
one after the other, sends an impulse down a single path: in a rack the apex ball hits
one second-row ball a hair before the other, gives it ¾ of its energy along that line of
centres and only then deflects into the other, and the same happens row after row, so
nearly all the energy ends in one back ball (≈ 6.3 of 8 m/s, the rest below 0.7 m/s) and
fewer than four balls reach a cushion in one break in six.

``cluster_impact`` resolves such a cluster as one impact: every contact is a linear
spring–dashpot that never pulls, its duration about the contact time and its restitution
exactly e_b under the integration used here (``contact_law``: for a linear law both hold
at every speed), the balls' displacements during the impact are integrated with
symplectic Euler at contact_time/40 until no contact is loaded for a
whole contact time and no pair is about to meet, and the positions are left where they
were (the impact takes no time).  An impact of two balls with no third one that close
stays with ``collide.ball_ball``; this only runs for three or more (the cluster is
``events.linked_group`` of the pair, its gap the closing speed times the contact time).  Each contact's normal impulse then drives the
ball–ball friction of SPEC §2.4 (``collide.pair_friction``).

The integration moves the balls while it runs; at the positions they are put back to, a
pair whose contact ended because one ball slid past the other may still be closing.  Such
pairs are then parted pairwise by ``collide.ball_ball`` (``_part_closing_pairs``), so no
touching pair of the cluster closes when the event loop resumes.

Momentum is conserved exactly (pairwise equal and opposite forces).  The dashpot only
removes energy and the springs return what they store, so the integration error is the
only way energy could rise; if it did (never seen), the relative velocities are scaled
about the cluster's mean velocity to the energy before, and friction only removes energy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .collide import ball_ball, pair_approach, pair_friction
from .contact_law import MAX_CONTACT_TIMES, STEPS_PER_CONTACT, spring_ratio
from .events import TOUCH
from .params import P_BB_MODEL, P_CLUSTER_DAMPING, P_CONTACT_TIME, P_MASS, P_RADIUS

PART_SWEEPS = 4  # sweeps over the group's pairs per ball, at most, parting those still closing


@njit(nogil=True, cache=True, _nrt=True)
def cluster_impact(pos, vel, spin, group, n, prm) -> None:
    """Resolve the impact of the n balls ``group[:n]`` as one (module docstring).
    Mutates their rows of ``vel`` and ``spin``; positions are unchanged."""
    m = prm[P_MASS]
    R = prm[P_RADIUS]
    T = prm[P_CONTACT_TIME]
    mr = 0.5 * m  # reduced mass of two equal balls
    dt = T / STEPS_PER_CONTACT
    ratio = prm[P_CLUSTER_DAMPING]  # ĉ, calibrated to e_b (``contact_law``)
    damping = ratio * mr / T
    stiffness = spring_ratio(ratio) * mr / (T * T)
    x = np.empty((n, 2))
    v = np.empty((n, 2))
    for a in range(n):
        for c in range(2):
            x[a, c] = pos[group[a], c]
            v[a, c] = vel[group[a], c]
    e0 = 0.0
    for a in range(n):
        e0 += 0.5 * m * (v[a, 0] ** 2 + v[a, 1] ** 2)
    pn = np.zeros((n, n))
    force = np.empty((n, 2))
    quiet = 0
    for _ in range(MAX_CONTACT_TIMES * STEPS_PER_CONTACT):
        force[:, :] = 0.0
        loaded = False
        for a in range(n):
            for b in range(a + 1, n):
                dx = x[b, 0] - x[a, 0]
                dy = x[b, 1] - x[a, 1]
                d2 = dx * dx + dy * dy
                if d2 >= 4.0 * R * R:
                    continue
                d = math.sqrt(d2)
                nx = dx / d
                ny = dy / d
                closing = (v[a, 0] - v[b, 0]) * nx + (v[a, 1] - v[b, 1]) * ny
                f = stiffness * (2.0 * R - d) + damping * closing
                if f <= 0.0:
                    continue
                loaded = True
                force[a, 0] -= f * nx
                force[a, 1] -= f * ny
                force[b, 0] += f * nx
                force[b, 1] += f * ny
                pn[a, b] += f * dt
        for a in range(n):
            for c in range(2):
                v[a, c] += force[a, c] / m * dt
                x[a, c] += v[a, c] * dt
        quiet = 0 if loaded else quiet + 1
        if quiet >= STEPS_PER_CONTACT and not _about_to_meet(x, v, n, R, T):
            break
    _cap_energy(v, n, m, e0)
    for a in range(n):
        for c in range(2):
            vel[group[a], c] = v[a, c]
    if prm[P_BB_MODEL] == 0:
        for a in range(n):
            for b in range(a + 1, n):
                if pn[a, b] > 0.0:
                    pair_friction(pos, vel, spin, group[a], group[b], pn[a, b], prm)
    _part_closing_pairs(pos, vel, spin, group, n, prm)


@njit(nogil=True, cache=True)
def _part_closing_pairs(pos, vel, spin, group, n, prm) -> None:
    """Resolve pairwise (``collide.ball_ball``) every touching pair of the group still
    closing at the positions the impact leaves (its own: the integration moves the balls,
    and a contact that ended there because a ball slid past may still close here; left so,
    the event loop would meet it again at the same instant, impact after impact, until the
    stall backstop stops the shot).  Sweeps until none closes, at most ``PART_SWEEPS`` × n."""
    reach = (2.0 * prm[P_RADIUS] + TOUCH) ** 2
    for _ in range(PART_SWEEPS * n):
        parted = True
        for a in range(n):
            i = group[a]
            for b in range(a + 1, n):
                j = group[b]
                if ((pos[i, 0] - pos[j, 0]) ** 2 + (pos[i, 1] - pos[j, 1]) ** 2 <= reach
                        and pair_approach(pos, vel, i, j) > 0.0):
                    ball_ball(pos, vel, spin, i, j, prm)
                    parted = False
        if parted:
            return


@njit(nogil=True, cache=True)
def _about_to_meet(x, v, n, R, T) -> bool:
    """Some pair closes in and would touch within one contact time."""
    for a in range(n):
        for b in range(a + 1, n):
            dx = x[b, 0] - x[a, 0]
            dy = x[b, 1] - x[a, 1]
            d = math.sqrt(dx * dx + dy * dy)
            closing = ((v[a, 0] - v[b, 0]) * dx + (v[a, 1] - v[b, 1]) * dy) / d
            if closing > 0.0 and d - 2.0 * R < closing * T:
                return True
    return False


@njit(nogil=True, cache=True, _nrt=True)
def _cap_energy(v, n, m, e0) -> None:
    """Scale the velocities relative to their mean so the energy is at most e0."""
    e1 = 0.0
    mean = np.zeros(2)
    for a in range(n):
        e1 += 0.5 * m * (v[a, 0] ** 2 + v[a, 1] ** 2)
        mean[0] += v[a, 0] / n
        mean[1] += v[a, 1] / n
    if e1 <= e0:
        return
    e_mean = 0.5 * m * n * (mean[0] ** 2 + mean[1] ** 2)
    scale = math.sqrt(max(e0 - e_mean, 0.0) / (e1 - e_mean)) * (1.0 - 1e-15)
    for a in range(n):
        for c in range(2):
            v[a, c] = mean[c] + scale * (v[a, c] - mean[c])

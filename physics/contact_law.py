"""The contact law of a multi-ball impact (``cluster.cluster_impact``): a linear
spring–dashpot along each line of centres that never pulls, integrated with symplectic
Euler at contact_time / ``STEPS_PER_CONTACT``, its dashpot calibrated so that a pair's
contact rebounds at exactly e_b, as ``collide.ball_ball`` parts a pair.

In units of the contact time T and the pair's reduced mass m_r the law has one parameter,
the damping ratio ĉ = c T / m_r; the spring follows from it, k T² / m_r = π² + ĉ² / 4 (a
contact of duration T while the force may pull).  The law is linear and the cut at zero
force scale-free, so the restitution of a head-on contact is a function of ĉ alone, the
same at every speed and for every T and mass.  The textbook ĉ = −2 ln e holds for a force
that may pull and exact integration; with the pull cut and at T/40 it gives 0.9524 for
e = 0.95 (0.8124 for 0.8, 0.5577 for 0.5), so ``damping_ratio`` finds ĉ by bisection on the
discretised contact itself (once per e: ``Params.to_array`` carries it to the kernels).

The calibrated contact starts at a time step, as a cluster's first contact does; a later
contact of the same impact begins between steps, and its restitution then lies a little
below e (for e = 0.95: 0.9473–0.9500 over the starting phase; 0.8: 0.7913–0.8).
"""

from __future__ import annotations

import math
from functools import lru_cache

from numba import njit

STEPS_PER_CONTACT = 40
MAX_CONTACT_TIMES = 60  # an impact's integration stops after this many contact times at most
# The stiffer dashpot needs a stiffer spring (for a contact of T), and the cut at zero
# force then lets the balls part sooner: the restitution bottoms out at ĉ ≈ 18.24 (0.1610;
# a scan of ĉ at 0.01).  Params.e_ball below that is met by ``collide.ball_ball`` but not by
# a cluster, whose pairs then part at 0.1610.
MAX_DAMPING_RATIO = 18.24


@njit(nogil=True, cache=True, inline="always")
def spring_ratio(damping_ratio) -> float:
    """k T² / m_r of the spring whose contact with ``damping_ratio`` lasts T (unclipped)."""
    return math.pi ** 2 + 0.25 * damping_ratio ** 2


@njit(nogil=True, cache=True)
def pair_restitution(damping_ratio) -> float:
    """The restitution of one head-on contact of two balls under the law and integrator of
    ``cluster_impact``, in units of T, m_r and the closing speed."""
    k = spring_ratio(damping_ratio)
    dt = 1.0 / STEPS_PER_CONTACT
    overlap = 0.0
    closing = 1.0
    for _ in range(MAX_CONTACT_TIMES * STEPS_PER_CONTACT):
        f = k * overlap + damping_ratio * closing if overlap > 0.0 else 0.0
        if f > 0.0:
            closing -= f * dt
        overlap += closing * dt
        if overlap <= 0.0 and closing < 0.0:
            break
    return -closing


@lru_cache(maxsize=256)
def damping_ratio(e: float) -> float:
    """ĉ with ``pair_restitution(ĉ) = e`` (bisection to 1e-12 relative), for e in [0, 1].
    Where the undamped discretised contact already rebounds at or below e (e = 1): 0; below
    the law's least restitution (≈ 0.161): ``MAX_DAMPING_RATIO``, which gives it."""
    if not 0.0 <= e <= 1.0:
        raise ValueError(f"restitution must lie in [0, 1], got {e!r}")
    if pair_restitution(0.0) <= e:
        return 0.0
    if pair_restitution(MAX_DAMPING_RATIO) >= e:
        return MAX_DAMPING_RATIO
    lo, hi = 0.0, MAX_DAMPING_RATIO
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if pair_restitution(mid) > e:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)

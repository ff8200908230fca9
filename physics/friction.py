"""Coulomb friction integrated over an impact (SPEC §2.4), compiled.

At a contact whose tangent-plane inverse effective mass is K = diag(k1, k2) (the ball–ball
and cushion contacts in their natural bases), the friction impulse opposes the
*instantaneous* slip s throughout the impact.  In the normal impulse Pn as the clock,

    ds/dPn = −μ K ŝ,          ŝ = s / |s|,

until Pn reaches its total P (the slip keeps sliding) or s reaches 0 (the contact sticks
for the rest of the impact, as nothing else drives the tangential slip).

Closed-form path.  Dividing the two components, ds1/ds2 = (k1 s1)/(k2 s2): neither
component changes sign and, with w = s2/s2⁰ ∈ [0, 1] and a = k1/k2,

    s1 = s1⁰ w^a,   s2 = s2⁰ w,   μ k2 Pn(w) = ∫_w^1 √((s1⁰)² x^(2a−2) + (s2⁰)²) dx.

Both components reach 0 together, at the sticking impulse P* = Pn(0).  With a > 1 the slip
turns towards the axis of the smaller k (the vertical at a ball–ball contact), so the
friction impulse leans that way too — unlike the sticking impulse −K⁻¹s scaled down to
the Coulomb limit, which does not oppose the slip when k1 ≠ k2.

The one integral with no closed form is computed with an 8-node Gauss–Legendre rule after
the substitution x = y⁵ (the integrand becomes 5y⁴√(A y^(10(a−1)) + B), smooth at 0), and
Pn(w) = P is inverted by Newton's method in w started at w = 1; Pn(w) is concave and
decreasing, so the iterates decrease monotonically to the root (never past it).  Error:
≤ 1e-11 relative on the friction impulse (9e-14 measured) over random slips and
a ∈ [1, 1.4], against 64 panels of the same rule (tests/physics/test_friction.py); the
stick/slide decision is exact up to that tolerance.

Energy never rises.  The friction impulse is f = K⁻¹(s_end − s⁰), so the kinetic energy
changes by fᵀs⁰ + ½ fᵀKf = ½ Σ_i ((s_end,i)² − (s⁰_i)²) / k_i, and every |s_end,i| ≤ |s⁰_i|
(w ∈ [0, 1], w^a ≤ 1).  This holds for whatever w the quadrature and Newton return, so no
numerical error can add energy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_GX, _GW = np.polynomial.legendre.leggauss(8)
NEWTON_ITERATIONS = 60
NEWTON_RTOL = 1e-13


@njit(nogil=True, cache=True, inline="always")
def _slip_speed_at(w, a2, A, B) -> float:
    """√(A w^(2a−2) + B): |ds2/dw|-weighted slip speed along the path, per unit s2⁰ scale."""
    return math.sqrt(A * w**a2 + B) if w > 0.0 else math.sqrt(B)


@njit(nogil=True, cache=True)
def _path_integral(w_lo, w_hi, a2, A, B) -> float:
    """∫_{w_lo}^{w_hi} √(A x^(2a−2) + B) dx with x = y⁵ and 8-node Gauss–Legendre in y."""
    lo = w_lo**0.2
    hi = w_hi**0.2
    half = 0.5 * (hi - lo)
    mid = 0.5 * (hi + lo)
    acc = 0.0
    for k in range(_GX.shape[0]):
        y = mid + half * _GX[k]
        y4 = y * y * y * y
        acc += _GW[k] * 5.0 * y4 * math.sqrt(A * (y4 * y) ** a2 + B)
    return half * acc


@njit(nogil=True, cache=True)
def slip_friction(s1, s2, k1, k2, mu, p):
    """Friction impulse (f1, f2) of a contact with slip (s1, s2) (m/s), inverse effective
    mass diag(k1, k2) (1/kg), Coulomb coefficient mu and total normal impulse p (N·s),
    integrated as the module docstring states.  Pure: returns the impulse, mutates nothing.
    """
    if mu <= 0.0 or p <= 0.0 or (s1 == 0.0 and s2 == 0.0):
        return 0.0, 0.0
    swap = k1 < k2
    if swap:
        s1, s2, k1, k2 = s2, s1, k2, k1
    target = mu * k2 * p  # ∫ over the impact, in units of s2-slip
    if s2 == 0.0:  # the slip keeps its direction: constant-direction Coulomb
        d1 = min(abs(s1), mu * k1 * p)
        f1 = -math.copysign(d1, s1) / k1
        f2 = 0.0
    else:
        a = k1 / k2
        a2 = 2.0 * a - 2.0
        A = s1 * s1
        B = s2 * s2
        # P* lies between the integrand's bounds: max(|s2⁰|, |s1⁰|/a) ≤ μ k2 P* ≤ |s⁰|.
        full = math.sqrt(A + B)
        if target < max(math.sqrt(B), math.sqrt(A) / a):
            sticks = False
        else:
            sticks = target >= full or target >= _path_integral(0.0, 1.0, a2, A, B)
        if sticks:
            f1 = -s1 / k1  # sticks before the normal impulse is spent
            f2 = -s2 / k2
        else:
            w = 1.0
            done = 0.0  # ∫_w^1
            for _ in range(NEWTON_ITERATIONS):
                gap = target - done
                if gap <= NEWTON_RTOL * target:
                    break
                speed = full if w == 1.0 else _slip_speed_at(w, a2, A, B)
                w_new = max(w - gap / speed, 0.0)
                done += _path_integral(w_new, w, a2, A, B)
                w = w_new
            f1 = s1 * (w**a - 1.0) / k1
            f2 = s2 * (w - 1.0) / k2
    if swap:
        return f2, f1
    return f1, f2

"""Robust first-crossing times of low-degree polynomials (SPEC §2.3).

Every event time in the simulator is "the first t in [0, T] at which a distance function
f(t) = (polynomial of degree ≤ 4) enters f ≤ 0 while decreasing".  Instead of closed-form
quartic formulas (which lose roots near double roots), the real line is cut at the
critical points of f — found the same way one degree lower — so that f is monotone on
every piece; a sign change on a monotone piece is then solved by safeguarded Newton.
A grazing contact (near-double root) shows up as a critical point with f ≤ 0 and is
never missed; balls that just separated (f(0) ≈ 0, f increasing) are never re-hit at t=0.
All functions are scalar, allocation-free and compiled.
"""

from __future__ import annotations

import math

from numba import njit

INF = math.inf


@njit(nogil=True, cache=True)
def poly4(a4: float, a3: float, a2: float, a1: float, a0: float, t: float) -> float:
    return (((a4 * t + a3) * t + a2) * t + a1) * t + a0


@njit(nogil=True, cache=True)
def dpoly4(a4: float, a3: float, a2: float, a1: float, t: float) -> float:
    return ((4.0 * a4 * t + 3.0 * a3) * t + 2.0 * a2) * t + a1


@njit(nogil=True, cache=True)
def quadratic_roots(a: float, b: float, c: float, lo: float, hi: float):
    """Real roots of a t² + b t + c inside (lo, hi), sorted; returns (n, r1, r2).

    Uses the cancellation-free form q = -(b + sign(b)√disc)/2; a near-zero discriminant
    (relative 1e-12) is taken as a double root.  Degenerates to the linear case for a = 0.
    """
    r1 = INF
    r2 = INF
    if a == 0.0:
        if b == 0.0:
            return 0, INF, INF
        r1 = -c / b
    else:
        disc = b * b - 4.0 * a * c
        if disc < 0.0:
            if disc < -1e-12 * b * b:
                return 0, INF, INF
            disc = 0.0
        sq = math.sqrt(disc)
        q = -0.5 * (b + math.copysign(sq, b))
        if q == 0.0:
            r1 = 0.0
        else:
            r1 = q / a
            r2 = c / q
        if r2 < r1:
            r1, r2 = r2, r1
    n = 0
    o1 = INF
    o2 = INF
    if lo < r1 < hi:
        o1 = r1
        n = 1
    if r2 != r1 and lo < r2 < hi:
        if n == 0:
            o1 = r2
        else:
            o2 = r2
        n += 1
    return n, o1, o2


@njit(nogil=True, cache=True)
def bracket_root(a4, a3, a2, a1, a0, lo, hi, flo):
    """Root of f on [lo, hi] where f is monotone and changes sign; flo = f(lo) ≠ 0.

    Safeguarded Newton (bisection whenever Newton leaves the bracket).  Converges to
    ~1e-15 relative; returns the last iterate.
    """
    pos = flo > 0.0
    t = lo
    for _ in range(100):
        ft = poly4(a4, a3, a2, a1, a0, t)
        if ft == 0.0:
            return t
        if (ft > 0.0) == pos:
            lo = t
        else:
            hi = t
        d = dpoly4(a4, a3, a2, a1, t)
        tn = t - ft / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo <= tn <= hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-15 * abs(t) + 1e-300 or hi - lo <= 1e-15 * abs(hi):
            return tn
        t = tn
    return t


@njit(nogil=True, cache=True)
def _cubic_roots(b3, b2, b1, b0, T):
    """Sign-changing roots of g = b3 t³ + b2 t² + b1 t + b0 in (0, T), sorted (up to 3)."""
    nq, q1, q2 = quadratic_roots(3.0 * b3, 2.0 * b2, b1, 0.0, T)
    out1 = INF
    out2 = INF
    out3 = INF
    n = 0
    lo = 0.0
    glo = b0
    for k in range(nq + 1):
        hi = T
        if k < nq:
            hi = q1 if k == 0 else q2
        ghi = poly4(0.0, b3, b2, b1, b0, hi)
        r = INF
        if glo != 0.0 and (ghi == 0.0 or (ghi > 0.0) != (glo > 0.0)):
            r = bracket_root(0.0, b3, b2, b1, b0, lo, hi, glo) if ghi != 0.0 else hi
        if r < T and r > 0.0:
            if n == 0:
                out1 = r
            elif n == 1:
                out2 = r
            else:
                out3 = r
            n += 1
        lo = hi
        glo = ghi
    return n, out1, out2, out3


@njit(nogil=True, cache=True)
def first_entry(a4: float, a3: float, a2: float, a1: float, a0: float, T: float) -> float:
    """Smallest t in [0, T] at which f(t) = Σ a_k t^k enters f ≤ 0 while decreasing.

    Contract: f is a distance-type function (f > 0 apart, f ≤ 0 in contact).  If f(0) ≤ 0
    and f decreases from 0 the answer is 0 (touching and approaching); if f(0) ≤ 0 but f
    increases (just separated) the contact at 0 is ignored.  Returns INF when there is
    none.  Every degree (leading coefficients zero) is handled.
    """
    nc, c1, c2, c3 = _cubic_roots(4.0 * a4, 3.0 * a3, 2.0 * a2, a1, T)
    lo = 0.0
    flo = a0
    for k in range(nc + 1):
        if k == nc:
            hi = T
        elif k == 0:
            hi = c1
        elif k == 1:
            hi = c2
        else:
            hi = c3
        fhi = poly4(a4, a3, a2, a1, a0, hi)
        if flo <= 0.0:
            if fhi < flo:
                return lo
        elif fhi <= 0.0:
            if fhi == 0.0:
                return hi
            return bracket_root(a4, a3, a2, a1, a0, lo, hi, flo)
        lo = hi
        flo = fhi
    return INF

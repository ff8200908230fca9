"""Laws of the impact friction integrator (physics.friction, SPEC §2.4)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from physics.friction import slip_friction


def stick_impulse(s1, s2, k1, k2, mu):
    """Normal impulse at which the slip reaches zero, by a fine composite rule."""
    return path_integral(0.0, 1.0, s1, s2, k1 / k2) / (mu * k2)


def path_integral(lo, hi, s1, s2, a, panels=64):
    """∫_lo^hi √(s1² x^(2a−2) + s2²) dx, x = y⁵, 64 panels of 8-node Gauss in y."""
    gx, gw = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(lo**0.2, hi**0.2, panels + 1)
    total = 0.0
    for y0, y1 in itertools.pairwise(edges):
        y = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * gx
        total += 0.5 * (y1 - y0) * np.sum(gw * 5 * y**4 * np.sqrt(s1**2 * y ** (10 * (a - 1)) + s2**2))
    return total


def reference(s1, s2, k1, k2, mu, p):
    """Friction impulse from the closed-form path, w found by bisection (k1 ≥ k2)."""
    a = k1 / k2
    if p >= stick_impulse(s1, s2, k1, k2, mu):
        return -s1 / k1, -s2 / k2
    lo, hi = 0.0, 1.0
    for _ in range(80):
        w = 0.5 * (lo + hi)
        if path_integral(w, 1.0, s1, s2, a) > mu * k2 * p:
            lo = w
        else:
            hi = w
    w = 0.5 * (lo + hi)
    return s1 * (w**a - 1) / k1, s2 * (w - 1) / k2


def brute_force(s1, s2, k1, k2, mu, p, steps=200_000):
    """Explicit Euler in Pn with tiny steps: the ODE ds/dPn = −μ K ŝ as written."""
    f = np.zeros(2)
    s = np.array([s1, s2], float)
    k = np.array([k1, k2])
    dp = p / steps
    for _ in range(steps):
        r = math.hypot(*s)
        df = -mu * dp * s / r
        if np.all(np.abs(k * df) >= np.abs(s)):
            return f - s / k
        s += k * df
        f += df
    return f


def random_cases(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        k2 = 1.0
        a = rng.uniform(1.0, 1.4)
        s1, s2 = rng.normal(0, 1, 2) * 10.0 ** rng.uniform(-3, 0.5)
        mu = rng.uniform(0.01, 0.3)
        p = rng.uniform(0.01, 1.5) * stick_impulse(s1, s2, a * k2, k2, mu)
        yield s1, s2, a * k2, k2, mu, p


def test_matches_the_closed_form_path_to_1e_11():
    worst = 0.0
    for s1, s2, k1, k2, mu, p in random_cases(300):
        got = np.array(slip_friction(s1, s2, k1, k2, mu, p))
        want = np.array(reference(s1, s2, k1, k2, mu, p))
        worst = max(worst, np.linalg.norm(got - want) / np.linalg.norm(want))
    assert worst <= 1e-11


@pytest.mark.parametrize("s1, s2", [(0.25, -0.433), (0.7, 0.1), (-0.02, 0.9)])
def test_matches_a_brute_force_integration_of_the_ode(s1, s2):
    mu, p = 0.07, 0.3
    got = np.array(slip_friction(s1, s2, 7.0, 5.0, mu, p))
    want = brute_force(s1, s2, 7.0, 5.0, mu, p)
    assert np.allclose(got, want, rtol=1e-4, atol=1e-8)


def test_sticks_exactly_once_the_normal_impulse_suffices():
    s1, s2, k1, k2, mu = 0.3, -0.2, 7.0, 5.0, 0.1
    p = 1.000001 * stick_impulse(s1, s2, k1, k2, mu)
    assert slip_friction(s1, s2, k1, k2, mu, p) == (-s1 / k1, -s2 / k2)


def test_never_adds_energy_and_never_reverses_a_slip_component():
    for s1, s2, k1, k2, mu, p in random_cases(300, seed=1):
        f1, f2 = slip_friction(s1, s2, k1, k2, mu, p)
        e1, e2 = s1 + k1 * f1, s2 + k2 * f2  # slip after the impact
        assert -1e-12 <= e1 / s1 <= 1.0  # (rounding of s + K f at sticking)
        assert -1e-12 <= e2 / s2 <= 1.0
        # kinetic energy change fᵀs + ½ fᵀKf
        assert f1 * s1 + f2 * s2 + 0.5 * (k1 * f1 * f1 + k2 * f2 * f2) <= 1e-15 * (s1 * s1 + s2 * s2)


def test_isotropic_contact_pushes_straight_against_the_slip():
    s1, s2, mu, p = 0.3, -0.4, 0.05, 0.5
    f1, f2 = slip_friction(s1, s2, 3.0, 3.0, mu, p)
    assert math.hypot(f1, f2) == pytest.approx(mu * p, rel=1e-12)
    assert f1 * s2 - f2 * s1 == pytest.approx(0.0, abs=1e-15)


def test_anisotropic_friction_leans_to_the_soft_axis():
    """With k1 > k2 the slip turns towards axis 2 during the impact, so the impulse has a
    smaller axis-1 share than −ŝ (the old scaled-sticking impulse had a smaller one still)."""
    s1, s2, mu, p = 0.25, -0.433, 0.0727, 0.4
    f1, f2 = slip_friction(s1, s2, 7.0, 5.0, mu, p)
    constant_direction = mu * p * s1 / math.hypot(s1, s2)
    scaled_stick = mu * p * (s1 / 7) / math.hypot(s1 / 7, s2 / 5)
    assert scaled_stick < -f1 < constant_direction
    assert 0.99 * mu * p < math.hypot(f1, f2) < mu * p  # slides throughout, turning


def test_no_friction_without_slip_or_impulse():
    assert slip_friction(0.0, 0.0, 7.0, 5.0, 0.1, 1.0) == (0.0, 0.0)
    assert slip_friction(0.3, 0.2, 7.0, 5.0, 0.0, 1.0) == (0.0, 0.0)
    assert slip_friction(0.3, 0.2, 7.0, 5.0, 0.1, 0.0) == (0.0, 0.0)

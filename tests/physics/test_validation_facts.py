"""SPEC §2.7: closed-form facts a correct simulator satisfies, one test each."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import BallBallModel, CushionModel, Params, Stroke, Table, TableState, simulate
from physics.collide import ball_ball

TABLE = Table.preset("8ft")
P = Params()
R, G = P.radius, P.g
REL = 1e-6


def rel_close(a: float, b: float, tol: float = REL) -> bool:
    return abs(a - b) <= tol * max(abs(b), 1e-12)


def events_of(res, kind):
    return [e for e in res.events if e.kind == kind]


def state_at(res, event) -> np.ndarray:
    """Recorded (16, 8) state right after an event: x, y, vx, vy, wx, wy, wz, motion."""
    _rec_t, rec_state, _ = res._rec
    return rec_state[res.events.index(event)]


@pytest.mark.parametrize("v0", [0.5, 1.0, 3.0])
def test_1_centre_hit_slides_for_2v_over_7mug_then_rolls_at_five_sevenths(v0):
    start = np.array([0.4, 0.5])
    res = simulate(TABLE, TableState.from_positions({0: tuple(start)}), Stroke(0.0, P.mass * v0), record=True)
    roll = events_of(res, "slide-roll")[0]
    assert rel_close(roll.time, 2 * v0 / (7 * P.mu_slide * G))
    s = state_at(res, roll)
    assert rel_close(s[0, 2], 5 / 7 * v0)
    assert rel_close(s[0, 0] - start[0], 12 * v0**2 / (49 * P.mu_slide * G))


@pytest.mark.parametrize("v0", [0.3, 0.55])  # stops before the far cushion
def test_2_rolling_ball_stops_after_v_over_mur_g_and_v2_over_2mur_g(v0):
    start = np.array([0.3, 0.5])
    res = simulate(TABLE, TableState.from_positions({0: tuple(start)}), Stroke(0.0, P.mass * v0, top=0.4), record=True)
    stop = events_of(res, "roll-stop")[0]
    assert rel_close(stop.time, v0 / (P.mu_roll * G))
    assert rel_close(res.final.positions[0, 0] - start[0], v0**2 / (2 * P.mu_roll * G))


def test_3_top_offset_two_fifths_is_natural_roll_at_once():
    res = simulate(TABLE, TableState.from_positions({0: (0.3, 0.5)}), Stroke(0.7, 0.1, top=0.4), record=True)
    assert res.events[1].kind == "cushion"  # no slide-roll transition before the first cushion
    s = state_at(res, res.events[0])
    assert s[0, 7] == 3  # rolling
    v = s[0, 2:4]
    w = s[0, 4:6]
    assert np.allclose([w[0], w[1]], [-v[1] / R, v[0] / R], rtol=1e-12)


def stun_pair(cut: float, gap: float = 1e-10):
    """Object ball at the centre; cue ball touching it (plus gap) along −n, n at angle 0."""
    obj = np.array([1.2, 0.55])
    cue = obj - np.array([2 * R + gap, 0.0])
    return TableState.from_positions({0: tuple(cue), 1: tuple(obj)}), cut


@pytest.mark.parametrize("e", [1.0, 0.95, 0.8])
def test_4_head_on_stun_frictionless_splits_speed_by_restitution(e):
    state, _ = stun_pair(0.0)
    prm = P.replace(ball_ball=BallBallModel.FRICTIONLESS, e_ball=e)
    v = 1.5
    res = simulate(TABLE, state, Stroke(0.0, P.mass * v), prm, record=True)
    s = state_at(res, events_of(res, "ball")[0])
    assert rel_close(s[0, 2], (1 - e) / 2 * v, 1e-6) or abs(s[0, 2]) < 1e-8
    assert rel_close(s[1, 2], (1 + e) / 2 * v)


@pytest.mark.parametrize("cut_deg", [10.0, 30.0, 55.0])
def test_5_stun_cut_elastic_frictionless_separates_at_90_degrees(cut_deg):
    state, _ = stun_pair(0.0, gap=1e-9)
    prm = P.replace(ball_ball=BallBallModel.FRICTIONLESS, e_ball=1.0)
    # Aim so that the contact normal (the line of centres) makes cut_deg with the stroke.
    res = simulate(TABLE, state, Stroke(math.radians(cut_deg), 0.17), prm, record=True)
    s = state_at(res, events_of(res, "ball")[0])
    v0, v1 = s[0, 2:4], s[1, 2:4]
    cos = v0 @ v1 / (np.linalg.norm(v0) * np.linalg.norm(v1))
    assert abs(cos) < 1e-6


@pytest.mark.parametrize("phi_deg", [10.0, 28.0, 45.0, 60.0])
def test_6_rolling_cut_thirty_degree_rule(phi_deg):
    phi = math.radians(phi_deg)
    obj = np.array([1.4, 0.55])
    # Cue ball rolling along +x; offset so the line of centres at contact makes phi with x.
    cue = obj - np.array([0.5, 2 * R * math.sin(phi)])
    prm = P.replace(ball_ball=BallBallModel.FRICTIONLESS, e_ball=1.0)
    res = simulate(TABLE, TableState.from_positions({0: tuple(cue), 1: tuple(obj)}), Stroke(0.0, 0.17, top=0.4), prm, record=True)
    hit = events_of(res, "ball")[0]
    after = next(e for e in events_of(res, "slide-roll") if e.balls == (0,) and e.time > hit.time)
    v = state_at(res, after)[0, 2:4]
    theta = math.atan2(abs(v[1]), v[0])
    expected = math.atan(math.sin(phi) * math.cos(phi) / (math.sin(phi) ** 2 + 0.4))
    assert rel_close(theta, expected, 1e-6)


def test_6b_thirty_degree_rule_peaks_near_28_degrees():
    phis = np.radians(np.arange(1.0, 89.0, 0.5))
    theta = np.degrees(np.arctan(np.sin(phis) * np.cos(phis) / (np.sin(phis) ** 2 + 0.4)))
    assert abs(theta.max() - 33.7) < 0.1
    assert abs(np.degrees(phis[theta.argmax()]) - 28) < 1.5


@pytest.mark.parametrize("phi_deg, v", [(15.0, 1.0), (30.0, 1.0), (45.0, 2.0), (5.0, 0.5)])
def test_7_stun_cut_throw(phi_deg, v):
    state, _ = stun_pair(0.0, gap=1e-10)
    phi = math.radians(phi_deg)
    res = simulate(TABLE, state, Stroke(phi, P.mass * v), record=True)
    hit = events_of(res, "ball")[0]
    s = state_at(res, hit)
    rec_before = res._rec[1][res.events.index(hit) - 1]
    n = s[1, :2] - s[0, :2]
    n /= np.linalg.norm(n)
    vo = s[1, 2:4]
    throw = math.atan2(abs(n[0] * vo[1] - n[1] * vo[0]), n @ vo)
    # Slip speed at contact: the cue ball's tangential speed (no spin at impact, a stun).
    vc = rec_before[0, 2:4]
    slip = abs(n[0] * vc[1] - n[1] * vc[0])
    mu = P.mu_ball[0] + P.mu_ball[1] * math.exp(-P.mu_ball[2] * slip)
    tan_phi = abs(n[0] * vc[1] - n[1] * vc[0]) / (n @ vc)
    expected = math.atan(min(mu, 2 * tan_phi / (7 * (1 + P.e_ball))))
    assert rel_close(throw, expected, 1e-6)


def test_7b_throw_is_about_2_25_degrees_at_15_degrees_and_1_mps():
    phi = math.radians(15)
    mu = P.mu_ball[0] + P.mu_ball[1] * math.exp(-P.mu_ball[2] * math.sin(phi))
    throw = math.degrees(math.atan(min(mu, 2 * math.tan(phi) / (7 * 1.95))))
    assert abs(throw - 2.25) < 0.01


def random_contact(rng):
    pos = np.zeros((16, 2))
    a = rng.uniform(0, 2 * np.pi)
    pos[1] = (2 * R * math.cos(a), 2 * R * math.sin(a))
    vel = rng.normal(0, 1.0, (16, 2))
    spin = rng.normal(0, 40.0, (16, 3))
    # make ball 0 approach ball 1
    n = pos[1] / np.linalg.norm(pos[1])
    vel[0] += n * (abs(rng.normal(0, 1)) + 0.01 + max(0.0, (vel[1] - vel[0]) @ n))
    return pos, vel, spin


@pytest.mark.parametrize("model", [BallBallModel.FRICTIONAL, BallBallModel.FRICTIONLESS])
def test_8_ball_ball_impulse_conserves_momentum_and_never_adds_energy(model):
    rng = np.random.default_rng(8)
    prm = P.replace(ball_ball=model).to_array()
    inertia = 0.4 * P.mass * R**2
    for _ in range(2000):
        pos, vel, spin = random_contact(rng)
        p0 = vel[0] + vel[1]
        e0 = 0.5 * P.mass * (vel[:2] ** 2).sum() + 0.5 * inertia * (spin[:2] ** 2).sum()
        ball_ball(pos, vel, spin, 0, 1, prm)
        e1 = 0.5 * P.mass * (vel[:2] ** 2).sum() + 0.5 * inertia * (spin[:2] ** 2).sum()
        assert np.allclose(vel[0] + vel[1], p0, rtol=0, atol=1e-12)
        assert e1 <= e0 * (1 + 1e-12)


def test_8b_energy_never_rises_at_any_event_of_a_break():
    from physics import break_stroke, rack

    for seed in range(20):
        state = rack(TABLE, seed=seed)
        res = simulate(TABLE, state, break_stroke(TABLE, state))
        assert res.violations[2] <= 1e-12, seed


def mirror_y(state: TableState) -> TableState:
    pos = state.positions.copy()
    pos[:, 1] = TABLE.width - pos[:, 1]
    return TableState(pos)


POCKET_MIRROR_Y = {0: 5, 1: 4, 2: 3, 3: 2, 4: 1, 5: 0}


def test_9_mirror_symmetry_and_bitwise_repeatability():
    from physics import break_stroke, rack

    state = TableState.from_positions({0: (0.5, 0.3), 3: (1.3, 0.45), 11: (1.7, 0.8), 8: (1.0, 0.9)})
    for angle, side, top in [(0.15, 0.2, 0.1), (0.9, -0.3, -0.3), (-2.5, 0.0, 0.4)]:
        stroke = Stroke(angle, 0.5, side, top)
        a = simulate(TABLE, state, stroke)
        b = simulate(TABLE, mirror_y(state), Stroke(-angle, 0.5, -side, top))
        assert [(ball, POCKET_MIRROR_Y[p]) for ball, p in a.pocketed] == b.pocketed
        assert np.allclose(mirror_y(a.final).positions, b.final.positions, atol=1e-9, equal_nan=True)
    state = rack(TABLE, seed=3)
    one = simulate(TABLE, state, break_stroke(TABLE, state))
    two = simulate(TABLE, state, break_stroke(TABLE, state))
    assert one.final.positions.tobytes() == two.final.positions.tobytes()


@pytest.mark.parametrize(
    "prm",
    [P.replace(cushion=CushionModel.FRICTIONLESS), P.replace(f_cushion=0.0)],
    ids=["frictionless-model", "nose-impulse-without-friction"],
)
@pytest.mark.parametrize("incidence_deg", [0.0, 30.0, 60.0])
def test_10_frictionless_cushion_reflects_with_restitution(prm, incidence_deg):
    gap = 1e-9
    start = (1.0, R + gap)  # just above the bottom cushion, no time to pick up spin
    a = math.radians(incidence_deg)
    v = 1.0
    angle = -math.pi / 2 + a  # towards the bottom cushion, incidence a from the normal
    res = simulate(TABLE, TableState.from_positions({0: start}), Stroke(angle, P.mass * v), prm, record=True)
    hit = events_of(res, "cushion")[0]
    s = state_at(res, hit)
    vx, vy = s[0, 2], s[0, 3]
    assert rel_close(vy, prm.e_cushion * v * math.cos(a), 1e-6)
    assert abs(vx - v * math.sin(a)) <= 1e-6 * v


def contact_throw(cut_deg: float, v: float, top: float = 0.0, side: float = 0.0) -> float:
    """Throw (degrees) of a resting object ball hit by a cue ball at speed v along +x whose
    spin is what SPEC §2.5's stroke offsets (side, top) give at that speed; the line of
    centres makes cut_deg with +x.  Measured at the contact kernel, so v is the speed at
    contact (no cloth travel before it)."""
    phi = math.radians(cut_deg)
    pos, vel, spin = np.zeros((16, 2)), np.zeros((16, 2)), np.zeros((16, 3))
    n = np.array([math.cos(phi), math.sin(phi)])
    pos[1] = 2 * R * n
    vel[0] = (v, 0.0)
    spin[0] = (0.0, 2.5 * v * top / R, 2.5 * v * side / R)  # ω = (5v/2R)(b ẑ×x̂ + a ẑ)
    ball_ball(pos, vel, spin, 0, 1, P.to_array())
    vo = vel[1]
    return math.degrees(math.atan2(n[0] * vo[1] - n[1] * vo[0], n @ vo))


@pytest.mark.parametrize(
    "cut_deg, v, top, throw_deg",
    [(30.0, 0.5, 0.4, 1.97), (45.0, 0.5, 0.4, 2.86), (30.0, 1.0, 0.4, 1.29), (20.0, 1.0, -0.4, 0.87), (30.0, 0.5, 0.0, 4.84)],
    ids=["30deg-0.5-rolling", "45deg-0.5-rolling", "30deg-1.0-rolling", "20deg-1.0-draw", "30deg-0.5-stun"],
)
def test_11_throw_with_top_and_bottom_spin(cut_deg, v, top, throw_deg):
    """SPEC §2.7 fact 11.  A rolling (top = 0.4) or drawing (−0.4) cue ball adds a vertical
    slip ∓v cos φ to the horizontal v sin φ; friction opposing the turning slip throughout
    the impact (SPEC §2.4) throws less than a stun shot, which sticks at 30°, 0.5 m/s.
    The object ball is thrown away from the cut side (negative angle for a positive cut)."""
    assert abs(contact_throw(cut_deg, v, top)) == pytest.approx(throw_deg, rel=0.03)
    assert contact_throw(cut_deg, v, top) < 0


@pytest.mark.parametrize("cut_deg, v", [(15.0, 1.0), (30.0, 0.5), (45.0, 2.0)])
def test_11b_outside_english_at_the_gearing_amount_gives_no_throw(cut_deg, v):
    """The cue ball's contact point slides across the object ball at v sin φ (along
    ẑ × n, against it); outside english ωz = v sin φ / R (side offset a = 0.4 sin φ,
    SPEC §2.5) turns it back at R ωz: there is no slip, so no friction and no throw."""
    side = 0.4 * math.sin(math.radians(cut_deg))
    assert abs(contact_throw(cut_deg, v, side=side)) < 1e-12
    assert abs(contact_throw(cut_deg, v)) > 1.0  # without it, a degree or more


@pytest.mark.parametrize("incidence_deg", [30.0, 45.0, 60.0])
def test_10b_running_english_rebounds_wider(incidence_deg):
    """A stun ball (no horizontal spin) meets the cushion nose (height h, sin θ = (h − R)/R)
    at incidence β from the normal, speed v.  The normal impulse reverses the horizontal
    normal speed times e_c and leaves the up-the-nose slip s2 = e_c sin θ v cos β.  Running
    english at the gearing amount, ωz = −v sin β / (R cos θ), zeroes the along-cushion slip,
    so friction acts along the nose only; with f_c = 0.2 it sticks (s2 needs the impulse
    m s2 / (5/2 + sin²θ), well under f_c P).  Its horizontal part pulls the ball back by
    e_c v cos β sin²θ / (5/2 + sin²θ), the along-cushion speed is untouched, and

        tan β' = tan β (5/2 + sin²θ) / (5/2 · e_c)       (β' = 50.45° at β = 45°).

    Without spin the along-cushion slip v sin β is resisted too.  Where the contact sticks
    (β = 30°, 45°) the along-cushion speed drops to 5/7 of itself (K11 = 7/2m) and

        tan β' = (5/7) tan β (5/2 + sin²θ) / (5/2 · e_c)  (26.53°, 40.85°);

    at 60° it slides throughout and the model leaves at 58.33°.  English: 34.96°, 50.45°,
    64.5° — wider than the incidence and than without spin.
    """
    from physics.collide import cushion

    beta = math.radians(incidence_deg)
    sn = (P.nose_height - R) / R
    cs = math.sqrt(1 - sn * sn)
    out = {}
    for english in (False, True):
        vel, spin = np.zeros((16, 2)), np.zeros((16, 3))
        vel[0] = (math.sin(beta), -math.cos(beta))  # towards the bottom cushion, n = −ŷ
        if english:
            # e1 = ẑ × n = (1, 0): along-cushion slip vt + ωz R cos θ
            spin[0, 2] = -math.sin(beta) / (R * cs)
        cushion(vel, spin, 0, 0.0, -1.0, P.to_array())
        out[english] = math.degrees(math.atan2(vel[0, 0], vel[0, 1]))
    gain = (2.5 + sn * sn) / (2.5 * P.e_cushion)
    assert out[True] == pytest.approx(math.degrees(math.atan(math.tan(beta) * gain)), rel=1e-9)
    assert out[True] > incidence_deg > out[False]
    if incidence_deg < 50.0:
        assert out[False] == pytest.approx(math.degrees(math.atan(5 / 7 * math.tan(beta) * gain)), rel=1e-9)
    else:
        assert out[False] == pytest.approx(58.33, abs=0.01)

"""The allowed angular deviation (SPEC §4): the simulated AAD against a brute-force scan,
against the geometric estimate where they should agree (clean shots) and where they must
not (throw, jaws, partial blocking), its laws, the impulse windows of eq. (10), batching."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import replace

import numpy as np
import pytest

from physics import (
    DEFAULT_PARAMS,
    BallBallModel,
    Stroke,
    Table,
    TableState,
    simulate,
    simulate_batch,
    validate_state,
)
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT, PlayerSkill, noisy_strokes
from planner.shots.candidates import candidate_shots, shot_layout, wrap_angle
from planner.shots.geometric_aad import (
    AAD_TOL,
    ARRIVE_SPEED,
    JAW_OVERLAP,
    blocked_throughout,
    default_impulse,
    geometric_aad,
    throw_angle,
)
from planner.shots.pot_set import POT_SET_TOL, PsBySigma, matched_noise, pot_set_probability
from planner.shots.probability import MATCHED_SIGMA_RANGE, matching_sigma
from planner.shots.simulated_aad import corridor_states, pot_mask, simulated_aad

TABLE = Table.preset("8ft")
R = DEFAULT_PARAMS.radius
MOUTHS = TABLE.geometry(R).mouths[:, :2]
FRICTIONLESS = DEFAULT_PARAMS.replace(ball_ball=BallBallModel.FRICTIONLESS)
CLEAN_EDGE_SHARE = 0.08  # clean shots: each geometric edge within 8 % of the AAD width


def state_of(balls) -> TableState:
    state = TableState.from_positions(balls)
    validate_state(TABLE, state)
    return state


def one(balls, target, pocket, params=DEFAULT_PARAMS, **kw):
    """(state, candidates, row, simulated AAD of that row alone)."""
    state = state_of(balls)
    cands = candidate_shots(TABLE, state, [target], params)
    (k,) = np.flatnonzero(cands.pocket == pocket)
    res = simulated_aad(TABLE, state, cands, params, rows=np.array([k]), **kw)
    return state, cands, int(k), res


def layout(pocket, d2, cut_deg, d1, approach_deg=None):
    approach = None if approach_deg is None else math.radians(approach_deg)
    cue, obj = shot_layout(TABLE, pocket, d2, math.radians(cut_deg), d1, approach)
    return {0: cue, 1: obj}


def pots(state, cands, k, angles, impulse, params=DEFAULT_PARAMS):
    strokes = np.zeros((len(angles), 4))
    strokes[:, 0], strokes[:, 1] = angles, impulse
    batch = simulate_batch(TABLE, state, strokes, params)
    n = len(angles)
    return pot_mask(batch, np.full(n, cands.ball[k]), np.full(n, cands.pocket[k]), np.full(n, cands.first_ball[k]))


CLEAN = {
    "straight side": ({0: (MOUTHS[4, 0], MOUTHS[4, 1] - 0.8), 1: (MOUTHS[4, 0], MOUTHS[4, 1] - 0.3)}, 4),
    "straight corner": (layout(3, 0.45, 0.0, 0.6, approach_deg=45), 3),
    "30° cut corner": (layout(3, 0.45, 30.0, 0.65, approach_deg=45), 3),
}


def test_simulated_aad_matches_a_brute_force_scan():
    balls, pocket = CLEAN["30° cut corner"]
    state, cands, k, res = one(balls, 1, pocket)
    step = 5e-5
    angles = cands.aim_angle[k] + np.arange(-0.012, 0.012 + step / 2, step)
    ok = pots(state, cands, k, angles, res.impulse[k])
    inside = angles[ok]
    # The pot set is one interval here, and the bisection found its edges.
    assert ok[np.searchsorted(angles, inside[0]):np.searchsorted(angles, inside[-1]) + 1].all()
    assert abs(res.theta_l[k] - inside[0]) <= step + AAD_TOL
    assert abs(res.theta_u[k] - inside[-1]) <= step + AAD_TOL
    assert res.theta_m[k] == pytest.approx(0.5 * (res.theta_l[k] + res.theta_u[k]), abs=1e-15)
    # Reported bounds pot; a step of 2·tol beyond them does not.
    edge = np.array([res.theta_l[k], res.theta_u[k], res.theta_l[k] - 2 * AAD_TOL, res.theta_u[k] + 2 * AAD_TOL])
    np.testing.assert_array_equal(pots(state, cands, k, edge, res.impulse[k]), [True, True, False, False])


@pytest.mark.parametrize("params", [DEFAULT_PARAMS, FRICTIONLESS], ids=["frictional", "frictionless"])
@pytest.mark.parametrize("name", list(CLEAN))
def test_geometric_and_simulated_agree_on_clean_shots(name, params):
    balls, pocket = CLEAN[name]
    _, cands, k, res = one(balls, 1, pocket, params)
    lo, hi, aim = geometric_aad(TABLE, cands, params, res.impulse)
    width = res.width[k]
    assert width > 0.005
    assert abs(lo[k] - res.theta_l[k]) <= CLEAN_EDGE_SHARE * width
    assert abs(hi[k] - res.theta_u[k]) <= CLEAN_EDGE_SHARE * width
    assert abs(aim[k] - res.theta_m[k]) <= 0.02 * width
    # The search started from the geometric aim, and the estimate seeded it.
    assert res.aim_pots[k]
    assert res.geo_l[k] == lo[k] and res.geo_u[k] == hi[k]


def test_throw_moves_the_aad_and_the_geometric_estimate_follows_only_with_throw():
    balls, pocket = CLEAN["30° cut corner"]
    _, cands, k, sim = one(balls, 1, pocket)
    _, _, _, sim0 = one(balls, 1, pocket, FRICTIONLESS, impulse=sim.impulse[k])
    _, _, aim_throw = geometric_aad(TABLE, cands, DEFAULT_PARAMS, sim.impulse)
    _, _, aim_plain = geometric_aad(TABLE, cands, DEFAULT_PARAMS)
    shift = sim.theta_m[k] - sim0.theta_m[k]  # what ball–ball friction does to the AAD
    predicted = aim_throw[k] - aim_plain[k]
    assert abs(shift) > 1e-3  # ~1.5 mrad: a third of the robot's σθ, a tenth of the AAD
    assert shift == pytest.approx(predicted, rel=0.15)
    assert abs(sim0.theta_m[k] - aim_plain[k]) < 2e-4  # frictionless physics = frictionless geometry
    # Throw pushes the object ball along the cue ball's travel: the stroke must be cut finer.
    assert np.sign(shift) == np.sign(cands.aim_angle[k] - cands.object_angle[k])


def test_throw_angle_is_spec_fact_7_for_a_stun_cut():
    # SPEC §2.7 fact 7: tan θ = min(μb, 2 tan φ / (7 (1 + e))), ≈ 2.25° at 15°, 1 m/s.
    phi = math.radians(15.0)
    got = throw_angle(np.array([1.0]), np.array([0.0]), np.array([phi]))[0]
    want = math.atan(2 * math.tan(phi) / (7 * (1 + DEFAULT_PARAMS.e_ball)))
    assert got == pytest.approx(want, rel=1e-9)
    assert math.degrees(got) == pytest.approx(2.25, abs=0.05)
    assert throw_angle(np.array([1.0]), np.array([0.5]), np.array([0.0]))[0] == 0.0
    assert (throw_angle(np.ones(3), np.full(3, 0.5), np.full(3, 0.4), FRICTIONLESS) == 0).all()


def jaw_events(state, angle, impulse):
    res = simulate(TABLE, state, Stroke(float(angle), float(impulse)), record=True)
    touched = any(e.kind == "jaw" and 1 in e.balls for e in res.events)
    return touched, any(b == 1 for b, _ in res.pocketed)


def test_jaws_a_ball_close_to_the_pocket_drops_off_a_jaw_and_rattles_out_beyond_the_aad():
    state, cands, k, res = one(layout(3, 0.08, -30.0, 0.7, approach_deg=45), 1, 3)
    clean_lo, clean_hi, _ = geometric_aad(TABLE, cands, DEFAULT_PARAMS, res.impulse, jaw_overlap=0.0)
    # The touch-free window is far narrower than what drops: balls that clip a jaw go in.
    assert res.width[k] > 1.3 * (clean_hi[k] - clean_lo[k])
    for inside, outside in ((res.theta_l[k] + 1e-4, res.theta_l[k] - 1e-4), (res.theta_u[k] - 1e-4, res.theta_u[k] + 1e-4)):
        assert jaw_events(state, inside, res.impulse[k]) == (True, True)  # off the jaw and in
        assert jaw_events(state, outside, res.impulse[k]) == (True, False)  # rattled out
    # Far from the pocket the same cut hardly touches the jaws: the clean window is the
    # AAD to within the overlap the geometric estimate allows for.
    _, cands, k, res = one(layout(3, 0.6, -30.0, 0.7, approach_deg=45), 1, 3)
    lo, hi, _ = geometric_aad(TABLE, cands, DEFAULT_PARAMS, res.impulse, jaw_overlap=JAW_OVERLAP)
    assert abs(lo[k] - res.theta_l[k]) <= CLEAN_EDGE_SHARE * res.width[k]
    assert abs(hi[k] - res.theta_u[k]) <= CLEAN_EDGE_SHARE * res.width[k]


def test_partial_blocking_narrows_one_side_only():
    mx, my = MOUTHS[4]
    base = {0: (mx, my - 0.9), 1: (mx, my - 0.4)}
    _, _, k, free = one(base, 1, 4)
    # A ball beside the object ball's path to the pocket, not on it (no 'object_blocked').
    state, blocked_c, _, part = one({**base, 9: (mx + 0.062, my - 0.2)}, 1, 4)
    assert not blocked_c.object_blocked[k] and blocked_c.feasible[k]
    assert part.theta_l[k] == pytest.approx(free.theta_l[k], abs=2 * AAD_TOL)
    assert part.theta_u[k] < free.theta_u[k] - 0.005
    # The geometric estimate cannot see it.
    np.testing.assert_array_equal(part.geo_u, free.geo_u)
    # Just past the new edge the object ball runs into ball 9.
    res = simulate(TABLE, state, Stroke(float(part.theta_u[k] + 1e-4), float(part.impulse[k])), record=True)
    assert any(e.kind == "ball" and set(e.balls) == {1, 9} for e in res.events)
    # A ball beside the cue ball's path: the cue ball hits it first on the other side.
    state, _, _, cue_part = one({**base, 9: (mx + 0.06, my - 0.65)}, 1, 4)
    assert cue_part.theta_u[k] == pytest.approx(free.theta_u[k], abs=2 * AAD_TOL)
    assert cue_part.theta_l[k] > free.theta_l[k] + 0.001
    res = simulate(TABLE, state, Stroke(float(cue_part.theta_l[k] - 1e-4), float(cue_part.impulse[k])))
    assert res.first_contact == 9


def test_a_path_blocked_throughout_is_empty_without_simulating():
    mx, my = MOUTHS[4]
    state = state_of({0: (mx, my - 0.9), 1: (mx, my - 0.4), 9: (mx, my - 0.65)})
    cands = candidate_shots(TABLE, state, [1])
    assert blocked_throughout(TABLE, state, cands)[4]
    res = simulated_aad(TABLE, state, cands, rows=np.array([4]))
    assert res.empty[4] and res.searched[4] and res.n_simulations == 0
    assert res.pocket_probability(ROBOT_DEFAULT)[4] == 0.0


def test_reduced_table_search_agrees_with_the_full_table_when_a_far_ball_stops_a_scratch():
    # A thin cut whose cue ball scratches in pocket 2 on one side of the AAD, unless ball 9,
    # far from the shot's corridor, is in the way.
    base = layout(1, 0.6, -65.0, 0.6)
    stopper = {**base, 9: tuple(MOUTHS[2] + 0.15 * np.array([-1.0, 0.3]) / math.hypot(1.0, 0.3))}
    state, cands, k, reduced = one(stopper, 1, 1)
    _, _, _, full = one(stopper, 1, 1, reduce=False)
    _, _, _, without = one(base, 1, 1)
    assert np.isnan(corridor_states(TABLE, state, cands.take(np.array([k])))[0, 9, 0])  # not in the corridor
    assert without.theta_u[k] < full.theta_u[k] - 1e-3  # the stopper matters
    assert reduced.theta_l[k] == pytest.approx(full.theta_l[k], abs=2 * AAD_TOL)
    assert reduced.theta_u[k] == pytest.approx(full.theta_u[k], abs=2 * AAD_TOL)


def widths(layouts, pocket):
    out = []
    for balls in layouts:
        _, _, k, res = one(balls, 1, pocket)
        out.append(res.width[k])
    return np.array(out)


def test_aad_shrinks_with_distance_to_the_pocket():
    w = widths([layout(3, d2, 0.0, 0.5) for d2 in (0.3, 0.6, 1.0, 1.4)], 3)
    assert (np.diff(w) < 0).all(), w


def test_aad_shrinks_with_distance_from_the_cue_ball():
    w = widths([layout(3, 0.4, 0.0, d1) for d1 in (0.2, 0.4, 0.7, 1.0, 1.3)], 3)
    assert (np.diff(w) < 0).all(), w
    # As 1/(d1 − 2R): the same lateral tolerance at the ghost ball, seen from further away.
    assert w[0] * (0.2 - 2 * R) == pytest.approx(w[-1] * (1.3 - 2 * R), rel=0.1)


def test_aad_shrinks_with_the_cut_angle():
    w = widths([layout(3, 0.4, cut, 0.6, approach_deg=45) for cut in (0.0, 15.0, 30.0, 45.0, 60.0, 75.0)], 3)
    assert (np.diff(w) < 0).all(), w


def test_whole_table_in_few_calls_and_each_candidate_independent_of_the_others():
    balls = {0: (0.55, 0.5), 1: (1.3, 0.3), 2: (1.75, 0.85), 3: (0.9, 0.85), 4: (1.6, 0.5), 12: (1.1, 0.55)}
    state = state_of(balls)
    cands = candidate_shots(TABLE, state, [1, 2, 3, 4, 12])
    res = simulated_aad(TABLE, state, cands)
    found = np.flatnonzero(~res.empty)
    assert len(found) >= 4
    calls = []
    for k in np.flatnonzero(cands.playable):
        alone = simulated_aad(TABLE, state, cands, rows=np.array([k]))
        calls.append(alone.n_calls)
        assert alone.empty[k] == res.empty[k]
        if not res.empty[k]:
            assert alone.theta_l[k] == res.theta_l[k] and alone.theta_u[k] == res.theta_u[k]
    # One batch per search step for the whole table: as many calls as the slowest search.
    assert res.n_calls <= max(calls) + 2 < sum(calls) / 2
    again = simulated_aad(TABLE, state, cands, threads=2)
    np.testing.assert_array_equal(again.theta_l, res.theta_l)
    np.testing.assert_array_equal(again.theta_u, res.theta_u)
    assert not res.searched[~cands.playable].any()


def test_pot_set_of_a_clean_shot_is_its_aad():
    balls, pocket = CLEAN["30° cut corner"]
    state, cands, k, res = one(balls, 1, pocket, skill=ROBOT_DEFAULT)
    pset = pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT)
    np.testing.assert_array_equal(pset.rows, [k])
    sig = ROBOT_DEFAULT.sigma_theta
    centre = len(pset.weights) // 2
    assert pset.impulses[0, centre] == res.impulse[k]  # the middle node is the planned impulse
    (iv,) = pset.intervals[0][centre]  # one interval...
    assert iv[0] == pytest.approx(res.theta_l[k], abs=POT_SET_TOL * sig + AAD_TOL)  # ...and it is the AAD
    assert iv[1] == pytest.approx(res.theta_u[k], abs=POT_SET_TOL * sig + AAD_TOL)
    for per_node in pset.intervals[0]:
        assert len(per_node) == 1  # at every executed impulse
    assert pset.probability()[0] == pytest.approx(res.pocket_probability(ROBOT_DEFAULT)[k], abs=0.01)
    assert pset.n_calls < 15 and pset.n_simulations > 100


def test_pot_set_finds_the_follow_in_scratch_of_a_straight_shot():
    # Dead straight into the side pocket: struck a little harder the cue ball follows the
    # object ball in — near the straight line only, so a hole opens in the middle of the
    # pot set at the harder nodes, which the AAD (found at μp) cannot know.
    balls, pocket = CLEAN["straight side"]
    state, cands, k, res = one(balls, 1, pocket, skill=ROBOT_DEFAULT)
    pset = pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT)
    pieces = [len(iv) for iv in pset.intervals[0]]
    assert pieces[0] == 1 and pieces[-1] == 2  # softest node: whole; hardest: split
    lo, hi = pset.intervals[0][-1][0, 1], pset.intervals[0][-1][1, 0]
    assert lo < res.theta_m[k] + 0.002 and hi > res.theta_m[k] - 0.002
    scratch = simulate(TABLE, state, Stroke(float(0.5 * (lo + hi)), float(pset.impulses[0, -1])))
    assert {b for b, _ in scratch.pocketed} == {0, 1}
    ps11 = res.pocket_probability(ROBOT_DEFAULT)[k]
    ps = pset.probability()[0]
    assert ps11 > 0.99 and ps < ps11 - 0.02
    # The careful human's σp is half the robot's: the harder strokes are rarer.
    human = pot_set_probability(TABLE, state, cands, res, HUMAN_DEFAULT).probability()[0]
    assert human > ps


@pytest.mark.parametrize("name", ["straight side", "30° cut corner"])
@pytest.mark.parametrize("p", [0.5, 0.9])
def test_matched_noise_pots_with_the_asked_probability_over_the_pot_set(name, p):
    """The law of ``matched_noise``: with its aim and σ*, Ps over the simulated pot set
    (impulse noise integrated, holes and all) is p; at p = 1 σ* is the range's low end."""
    balls, pocket = CLEAN[name]
    state, cands, k, res = one(balls, 1, pocket, skill=HUMAN_DEFAULT)
    aim, sigma = matched_noise(TABLE, state, cands, res, k, p, HUMAN_DEFAULT)
    unwrapped = res.theta_m[k] + wrap_angle(aim - res.theta_m[k])
    assert res.theta_l[k] <= unwrapped <= res.theta_u[k]
    skill = PlayerSkill(sigma_theta=sigma, sigma_p=HUMAN_DEFAULT.sigma_p, p_max=HUMAN_DEFAULT.p_max)
    ps = pot_set_probability(TABLE, state, cands, res, skill, mu_theta=np.full(len(cands), aim)).probability()[0]
    assert ps == pytest.approx(p, abs=0.01)
    _, certain = matched_noise(TABLE, state, cands, res, k, 1.0, HUMAN_DEFAULT)
    assert certain == MATCHED_SIGMA_RANGE[0]


@pytest.mark.parametrize("name", ["straight side", "30° cut corner"])
def test_matched_noise_evaluates_ps_exactly_as_the_pot_set_does(name):
    """matched_noise's σ ↦ Ps (one row, at its aim) is ``PotSet.probability`` with that aim
    and σθ, to the last bit — its speed-up changes no number a study depends on."""
    balls, pocket = CLEAN[name]
    state, cands, k, res = one(balls, 1, pocket, skill=HUMAN_DEFAULT)
    pots = pot_set_probability(TABLE, state, cands, res, HUMAN_DEFAULT, rows=np.array([k]))
    aim = float(res.theta_m[k]) + 1e-4
    ps = PsBySigma(pots, aim)
    for sigma in (1e-4, 3e-3, 0.011, 0.05, 0.3):
        slow = dataclasses.replace(pots, mu_theta=np.array([aim]), sigma_theta=sigma).probability()[0]
        assert ps(sigma) == float(slow)


def test_matched_noise_integrates_an_impulse_noise_that_stops_the_ball_short():
    """A slow pot that drops only from about 0.17 N·s up, planned at 0.2 N·s by a player
    with σp = 0.03 N·s: a third of its strokes cannot reach, whatever the aim.  Executed
    through the physics, the matched noise pots at p; the one-interval σ* (the AAD at the
    planned impulse alone) pots far less, and where p exceeds what the speed allows σ* is
    the floor."""
    state, cands, k, res = one({0: (0.6, 0.3), 1: (1.2, 0.3)}, 1, 2, impulse=0.2)
    assert not res.empty[k]
    skill = PlayerSkill(sigma_theta=HUMAN_DEFAULT.sigma_theta, sigma_p=0.03, p_max=HUMAN_DEFAULT.p_max)

    def rate(aim: float, sigma: float, n: int = 3000) -> float:
        normals = np.random.default_rng(11).standard_normal((n, 4))
        noisy = replace(skill, sigma_theta=sigma)
        strokes = noisy_strokes(np.repeat([[aim, 0.2, 0.0, 0.0]], n, axis=0), noisy, normals)
        batch = simulate_batch(TABLE, state, strokes)
        return float(pot_mask(batch, np.full(n, 1), np.full(n, 2), np.full(n, 1)).mean())

    p = 0.3
    aim, sigma = matched_noise(TABLE, state, cands, res, k, p, skill)
    bound = 4 * math.sqrt(p * (1 - p) / 3000) + 0.02
    assert abs(rate(aim, sigma) - p) < bound
    closed = float(matching_sigma(0.5 * res.width[k], p))
    assert sigma < closed and rate(float(res.theta_m[k]), closed) < p - bound  # the one-interval answer pots less
    reach = rate(aim, MATCHED_SIGMA_RANGE[0])  # the best aim pots this often at most
    assert reach < 0.9
    assert matched_noise(TABLE, state, cands, res, k, min(1.0, reach + 0.05), skill)[1] == MATCHED_SIGMA_RANGE[0]


def test_matched_noise_refuses_an_empty_aad():
    state, cands, k, res = one({0: (0.6, 0.3), 1: (1.2, 0.3)}, 1, 0, impulse=0.1)
    assert res.empty[k]
    with pytest.raises(ValueError, match=f"candidate {k} has an empty AAD"):
        matched_noise(TABLE, state, cands, res, k, 0.5, HUMAN_DEFAULT)
    balls, pocket = CLEAN["straight side"]
    state, cands, k, res = one(balls, 1, pocket, skill=HUMAN_DEFAULT)
    for bad in (float("nan"), 1.5, -0.1):
        with pytest.raises(ValueError, match="p must be a probability"):
            matched_noise(TABLE, state, cands, res, k, bad, HUMAN_DEFAULT)


def test_pocket_probability_over_admissible_angles():
    balls, pocket = CLEAN["30° cut corner"]
    state, cands, k, res = one(balls, 1, pocket)
    free = res.pocket_probability(ROBOT_DEFAULT)[k]
    everywhere = np.array([[-math.pi, math.pi]])
    assert res.pocket_probability(ROBOT_DEFAULT, admissible=everywhere)[k] == pytest.approx(free, abs=1e-12)
    # Only the angles above θm admissible: half of the mass at most.
    above = np.array([[res.theta_m[k], res.theta_m[k] + 1.0]])
    half = res.pocket_probability(ROBOT_DEFAULT, admissible=above)[k]
    assert half == pytest.approx(free / 2, rel=0.05)
    nowhere = np.array([[res.theta_m[k] + 1.0, res.theta_m[k] + 2.0]])
    assert res.pocket_probability(ROBOT_DEFAULT, admissible=nowhere)[k] == 0.0
    # The same over the pot set.
    pset = pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT, nodes=1)
    full = pset.probability()[0]
    assert pset.probability(admissible=everywhere)[0] == pytest.approx(full, abs=1e-12)
    assert pset.probability(admissible=above)[0] == pytest.approx(full / 2, rel=0.05)
    assert pset.probability(admissible=nowhere)[0] == 0.0


def test_default_impulse_laws():
    near = candidate_shots(TABLE, state_of(layout(3, 0.3, 0.0, 0.4, approach_deg=45)), [1])
    far2 = candidate_shots(TABLE, state_of(layout(3, 0.9, 0.0, 0.4, approach_deg=45)), [1])
    far1 = candidate_shots(TABLE, state_of(layout(3, 0.3, 0.0, 1.2, approach_deg=45)), [1])
    cut = candidate_shots(TABLE, state_of(layout(3, 0.3, 50.0, 0.4, approach_deg=45)), [1])
    p = [default_impulse(c)[3] for c in (near, far2, far1, cut)]
    assert p[0] < p[1] and p[0] < p[2] and p[0] < p[3]
    # By hand for the straight one: object ball launched at 1.4·√(v² + 2 μr g d2) to arrive
    # at v = ARRIVE_SPEED, the cue ball at contact faster by 2/(1 + e), launched likewise
    # over d1 − 2R.
    mu_g = DEFAULT_PARAMS.mu_roll * DEFAULT_PARAMS.g
    v_obj = 1.4 * math.sqrt(ARRIVE_SPEED**2 + 2 * mu_g * 0.3)
    v_hit = v_obj / (0.5 * (1 + DEFAULT_PARAMS.e_ball))
    v0 = 1.4 * math.sqrt(v_hit**2 + 2 * mu_g * (0.4 - 2 * R))
    assert p[0] == pytest.approx(DEFAULT_PARAMS.mass * v0, rel=1e-9)
    clipped = default_impulse(near, skill=PlayerSkill(sigma_theta=0.0, sigma_p=0.0, p_min=0.4, p_max=0.5))
    assert (clipped >= 0.4).all() and (clipped <= 0.5).all()
    with pytest.raises(ValueError, match="arrive_speed"):
        default_impulse(near, arrive_speed=0.0)


def test_bad_input_names_the_field():
    balls, _ = CLEAN["straight corner"]
    state = state_of(balls)
    cands = candidate_shots(TABLE, state, [1])
    with pytest.raises(ValueError, match="tol"):
        simulated_aad(TABLE, state, cands, tol=0.0)
    with pytest.raises(ValueError, match="impulse"):
        simulated_aad(TABLE, state, cands, impulse=-0.1)
    with pytest.raises(ValueError, match="rows mask"):
        simulated_aad(TABLE, state, cands, rows=np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match="rows refers"):
        simulated_aad(TABLE, state, cands, rows=np.array([99]))
    res = simulated_aad(TABLE, state, cands)
    with pytest.raises(ValueError, match="sigma_theta"):
        pot_set_probability(TABLE, state, cands, res, PlayerSkill(sigma_theta=0.0, sigma_p=0.01))
    with pytest.raises(ValueError, match="nodes"):
        pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT, nodes=0)
    with pytest.raises(ValueError, match="step"):
        pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT, step=0.0)
    with pytest.raises(ValueError, match="rows refers"):
        pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT, rows=np.array([6]))
    with pytest.raises(ValueError, match="mu_theta"):
        pot_set_probability(TABLE, state, cands, res, ROBOT_DEFAULT, rows=np.array([0]))
    with pytest.raises(ValueError, match="jaw_overlap"):
        geometric_aad(TABLE, cands, jaw_overlap=R)

"""Pocket probability (SPEC §5): eq. (11) by hand, over admissible angles, the human's fp —
and the calibration that links the paper's model to our physics: Ps predicted from the
simulated AAD must match the share of pots when the simulator plays the stroke N times
with the player's noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import DEFAULT_PARAMS, Table, TableState, simulate_batch, validate_state
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT, noisy_strokes
from planner.robot.reach import circle_set
from planner.shots.candidates import candidate_shots, shot_layout
from planner.shots.pot_set import pot_set_probability
from planner.shots.probability import (
    PLAYER_ONE,
    PocketProbabilityMap,
    pocket_probability,
    pocket_probability_within,
    pocket_probability_within_rows,
)
from planner.shots.simulated_aad import pot_mask, simulated_aad

TABLE = Table.preset("8ft")
R = DEFAULT_PARAMS.radius
MOUTHS = TABLE.geometry(R).mouths[:, :2]


def test_eq_11_by_hand():
    s = 0.01
    assert pocket_probability(-s, s, 0.0, s) == pytest.approx(0.682689492, abs=1e-9)
    assert pocket_probability(-2 * s, 2 * s, 0.0, s) == pytest.approx(0.954499736, abs=1e-9)
    assert pocket_probability(0.0, 10.0, 0.0, s) == pytest.approx(0.5, abs=1e-12)
    # Off-centre aim, σ = 2s: Φ(−1/2) − Φ(−3/2).
    assert pocket_probability(-s, s, 2 * s, 2 * s) == pytest.approx(0.308537539 - 0.066807201, abs=1e-9)
    # Vectorised; an empty AAD (NaN) is 0; a noiseless player pots inside and misses outside.
    out = pocket_probability(np.array([-s, np.nan, -s, -s]), np.array([s, s, s, s]), np.array([0, 0, 0, 2 * s]),
                             np.array([s, s, 0, 0]))
    np.testing.assert_allclose(out, [0.682689492, 0.0, 1.0, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="sigma"):
        pocket_probability(-s, s, 0.0, -1.0)


def test_eq_11_laws():
    sig = np.array([0.001, 0.002, 0.004, 0.008])
    p = pocket_probability(-0.005, 0.005, 0.0, sig)
    assert (np.diff(p) < 0).all()  # shakier hands pot less
    w = np.array([0.002, 0.004, 0.008])
    assert (np.diff(pocket_probability(-w, w, 0.0, 0.004)) > 0).all()  # wider AADs pot more
    mu = np.array([0.0, 0.002, 0.004])
    assert (np.diff(pocket_probability(-0.005, 0.005, mu, 0.004)) < 0).all()  # aim off the centre: less


def test_admissible_intervals_restrict_the_angles():
    lo, hi, mu, s = 1.0, 1.02, 1.01, 0.005
    free = pocket_probability_within(lo, hi, mu, s, None)
    assert free == pytest.approx(float(pocket_probability(lo, hi, mu, s)))
    assert pocket_probability_within(lo, hi, mu, s, np.array([[-math.pi, math.pi]])) == pytest.approx(free)
    half = pocket_probability_within(lo, hi, mu, s, np.array([[mu, 2.0]]))
    assert half == pytest.approx(free / 2, rel=1e-9)
    # A union: two admissible pieces add up.
    a = pocket_probability_within(lo, hi, mu, s, np.array([[0.0, 1.005]]))
    b = pocket_probability_within(lo, hi, mu, s, np.array([[1.015, 2.0]]))
    both = pocket_probability_within(lo, hi, mu, s, np.array([[0.0, 1.005], [1.015, 2.0]]))
    assert both == pytest.approx(a + b, rel=1e-12)
    assert pocket_probability_within(lo, hi, mu, s, np.array([[2.0, 3.0]])) == 0.0
    assert pocket_probability_within(math.nan, hi, mu, s, None) == 0.0
    # Across ±π: an AAD at [π − 0.01, π + 0.01] against admissible angles given in [−π, π].
    wrap = pocket_probability_within(math.pi - 0.01, math.pi + 0.01, math.pi, s, np.array([[-math.pi, -3.0], [3.0, math.pi]]))
    assert wrap == pytest.approx(float(pocket_probability(-0.01, 0.01, 0.0, s)), rel=1e-9)


def _within_by_shifted_copies(lo, hi, mu, sigma, admissible) -> float:
    """The reference: [lo, hi] against every copy of the admissible set shifted by a whole
    turn, all at once in arrays; touching pieces joined; Φ summed over the pieces."""
    if math.isnan(lo) or math.isnan(hi) or not hi > lo:
        return 0.0
    b = circle_set(admissible)
    if len(b) == 0:
        return 0.0
    ks = range(math.floor((lo + math.pi) / (2 * math.pi)) - 1, math.ceil((hi + math.pi) / (2 * math.pi)) + 2)
    shifted = np.concatenate([b + k * (2 * math.pi) for k in ks])
    p_lo, p_hi = np.maximum(lo, shifted[:, 0]), np.minimum(hi, shifted[:, 1])
    keep = p_hi > p_lo
    p_lo, p_hi = p_lo[keep], p_hi[keep]
    if len(p_lo) == 0:
        return 0.0
    start = np.r_[True, p_lo[1:] > np.maximum.accumulate(p_hi)[:-1]]
    merged_hi = np.maximum.reduceat(p_hi, np.flatnonzero(start))
    return float(np.sum(pocket_probability(p_lo[start], merged_hi, mu, sigma)))


def test_many_strokes_within_admissible_angles_equal_the_reference():
    """pocket_probability_within_rows (and the one-stroke form, which is it) equals the
    shifted-copies reference bit for bit: intervals across ±π, touching and full-circle
    sets, empty and NaN AADs, wide ones."""
    rng = np.random.default_rng(5)
    sets = [np.array([[-math.pi, math.pi]]), np.array([[2.9, 3.6]]), np.array([[-0.2, 0.1], [0.1, 0.5], [3.0, 3.1416]]),
            np.empty((0, 2)), np.array([[-7.0, -6.5], [1.0, 1.0]])]
    sets += [np.sort(rng.uniform(-4, 4, (k, 2)), axis=1) for k in (1, 3, 6, 12)]
    n = 300
    lo = rng.uniform(-4, 4, n)
    hi = lo + rng.choice([0.0, 1e-4, 0.01, 0.3, 3.0, 7.0], n)
    hi[::17] = lo[::17] - 0.01  # θu < θl
    lo[::23] = np.nan
    mu = 0.5 * (lo + hi) + rng.normal(0, 0.01, n)
    for adm in sets:
        for sigma in (math.radians(0.1), math.radians(2.0), 0.0):
            ref = np.array([_within_by_shifted_copies(a, b, m, sigma, adm) for a, b, m in zip(lo, hi, mu)])
            assert np.array_equal(pocket_probability_within_rows(lo, hi, mu, sigma, adm), ref), (adm, sigma)
            assert [pocket_probability_within(a, b, m, sigma, adm) for a, b, m in zip(lo[:40], hi[:40], mu[:40])] \
                == ref[:40].tolist()
    assert pocket_probability_within_rows(lo[:0], hi[:0], mu[:0], 0.01, sets[0]).shape == (0,)


def test_player_one_fp():
    # fp(κh) = 0.36 κh + 0.27, capped at 1 from κh ≈ 2.02 on.
    assert PLAYER_ONE(0.0) == pytest.approx(0.27)
    assert PLAYER_ONE(1.0) == pytest.approx(0.63)
    assert PLAYER_ONE.saturation == pytest.approx(0.73 / 0.36)
    assert PLAYER_ONE(2.02) == pytest.approx(0.9972)
    assert PLAYER_ONE(2.1) == 1.0 and PLAYER_ONE(10.0) == 1.0
    np.testing.assert_array_equal(PLAYER_ONE(np.array([np.nan, np.inf])), [0.0, 1.0])  # unknown; fp's limit
    fp = PocketProbabilityMap(slope=-0.5, intercept=0.2)
    assert fp(1.0) == 0.0 and fp.saturation == math.inf
    assert PocketProbabilityMap.from_dict(PLAYER_ONE.to_dict()) == PLAYER_ONE
    with pytest.raises(ValueError, match="slope"):
        PocketProbabilityMap(slope=math.nan)
    with pytest.raises(ValueError, match="difficulty"):
        PocketProbabilityMap(difficulty="elo")


# ---------------------------------------------------------------------------------------------
# Calibration: the model against the physics.

N_STROKES = 2000
Z_LIMIT = 4.0  # binomial standard errors
SLACK = 0.01  # the AAD's and the pot set's bisection tolerances, the pot set's grid


def layout(pocket, d2, cut_deg, d1, approach_deg=None, extra=None):
    approach = None if approach_deg is None else math.radians(approach_deg)
    cue, obj = shot_layout(TABLE, pocket, d2, math.radians(cut_deg), d1, approach)
    return {0: cue, 1: obj, **(extra or {})}, pocket


MX, MY = MOUTHS[4]
# Shots where the AAD's assumption holds: the strokes that pot are one interval of angles,
# whatever impulse near μp the player executes.
CLEAN_SHOTS = {
    "30° cut, corner": layout(3, 0.45, 30.0, 0.65, approach_deg=45),
    "45° cut, long": layout(0, 0.7, 45.0, 0.5),
    "60° cut, thin": layout(2, 0.5, -60.0, 0.6),
    "long straight, 5° off": layout(5, 1.2, 5.0, 0.9),
    # A ball beside the object ball's path cuts one side of the AAD.
    "partly blocked": ({0: (MX, MY - 0.9), 1: (MX, MY - 0.4), 9: (MX + 0.062, MY - 0.2), 12: (0.6, 0.3)}, 4),
}
# Shots where it does not: the impulse decides too.
IMPULSE_SHOTS = {
    # Dead straight: struck a little harder the cue ball follows the object ball in.
    "straight side pocket": ({0: (MX, MY - 0.8), 1: (MX, MY - 0.3)}, 4),
    # A 50° cut 12 cm from the pocket: struck harder, a lane inside the AAD sends the cue
    # ball off the short rail into the side pocket.
    "scratch lane": layout(3, 0.12, 50.0, 0.7, approach_deg=45),
    # 8 cm from the pocket, the AAD ends where the ball rattles out between the jaws —
    # and whether it rattles out depends on its speed.
    "jaws, 8 cm from the pocket": layout(3, 0.08, -60.0, 1.5, approach_deg=60),
}
ALL_SHOTS = {**CLEAN_SHOTS, **IMPULSE_SHOTS}


def observed_pots(state, cands, k, skill, theta, impulse, seed):
    """Pot flags of N_STROKES executions of (theta, impulse) with the player's noise (9)."""
    planned = np.tile([theta, impulse, 0.0, 0.0], (N_STROKES, 1))
    rng = np.random.default_rng(seed)
    executed = noisy_strokes(planned, skill, rng.standard_normal((N_STROKES, 4)))
    batch = simulate_batch(TABLE, state, executed)
    n = N_STROKES
    return pot_mask(batch, np.full(n, cands.ball[k]), np.full(n, cands.pocket[k]), np.full(n, cands.first_ball[k]))


def calibration(name, skill, seed):
    """(Ps (11) from the AAD, Ps (10) over the pot set, observed share of pots)."""
    balls, pocket = ALL_SHOTS[name]
    state = TableState.from_positions(balls)
    validate_state(TABLE, state)
    cands = candidate_shots(TABLE, state, [1])
    (k,) = np.flatnonzero(cands.pocket == pocket)
    res = simulated_aad(TABLE, state, cands, rows=np.array([k]), skill=skill)
    assert not res.empty[k]
    ps11 = float(res.pocket_probability(skill)[k])
    ps10 = float(pot_set_probability(TABLE, state, cands, res, skill).probability()[0])
    pots = observed_pots(state, cands, k, skill, res.theta_m[k], res.impulse[k], seed)
    return ps11, ps10, float(pots.mean())


def binomial_tolerance(p: float) -> float:
    return Z_LIMIT * math.sqrt(max(p * (1 - p), 1.0 / N_STROKES) / N_STROKES) + SLACK


def seed_of(name: str, skill) -> int:
    return sum(map(ord, name)) + (0 if skill is ROBOT_DEFAULT else 1000)


@pytest.mark.slow
@pytest.mark.parametrize("skill", [ROBOT_DEFAULT, HUMAN_DEFAULT], ids=["robot", "human"])
@pytest.mark.parametrize("name", list(CLEAN_SHOTS))
def test_eq_11_from_the_aad_matches_the_share_of_pots(name, skill):
    ps11, ps10, observed = calibration(name, skill, seed_of(name, skill))
    if skill is ROBOT_DEFAULT:
        assert 0.05 < ps11 < 0.99  # an informative shot, not a sure pot
    assert abs(observed - ps11) <= binomial_tolerance(ps11), f"{name}: Ps (11) {ps11:.3f}, observed {observed:.3f}"
    assert abs(observed - ps10) <= binomial_tolerance(ps10), f"{name}: Ps (10) {ps10:.3f}, observed {observed:.3f}"


@pytest.mark.slow
@pytest.mark.parametrize("skill", [ROBOT_DEFAULT, HUMAN_DEFAULT], ids=["robot", "human"])
@pytest.mark.parametrize("name", list(IMPULSE_SHOTS))
def test_where_the_impulse_matters_eq_11_misses_and_the_pot_set_matches(name, skill):
    ps11, ps10, observed = calibration(name, skill, seed_of(name, skill))
    assert abs(observed - ps10) <= binomial_tolerance(ps10), f"{name}: Ps (10) {ps10:.3f}, observed {observed:.3f}"
    if skill is ROBOT_DEFAULT:
        # The robot's σp (0.02 N·s) is not small against the impulse window: eq. (11)
        # over-predicts by several per cent.
        assert ps11 - observed > binomial_tolerance(observed), f"{name}: Ps (11) {ps11:.3f}, observed {observed:.3f}"


def test_matching_sigma_inverts_eq11_at_a_centred_aim():
    """σ* = h / Φ⁻¹((1 + p)/2): an aim at the centre of [−h, h] with σ* pots with p."""
    from planner.shots.probability import MATCHED_SIGMA_RANGE, matching_sigma

    h = np.array([0.002, 0.005, 0.01, 0.02])
    p = np.array([0.3, 0.55, 0.8, 0.97])
    sigma = matching_sigma(h, p)
    assert np.allclose(pocket_probability(-h, h, 0.0, sigma), p, atol=1e-12)
    lo, hi = MATCHED_SIGMA_RANGE
    assert matching_sigma(0.01, 1.0) == lo and matching_sigma(0.01, 0.0) == hi  # clamped at both ends
    assert matching_sigma(np.nan, 0.5) == hi and matching_sigma(0.0, 0.5) == hi  # no window: the worst aim
    assert np.all(np.diff(matching_sigma(0.01, np.linspace(0.05, 0.95, 10))) < 0)  # surer pots, smaller noise

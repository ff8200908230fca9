"""Robot kinematic constraints (SPEC §6): closed-form cases on hand-built states, interval
laws, repositioning, the reach plot command."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import DEFAULT_PARAMS, Table, TableState, validate_state
from planner.robot.reach import (
    REPOSITION_STEP,
    KinematicMode,
    RobotProfile,
    admissible,
    admissible_from,
    admissible_intervals,
    intersect,
    reach_measure,
    reposition,
    reposition_where,
    union,
)
from services.cli import main as cli_main

TABLE = Table.preset("8ft")
L, W = TABLE.length, TABLE.width
R = DEFAULT_PARAMS.radius
PROFILE = RobotProfile()
CLEAR = R + PROFILE.tip_radius
FULL = np.array([[-math.pi, math.pi]])


def lone(x: float, y: float, **others: tuple[float, float]) -> TableState:
    balls = {0: (x, y)} | {int(k[1:]): xy for k, xy in others.items()}
    state = TableState.from_positions(balls)
    validate_state(TABLE, state)
    return state


# A cue ball 0.2 m from the bottom cushion, far from the side rails, jaws and pockets: only the
# bottom cushion is within l_max, so θ is admissible iff 0.2 / sin θ ∈ [l_min, l_max].
NEAR_BOTTOM = (0.55, 0.2)
A0 = math.asin(0.2 / PROFILE.l_max)


def test_stroke_away_from_the_cushion_is_admissible_towards_it_is_not():
    state = lone(*NEAR_BOTTOM)
    ok = admissible(TABLE, state, np.array([math.pi / 2, -math.pi / 2, 0.0, math.pi]))
    assert ok.tolist() == [True, False, False, False]


def test_sector_near_one_cushion_matches_the_closed_form():
    iv = admissible_intervals(TABLE, lone(*NEAR_BOTTOM))
    np.testing.assert_allclose(iv, [[A0, math.pi - A0]], atol=1e-12)
    assert reach_measure(iv) == pytest.approx(math.pi - 2 * A0, abs=1e-12)


def test_ball_too_close_to_the_cushion_cannot_be_struck_away_from_it():
    state = lone(0.55, 0.05)
    # Robot behind at 0.05 / sin θ < l_min for sin θ > 0.05 / 0.08.
    lo = math.asin(0.05 / PROFILE.l_min)
    angles = np.linspace(lo + 1e-6, math.pi - lo - 1e-6, 101)
    assert not admissible(TABLE, state, angles).any()
    assert not admissible(TABLE, state, math.pi / 2)


def test_centre_of_an_8ft_table_is_unreachable():
    state = lone(L / 2, W / 2)
    iv = admissible_intervals(TABLE, state)
    assert iv.shape == (0, 2)
    assert reach_measure(iv) == 0.0
    assert not admissible(TABLE, state, np.linspace(-math.pi, math.pi, 3601)).any()


@pytest.mark.parametrize("d", [0.07, 0.1, 0.15])
def test_ball_behind_the_cue_ball_blocks_a_tangent_sector(d):
    x, y = NEAR_BOTTOM
    state = lone(x, y, b1=(x, y - d))
    half = math.asin(CLEAR / d)  # cue axis must keep R + tip_radius from the ball centre
    iv = admissible_intervals(TABLE, state)
    expected = [[A0, math.pi / 2 - half], [math.pi / 2 + half, math.pi - A0]]
    np.testing.assert_allclose(iv, expected, atol=1e-12)
    assert admissible(TABLE, state, [math.pi / 2 - half - 1e-9, math.pi / 2 - half + 1e-9]).tolist() == [
        True,
        False,
    ]


def test_ball_in_front_or_beyond_the_cue_does_not_block():
    x, y = NEAR_BOTTOM
    clear = admissible_intervals(TABLE, lone(x, y))
    in_front = admissible_intervals(TABLE, lone(x, y, b1=(x, y + 0.1)))
    np.testing.assert_allclose(in_front, clear, atol=1e-12)
    short = RobotProfile(cue_length=0.05)  # the cue path ends before the ball 0.1 behind
    np.testing.assert_allclose(
        admissible_intervals(TABLE, lone(x, y, b1=(x, y - 0.1)), short), clear, atol=1e-12
    )


def test_jaw_blocks_the_cue_crossing_the_cushion_next_to_it():
    # From (x0, 0.2) the cue crosses the bottom nose line at x = x0 + 0.2 cot φ; aiming the
    # crossing at the side pocket's left jaw point is blocked, a little beside it is not.
    jaw_x = L / 2 - TABLE.side_mouth / 2
    x0 = jaw_x - 0.25
    theta_at_jaw = math.pi - math.atan2(0.2, jaw_x - x0)
    state = lone(x0, 0.2)
    assert not admissible(TABLE, state, theta_at_jaw)
    assert admissible(TABLE, state, theta_at_jaw + 0.1)


def test_wrap_around_at_pi_is_split():
    state = lone(L - 0.2, W / 2)  # only the right short rail is within reach, behind θ ≈ π
    a = math.acos(0.2 / PROFILE.l_max)
    iv = admissible_intervals(TABLE, state)
    np.testing.assert_allclose(iv, [[-math.pi, -math.pi + a], [math.pi - a, math.pi]], atol=1e-12)
    assert reach_measure(iv) == pytest.approx(2 * a, abs=1e-12)
    assert admissible(TABLE, state, [math.pi, -math.pi]).all()


def random_states(n: int, seed: int) -> list[TableState]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x, y = rng.uniform(0.03, L - 0.03), rng.uniform(0.03, W - 0.03)
        balls = {0: (x, y)}
        for b in range(1, 6):
            r, a = rng.uniform(0.06, 0.5), rng.uniform(0, 2 * math.pi)
            balls[b] = (x + r * math.cos(a), y + r * math.sin(a))
        state = TableState.from_positions(balls)
        try:
            validate_state(TABLE, state)
        except ValueError:
            continue
        out.append(state)
    return out


@pytest.mark.parametrize("seed", range(3))
def test_intervals_agree_with_pointwise_admissibility_and_are_tight(seed):
    rng = np.random.default_rng(100 + seed)
    for state in random_states(8, seed):
        profile = RobotProfile(cue_length=float(rng.uniform(0.1, 1.2)))
        iv = admissible_intervals(TABLE, state, profile)
        assert np.all(np.diff(iv.ravel()) >= 0) and np.all(iv[:, 1] > iv[:, 0])
        assert iv.size == 0 or (iv[0, 0] >= -math.pi and iv[-1, 1] <= math.pi)
        theta = np.linspace(-math.pi, math.pi, 20001)
        member = ((theta[:, None] >= iv[:, 0]) & (theta[:, None] <= iv[:, 1])).any(axis=1)
        near = np.abs(theta[:, None] - iv.ravel()[None, :]).min(axis=1, initial=np.inf) < 1e-9
        ok = admissible(TABLE, state, theta, profile)
        assert np.array_equal(ok[~near], member[~near])
        wide = iv[iv[:, 1] - iv[:, 0] > 1e-5]
        eps = 1e-7  # boundaries exact well below the 1e-6 rad the SPEC asks
        inner = admissible(TABLE, state, np.concatenate([wide[:, 0] + eps, wide[:, 1] - eps]), profile)
        assert inner.all()
        lo_out, hi_out = wide[:, 0] - eps, wide[:, 1] + eps
        outer = np.concatenate([lo_out[lo_out > -math.pi], hi_out[hi_out < math.pi]])
        assert not admissible(TABLE, state, outer, profile).any()


def test_more_obstacles_or_less_reach_never_add_angles():
    for state in random_states(6, 7):
        full = admissible_intervals(TABLE, state)
        alone = admissible_intervals(TABLE, lone(*state.positions[0]))
        assert reach_measure(intersect(full, alone)) == pytest.approx(reach_measure(full), abs=1e-12)
        shorter = admissible_intervals(TABLE, state, RobotProfile(l_max=0.3))
        assert reach_measure(intersect(shorter, full)) == pytest.approx(reach_measure(shorter), abs=1e-12)


def test_admissible_keeps_the_shape_of_its_angles():
    state = lone(*NEAR_BOTTOM)
    assert admissible(TABLE, state, np.zeros((3, 4))).shape == (3, 4)
    assert admissible(TABLE, state, 1.0).shape == ()


def random_sets(rng: np.random.Generator, n: int) -> np.ndarray:
    lo = rng.uniform(-4.0, 4.0, n)
    return np.column_stack([lo, lo + rng.uniform(0.0, 1.5, n)])


def test_interval_laws():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = union(random_sets(rng, int(rng.integers(0, 4))))
        b = union(random_sets(rng, int(rng.integers(0, 4))))
        ab = intersect(a, b)
        ma, mb, mab = reach_measure(a), reach_measure(b), reach_measure(ab)
        assert 0.0 <= ma <= 2 * math.pi
        assert mab <= min(ma, mb) + 1e-12
        assert mab == pytest.approx(reach_measure(intersect(b, a)), abs=1e-12)
        assert reach_measure(union(a, b)) == pytest.approx(ma + mb - mab, abs=1e-12)
        np.testing.assert_allclose(intersect(a, FULL), a, atol=1e-15)
        np.testing.assert_allclose(intersect(a, a), a, atol=1e-15)


def test_intersect_keeps_an_aad_interval_across_pi_in_its_own_frame():
    admissible_set = np.array([[-math.pi, -3.1], [3.0, math.pi]])
    out = intersect([[3.1, 3.2]], admissible_set)
    np.testing.assert_allclose(out, [[3.1, 2 * math.pi - 3.1]], atol=1e-12)
    out = intersect([[-3.2, -3.05]], np.array([[3.0, 3.1]]))
    np.testing.assert_allclose(out, [[-3.2, 3.1 - 2 * math.pi]], atol=1e-12)
    np.testing.assert_allclose(intersect([[3.1, 3.2]], FULL), [[3.1, 3.2]], atol=1e-15)
    assert intersect([[0.0, 1.0]], np.empty((0, 2))).shape == (0, 2)
    assert reach_measure([[-10.0, 10.0]]) == pytest.approx(2 * math.pi)


def test_bad_intervals_raise():
    with pytest.raises(ValueError, match="intervals_a"):
        intersect([[1.0, 0.0]], FULL)
    with pytest.raises(ValueError, match="shape"):
        reach_measure(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        intersect(FULL, [[0.0, np.nan]])


def assert_reachable(state: TableState, pos: tuple[float, float], angle: float | None) -> TableState:
    moved = state.with_ball(0, pos)
    validate_state(TABLE, moved)
    if angle is None:
        assert reach_measure(admissible_intervals(TABLE, moved)) > 0
    else:
        assert admissible(TABLE, moved, angle)
    return moved


@pytest.mark.parametrize(
    ("angle", "least_move"),
    [(None, W / 2 - PROFILE.l_max), (math.pi / 2, W / 2 - PROFILE.l_max), (0.0, L / 2 - PROFILE.l_max)],
)
def test_reposition_moves_the_centre_ball_minimally(angle, least_move):
    # From the centre a stroke is admissible only where some cushion (for θ = 0: the left
    # one) is within l_max, so no move can be shorter than `least_move`, which is attained.
    state = lone(L / 2, W / 2)
    pos = reposition(TABLE, state, angle)
    assert_reachable(state, pos, angle)
    move = math.dist(pos, (L / 2, W / 2))
    assert least_move - 1e-9 <= move <= least_move + REPOSITION_STEP


def test_reposition_around_a_blocking_ball():
    x, y = NEAR_BOTTOM
    state = lone(x, y, b1=(x, y - 0.1))
    assert not admissible(TABLE, state, math.pi / 2)
    pos = reposition(TABLE, state, math.pi / 2)
    assert_reachable(state, pos, math.pi / 2)
    # The cue line x = const must pass R + tip_radius beside ball 1.
    assert CLEAR - 1e-9 <= math.dist(pos, (x, y)) <= CLEAR + REPOSITION_STEP


def test_reposition_keeps_a_reachable_ball_where_it_is():
    state = lone(*NEAR_BOTTOM)
    assert reposition(TABLE, state) == NEAR_BOTTOM
    assert reposition(TABLE, state, math.pi / 2) == NEAR_BOTTOM


def test_reposition_without_any_reachable_spot_raises():
    nowhere = RobotProfile(l_min=0.0, l_max=0.01)  # closer to a cushion than a ball can lie
    with pytest.raises(ValueError, match="no legal cue-ball position"):
        reposition(TABLE, lone(L / 2, W / 2), profile=nowhere, step=0.02)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"l_min": -0.01}, "l_min"),
        ({"l_max": math.nan}, "l_max"),
        ({"cue_length": math.inf}, "cue_length"),
        ({"tip_radius": -1e-3}, "tip_radius"),
        ({"l_min": 0.5, "l_max": 0.4}, "l_min"),
    ],
)
def test_bad_profiles_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RobotProfile(**kwargs)


def test_missing_cue_ball_and_bad_angles_raise():
    no_cue = TableState.from_positions({1: (0.5, 0.5)})
    with pytest.raises(ValueError, match="ball 0"):
        admissible_intervals(TABLE, no_cue)
    with pytest.raises(ValueError, match="angles"):
        admissible(TABLE, lone(*NEAR_BOTTOM), [0.0, math.inf])


def test_kinematic_modes_have_the_wire_names():
    assert [m.value for m in KinematicMode] == [
        "without-repositioning",
        "with-repositioning",
        "without-constraints",
        "deceived",
    ]
    assert KinematicMode("deceived") is KinematicMode.DECEIVED


def test_plot_reach_command_writes_a_png(tmp_path, capsys):
    out = tmp_path / "reach.png"
    assert cli_main(["plot", "reach", "--out", str(out), "--grid", "0.08"]) == 0
    assert out.stat().st_size > 1000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli_main(["plot", "reach", "--out", str(out), "--l-min", "0.5", "--l-max", "0.4"]) == 2
    assert "l_min" in capsys.readouterr().err


def test_admissible_from_is_admissible_with_the_cue_ball_moved():
    """Point by point, ``admissible_from`` answers what ``admissible`` answers for the state
    with the cue ball at that point (the other balls stay)."""
    rng = np.random.default_rng(4)
    state = lone(*NEAR_BOTTOM, b3=(0.9, 0.3), b9=(0.4, 0.5))
    points = rng.uniform([3 * R, 3 * R], [L - 3 * R, W - 3 * R], (60, 2))
    angles = rng.uniform(-math.pi, math.pi, 60)
    got = admissible_from(TABLE, state, points, angles, PROFILE)
    want = [admissible(TABLE, state.with_ball(0, tuple(p)), np.array([a]), PROFILE)[0] for p, a in zip(points, angles)]
    assert got.tolist() == want and 0 < got.sum() < 60
    with pytest.raises(ValueError, match="one length"):
        admissible_from(TABLE, state, points, angles[:5], PROFILE)


def test_reposition_where_finds_the_nearest_accepted_spot():
    """Accept only points beyond x = 0.7: from a cue ball at x = 0.55 the spot found lies
    just past it (within one ring step of the nearest such point), none within 0.1 m."""
    state = lone(*NEAR_BOTTOM)
    xy = reposition_where(TABLE, state, lambda p: p[:, 0] > 0.7, PROFILE)
    assert xy is not None and 0.7 < xy[0] <= 0.7 + 2 * REPOSITION_STEP
    assert math.hypot(xy[0] - NEAR_BOTTOM[0], xy[1] - NEAR_BOTTOM[1]) <= 0.15 + 2 * REPOSITION_STEP
    assert reposition_where(TABLE, state, lambda p: p[:, 0] > 0.7, PROFILE, max_move=0.1) is None

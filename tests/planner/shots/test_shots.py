"""Candidate shots (SPEC §4): ghost-ball aim, cut angle, distances, blocking, targets from
the rules, combinations — on hand-built positions whose geometry is known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import CUE, DEFAULT_PARAMS, EIGHT, Table, TableState, validate_state
from planner.game.state import GameState, Group
from planner.shots.candidates import (
    MAX_CUT_DEFAULT,
    candidate_shots,
    combination_shots,
    segment_blocked,
    shot_layout,
    wrap_angle,
)

TABLE = Table.preset("8ft")
L, W = TABLE.length, TABLE.width
R = DEFAULT_PARAMS.radius
MOUTHS = TABLE.geometry(R).mouths[:, :2]


def state_of(balls: dict[int, tuple[float, float]]) -> TableState:
    state = TableState.from_positions(balls)
    validate_state(TABLE, state)
    return state


def row(cands, ball: int, pocket: int, via: int = -1) -> int:
    (k,) = np.flatnonzero((cands.ball == ball) & (cands.pocket == pocket) & (cands.via == via))
    return int(k)


def test_straight_shot_into_the_side_pocket():
    # Object ball 0.3 m below the top side pocket's mouth, cue ball 0.5 m further down.
    mx, my = MOUTHS[4]
    state = state_of({0: (mx, my - 0.8), 1: (mx, my - 0.3)})
    c = candidate_shots(TABLE, state, [1])
    k = row(c, 1, 4)
    assert c.cut_angle[k] == pytest.approx(0.0, abs=1e-12)
    assert c.aim_angle[k] == pytest.approx(math.pi / 2, abs=1e-12)
    assert c.object_angle[k] == pytest.approx(math.pi / 2, abs=1e-12)
    assert c.d1[k] == pytest.approx(0.5, abs=1e-12)
    assert c.d2[k] == pytest.approx(0.3, abs=1e-12)
    np.testing.assert_allclose(c.ghost[k], (mx, my - 0.3 - 2 * R), atol=1e-12)
    assert c.feasible[k] and not c.cue_blocked[k] and not c.object_blocked[k]
    # The window of clean object-ball directions is symmetric about the straight line.
    lo, hi = c.window[k]
    assert lo < math.pi / 2 < hi
    assert (math.pi / 2 - lo) == pytest.approx(hi - math.pi / 2, abs=1e-12)


def test_thirty_degree_cut_by_hand():
    # Object ball on the diagonal of corner pocket 3; the cue ball 30° off the line of aim.
    mx, my = MOUTHS[3]
    u = np.array([1.0, 1.0]) / math.sqrt(2.0)
    obj = np.array([mx, my]) - 0.45 * u
    ghost = obj - 2 * R * u
    theta = math.radians(45.0 + 30.0)
    cue = ghost - 0.6 * np.array([math.cos(theta), math.sin(theta)])
    c = candidate_shots(TABLE, state_of({0: tuple(cue), 1: tuple(obj)}), [1])
    k = row(c, 1, 3)
    assert math.degrees(c.cut_angle[k]) == pytest.approx(30.0, abs=1e-9)
    assert c.aim_angle[k] == pytest.approx(theta, abs=1e-12)
    assert c.object_angle[k] == pytest.approx(math.pi / 4, abs=1e-12)
    assert c.d2[k] == pytest.approx(0.45, abs=1e-12)
    assert c.d1[k] == pytest.approx(float(np.hypot(*(obj - cue))), abs=1e-12)
    # Law of cosines in the triangle cue, ghost, object: d1² = 0.6² + (2R)² + 2·0.6·2R cos θc.
    assert c.d1[k] ** 2 == pytest.approx(0.36 + 4 * R**2 + 2 * 0.6 * 2 * R * math.cos(math.radians(30)), rel=1e-12)
    assert c.feasible[k]


def fitting_layout(pocket: int, d2: float, cut_deg: float, d1: float):
    """shot_layout with the cut on whichever side keeps the cue ball on the table."""
    for sign in (1.0, -1.0):
        cue, obj = shot_layout(TABLE, pocket, d2=d2, cut=sign * math.radians(cut_deg), d1=d1)
        try:
            return sign * cut_deg, state_of({0: cue, 1: obj})
        except ValueError:
            continue
    raise AssertionError(f"no layout for pocket {pocket}, cut {cut_deg}")


@pytest.mark.parametrize("pocket", range(6))
@pytest.mark.parametrize("cut_deg", [0.0, 25.0, 50.0, 75.0])
def test_shot_layout_is_inverted_by_candidate_shots(pocket, cut_deg):
    cut_deg, state = fitting_layout(pocket, 0.4, cut_deg, 0.7)
    c = candidate_shots(TABLE, state, [1])
    k = row(c, 1, pocket)
    assert math.degrees(c.cut_angle[k]) == pytest.approx(abs(cut_deg), abs=1e-9)
    assert c.d1[k] == pytest.approx(0.7, abs=1e-12)
    assert c.d2[k] == pytest.approx(0.4, abs=1e-12)
    assert c.feasible[k]
    # The sign of the cut: the cue ball's path turns counter-clockwise of the object ball's.
    turn = wrap_angle(c.aim_angle[k] - c.object_angle[k])
    assert np.sign(turn) == np.sign(cut_deg) or cut_deg == 0.0


def test_mirrored_table_gives_mirrored_shots():
    balls = {0: (0.61, 0.33), 3: (1.42, 0.71), 11: (0.95, 0.52), 6: (1.9, 0.2)}
    mirrored = {b: (L - x, y) for b, (x, y) in balls.items()}
    a = candidate_shots(TABLE, state_of(balls), [3, 11, 6])
    b = candidate_shots(TABLE, state_of(mirrored), [3, 11, 6])
    swap = np.array([2, 1, 0, 5, 4, 3])  # pocket p ↔ its mirror image across x = L/2
    for k in range(len(a)):
        m = row(b, a.ball[k], swap[a.pocket[k]])
        for name in ("cut_angle", "d1", "d2"):
            assert getattr(b, name)[m] == pytest.approx(getattr(a, name)[k], abs=1e-12)
        assert wrap_angle(b.aim_angle[m] - (math.pi - a.aim_angle[k])) == pytest.approx(0.0, abs=1e-12)
        for name in ("cue_blocked", "object_blocked", "reachable", "ghost_legal", "playable", "feasible"):
            assert getattr(b, name)[m] == getattr(a, name)[k], name


def test_a_ball_on_the_cue_balls_path_blocks_it_and_one_beside_it_does_not():
    mx, my = MOUTHS[4]
    cue, obj = (mx, my - 0.9), (mx, my - 0.3)
    free = candidate_shots(TABLE, state_of({0: cue, 1: obj}), [1])
    k = row(free, 1, 4)
    assert free.feasible[k]
    on_path = candidate_shots(TABLE, state_of({0: cue, 1: obj, 9: (mx + 0.02, my - 0.6)}), [1])
    assert on_path.cue_blocked[k] and not on_path.object_blocked[k]
    assert on_path.playable[k] and not on_path.feasible[k]  # a partial block is for the AAD to judge
    # Exactly 2R beside the path (the balls would just graze): not blocked; a hair closer: blocked.
    beside = candidate_shots(TABLE, state_of({0: cue, 1: obj, 9: (mx + 2 * R, my - 0.6)}), [1])
    assert not beside.cue_blocked[k] and beside.feasible[k]
    closer = candidate_shots(TABLE, state_of({0: cue, 1: obj, 9: (mx + 2 * R - 1e-6, my - 0.6)}), [1])
    assert closer.cue_blocked[k]


def test_a_ball_between_object_ball_and_pocket_blocks_the_object_path():
    mx, my = MOUTHS[4]
    c = candidate_shots(TABLE, state_of({0: (mx, my - 0.9), 1: (mx, my - 0.4), 12: (mx - 0.01, my - 0.2)}), [1])
    k = row(c, 1, 4)
    assert c.object_blocked[k] and not c.cue_blocked[k] and not c.feasible[k]
    # A ball behind the cue ball blocks nothing.
    c = candidate_shots(TABLE, state_of({0: (mx, my - 0.9), 1: (mx, my - 0.4), 12: (mx, my - 1.0)}), [1])
    assert c.feasible[k]


def test_cut_angle_limit_and_impossible_cuts():
    mx, my = MOUTHS[4]
    # Cue ball level with the object ball: pocket 4 is a 90° cut away, not playable.
    c = candidate_shots(TABLE, state_of({0: (mx - 0.5, my - 0.3), 1: (mx, my - 0.3)}), [1])
    k = row(c, 1, 4)
    assert c.cut_angle[k] > math.radians(85)
    assert not c.playable[k]
    cue, obj = shot_layout(TABLE, 3, d2=0.5, cut=math.radians(70), d1=0.6)
    c = candidate_shots(TABLE, state_of({0: cue, 1: obj}), [1])
    assert c.playable[row(c, 1, 3)]
    c = candidate_shots(TABLE, state_of({0: cue, 1: obj}), [1], max_cut=math.radians(60))
    assert not c.playable[row(c, 1, 3)]


def test_a_ball_on_the_rail_cannot_be_cut_away_from_it():
    # Frozen on the bottom rail: along the rail into corner 0 is a shot, across the table
    # into the top pockets would need the cue ball inside the cushion.
    obj = (0.7, R)
    c = candidate_shots(TABLE, state_of({0: (1.3, 0.05), 1: obj}), [1])
    assert c.ghost_legal[row(c, 1, 0)] and c.playable[row(c, 1, 0)]
    for pocket in (3, 4, 5):
        k = row(c, 1, pocket)
        assert not c.ghost_legal[k] and not c.playable[k]


def test_side_pocket_along_the_rail_has_no_window():
    # A ball frozen on the bottom rail sees the side pocket's near jaw square on: the gap
    # is closed, so pocket 1 is not reachable; from 0.2 m off the rail it is.
    c = candidate_shots(TABLE, state_of({0: (0.3, 0.3), 1: (0.6, R)}), [1])
    k = row(c, 1, 1)
    assert np.isnan(c.window[k]).all() and not c.reachable[k] and not c.playable[k]
    c = candidate_shots(TABLE, state_of({0: (0.3, 0.5), 1: (0.9, 0.2)}), [1])
    k = row(c, 1, 1)
    lo, hi = c.window[k]
    assert lo < c.object_angle[k] < hi and c.reachable[k]


def test_order_shape_and_first_ball():
    state = state_of({0: (0.5, 0.5), 2: (1.0, 0.3), 7: (1.5, 0.8), 13: (1.2, 0.6)})
    c = candidate_shots(TABLE, state, [13, 2, 7, 2])
    assert len(c) == 18
    np.testing.assert_array_equal(c.ball, np.repeat([13, 2, 7], 6))
    np.testing.assert_array_equal(c.pocket, np.tile(np.arange(6), 3))
    np.testing.assert_array_equal(c.first_ball, c.ball)
    assert not c.is_combination.any()
    part = c.take(c.pocket == 3)
    np.testing.assert_array_equal(part.ball, [13, 2, 7])
    np.testing.assert_array_equal(part.cue_xy, np.tile([0.5, 0.5], (3, 1)))


def test_targets_come_from_the_rules_and_the_8_only_once_the_group_is_cleared():
    positions = {0: (0.5, 0.55), 3: (1.2, 0.3), 8: (1.6, 0.6), 10: (1.0, 0.9)}

    def game(balls, groups=(Group.SOLIDS, Group.STRIPES)):
        return GameState(
            balls=state_of(balls), groups=groups, to_move=0, ball_in_hand=False, strokes=5,
            is_break=False, winner=None, draw=False, table=TABLE,
        )

    g = game(positions)
    assert g.targets() == (3,)
    c = candidate_shots(TABLE, g.balls, g.targets())
    assert set(c.ball) == {3} and EIGHT not in c.ball
    assert game(positions).targets(1) == (10,)
    cleared = game({b: xy for b, xy in positions.items() if b != 3})
    assert cleared.targets() == (EIGHT,)
    c = candidate_shots(TABLE, cleared.balls, cleared.targets())
    np.testing.assert_array_equal(c.ball, np.full(6, EIGHT))
    open_table = game(positions, (Group.OPEN, Group.OPEN))
    assert open_table.targets() == (3, 10)


@pytest.mark.parametrize("seed", range(4))
def test_combination_shots_are_the_combinations_of_candidate_shots(seed):
    """``combination_shots`` alone equals the combination rows of ``candidate_shots(...,
    combinations=True)``, field by field and in order; one target has none; its targets
    are checked as ``candidate_shots`` checks them."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform((0.1, 0.1), (L - 0.1, W - 0.1), (8, 2))
    state = TableState.from_positions({b: tuple(xy[i]) for i, b in enumerate((0, 1, 2, 3, 9, 10, 11, 8))})
    both = candidate_shots(TABLE, state, [1, 2, 3, 8], combinations=True)
    alone = combination_shots(TABLE, state, [1, 2, 3, 8])
    rows = np.flatnonzero(both.via >= 0)
    assert len(alone) == len(rows) == 4 * 3 * 6
    for f in ("ball", "via", "pocket", "aim_angle", "cut_angle", "cut_angle2", "d1", "d_via", "d2", "feasible"):
        np.testing.assert_array_equal(getattr(alone, f), getattr(both, f)[rows])
    assert len(combination_shots(TABLE, state, [2])) == 0
    with pytest.raises(ValueError, match="targets: ball 4 is not on the table"):
        combination_shots(TABLE, state, [1, 4])


def test_combinations_are_switchable_and_a_straight_combination_has_no_cut():
    mx, my = MOUTHS[4]
    balls = {0: (mx, my - 1.0), 5: (mx, my - 0.6), 1: (mx, my - 0.3)}
    direct = candidate_shots(TABLE, state_of(balls), [1, 5])
    assert not direct.is_combination.any() and len(direct) == 12
    both = candidate_shots(TABLE, state_of(balls), [1, 5], combinations=True)
    assert len(both) == 12 + 2 * 6
    np.testing.assert_array_equal(both.via[:12], -1)
    k = row(both, 1, 4, via=5)
    assert both.first_ball[k] == 5
    assert both.cut_angle[k] == pytest.approx(0.0, abs=1e-12)
    assert both.cut_angle2[k] == pytest.approx(0.0, abs=1e-12)
    assert both.d1[k] == pytest.approx(0.4, abs=1e-12)
    assert both.d_via[k] == pytest.approx(0.3, abs=1e-12)
    assert both.d2[k] == pytest.approx(0.3, abs=1e-12)
    np.testing.assert_allclose(both.ghost[k], (mx, my - 0.6 - 2 * R), atol=1e-12)
    assert both.feasible[k]
    # The direct shot at 1 is blocked by 5; the combination through 5 is not.
    assert direct.cue_blocked[row(direct, 1, 4)]
    # A combination with a cut on the second ball: the first cut follows from the ghost of B.
    balls = {0: (mx - 0.3, my - 1.0), 5: (mx - 0.15, my - 0.6), 1: (mx, my - 0.3)}
    c = candidate_shots(TABLE, state_of(balls), [1, 5], combinations=True)
    k = row(c, 1, 4, via=5)
    ghost_b = np.array([mx, my - 0.3 - 2 * R])
    w = ghost_b - np.array([mx - 0.15, my - 0.6])
    assert c.cut_angle2[k] == pytest.approx(abs(math.atan2(w[0], w[1])), abs=1e-12)
    assert c.cut_angle[k] > 0


def test_bad_input_names_the_problem():
    state = state_of({0: (0.5, 0.5), 1: (1.0, 0.5)})
    with pytest.raises(ValueError, match="targets: 0"):
        candidate_shots(TABLE, state, [CUE])
    with pytest.raises(ValueError, match="ball 4 is not on the table"):
        candidate_shots(TABLE, state, [4])
    with pytest.raises(ValueError, match="max_cut"):
        candidate_shots(TABLE, state, [1], max_cut=2.0)
    with pytest.raises(ValueError, match="cue ball"):
        candidate_shots(TABLE, TableState.from_positions({1: (1.0, 0.5)}), [1])
    with pytest.raises(ValueError, match="d1"):
        shot_layout(TABLE, 0, d2=0.3, cut=0.0, d1=0.01)
    with pytest.raises(ValueError, match="cut"):
        shot_layout(TABLE, 0, d2=0.3, cut=2.0, d1=0.5)
    assert MAX_CUT_DEFAULT < math.pi / 2


def _distance_to_segment(p, a, b) -> float:
    """Closed form, one point at a time: the reference ``segment_blocked`` must agree with."""
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / L2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def test_segment_blocked_is_the_distance_to_the_segment_below_the_clearance():
    """Random segments and tables (one per row or one for all, balls off the table, some
    excluded): blocked exactly where a counted ball lies nearer than the clearance (less
    1e-9 m) to the segment, a point segment included."""
    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(1, 12))
        balls = rng.uniform(0, 2.3, (n, 16, 2) if trial % 2 else (16, 2))
        balls[rng.random(balls.shape[:-1]) < 0.2] = np.nan
        start, end = rng.uniform(0, 2.3, (n, 2)), rng.uniform(0, 2.3, (n, 2))
        end[0] = start[0] if trial % 5 == 0 else end[0]
        exclude = rng.random((n, 16) if trial % 3 else (1, 16)) < 0.3
        clearance = 2 * R * float(rng.uniform(1, 6))
        got = segment_blocked(start, end, balls, exclude, clearance)
        for i in range(n):
            table = balls[i] if balls.ndim == 3 else balls
            skip = exclude[i] if len(exclude) > 1 else exclude[0]
            want = any(not skip[b] and not np.isnan(table[b, 0])
                       and _distance_to_segment(table[b], start[i], end[i]) < clearance - 1e-9 for b in range(16))
            assert got[i] == want, (trial, i)


def test_a_ball_frozen_beside_a_path_does_not_block_it():
    balls = np.full((16, 2), np.nan)
    balls[CUE] = (0.5, 0.5)
    balls[1] = (1.0, 0.5 + 2 * R)
    balls[2] = (1.2, 0.5 - 2 * R + 1e-6)  # a micrometre inside the path: blocks
    path = (np.array([[0.3, 0.5]]), np.array([[1.5, 0.5]]))
    exclude = np.zeros((1, 16), bool)
    exclude[0, [CUE, 2]] = True
    assert not segment_blocked(*path, balls, exclude, 2 * R)[0]
    exclude[0, 2] = False
    assert segment_blocked(*path, balls, exclude, 2 * R)[0]

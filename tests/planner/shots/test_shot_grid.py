"""The compiled shot grid equals the reference implementations it stands in for:
shots.candidate_shots (blocking, cut, table side, ghost legality), aad.geometric_aad without impulse (the
window and θaim), kinematics.admissible (reach at θaim), and the judges' probabilities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import Stroke, Table, TableState, break_stroke, rack, simulate
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.human.model import HumanModel
from planner.robot.reach import admissible
from planner.shots import grid as grid_kernels
from planner.shots.actions import best_probability, placement_spots
from planner.shots.candidates import MAX_CUT_DEFAULT, candidate_shots, pocket_outward
from planner.shots.geometric_aad import geometric_aad
from planner.shots.grid import GridGeometry, best_shot, best_shot_hand, ps_code, shot_grid
from planner.shots.judge import Judge
from planner.shots.probability import PocketProbabilityMap

TABLE = Table.preset("8ft")
ALL = sum(1 << b for b in range(1, 16))
LAPSING = HumanModel(fp=PocketProbabilityMap(0.36, 0.27, ceiling=0.94))  # a fitted lapse rate of 0.06


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(0)
    out = []
    for seed in range(12):
        s = rack(TABLE, seed)
        broken = simulate(TABLE, s, break_stroke(TABLE, s)).final
        if not broken.has(0):
            continue
        for _ in range(3):
            shot = simulate(TABLE, broken, Stroke(float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(0.1, 0.5))))
            if shot.final.has(0):
                out.append(shot.final)
    assert len(out) >= 20
    return out


def _reference(state):
    targets = [b for b in range(1, 16) if state.has(b)]
    c = candidate_shots(TABLE, state, targets)
    lo, hi, aim = geometric_aad(TABLE, c)
    mouth = TABLE.geometry(0.028575).mouths[c.pocket, :2]
    side = np.einsum("ij,ij->i", c.object_xy - mouth, pocket_outward(TABLE, 0.028575)[c.pocket]) < 0
    ok = side & ~np.isnan(aim) & ~c.cue_blocked & ~c.object_blocked & (c.cut_angle < MAX_CUT_DEFAULT) & c.ghost_legal
    return c, lo, hi, aim, ok


def test_grid_matches_candidate_shots_and_geometric_aad(states):
    geom = GridGeometry.build(TABLE)
    pos = np.stack([s.positions for s in states])
    grid = shot_grid(geom, pos, np.full(len(states), ALL, np.int64))
    checked = 0
    for n, state in enumerate(states):
        c, lo, hi, aim, ok = _reference(state)
        got = grid.ok[n, c.ball, c.pocket]
        np.testing.assert_array_equal(got, ok)
        rows = np.flatnonzero(ok)
        np.testing.assert_allclose(grid.aim[n, c.ball[rows], c.pocket[rows]], aim[rows], atol=1e-9)
        np.testing.assert_allclose(grid.lo[n, c.ball[rows], c.pocket[rows]], lo[rows], atol=1e-9)
        np.testing.assert_allclose(grid.hi[n, c.ball[rows], c.pocket[rows]], hi[rows], atol=1e-9)
        np.testing.assert_allclose(grid.cut[n, c.ball[rows], c.pocket[rows]], c.cut_angle[rows], atol=1e-12)
        np.testing.assert_allclose(grid.d1[n, c.ball[rows], c.pocket[rows]], c.d1[rows], atol=1e-12)
        np.testing.assert_allclose(grid.d2[n, c.ball[rows], c.pocket[rows]], c.d2[rows], atol=1e-12)
        checked += len(rows)
    assert checked > 50


def test_reach_in_the_grid_is_kinematics_admissible(states):
    geom = GridGeometry.build(TABLE)
    pos = np.stack([s.positions for s in states])
    free = shot_grid(geom, pos, np.full(len(states), ALL, np.int64))
    reach = shot_grid(geom, pos, np.full(len(states), ALL, np.int64), np.ones(len(states), bool))
    both = 0
    for n, state in enumerate(states):
        b, p = np.nonzero(free.ok[n])
        expect = admissible(TABLE, state, free.aim[n, b, p])
        np.testing.assert_array_equal(reach.ok[n, b, p], expect)
        both += int(expect.sum())
    assert both > 0  # some shots are reachable, some not
    assert reach.ok.sum() < free.ok.sum()


def test_target_masks_select_balls(states):
    geom = GridGeometry.build(TABLE)
    pos = np.stack([s.positions for s in states])
    only3 = shot_grid(geom, pos, np.full(len(states), 1 << 3, np.int64))
    assert not only3.ok[:, [b for b in range(16) if b != 3]].any()


@pytest.mark.parametrize("judge", [
    Judge("robot", ROBOT_DEFAULT), Judge("rational", HUMAN_DEFAULT), Judge("human", HUMAN_DEFAULT, HumanModel()),
    Judge("human", HUMAN_DEFAULT, LAPSING), Judge("robot", ROBOT_DEFAULT, constrained=True),
])
def test_best_probability_is_the_max_of_the_grid(states, judge):
    geom = GridGeometry.build(TABLE)
    pos = np.stack([s.positions for s in states])
    masks = np.full(len(states), ALL, np.int64)
    grid = shot_grid(geom, pos, masks, np.full(len(states), judge.constrained))
    expect = judge.grid_probability(grid).reshape(len(states), -1).max(axis=1)
    np.testing.assert_allclose(best_probability(judge, geom, pos, masks), expect, atol=1e-12)
    for threads in (2, 3, 64):  # split over numba threads (more threads than states too): the same numbers
        assert np.array_equal(best_probability(judge, geom, pos, masks, threads), best_probability(judge, geom, pos, masks))


@pytest.mark.parametrize("judge", [
    Judge("robot", ROBOT_DEFAULT), Judge("human", HUMAN_DEFAULT, HumanModel()),
    Judge("robot", ROBOT_DEFAULT, constrained=True),
])
def test_ball_in_hand_trials_equal_the_moved_states(states, judge):
    """best_shot_hand (object sides once per state) gives exactly best_shot over the states
    with the cue ball moved to each trial spot, on any number of threads; an unsorted
    owner is refused."""
    geom = GridGeometry.build(TABLE)
    pos = np.stack([s.positions for s in states])
    masks = np.full(len(states), ALL & ~(1 << 8), np.int64)
    owner, spots = placement_spots(TABLE, pos, masks, backoffs=(0.25,), nearest_pocket=True)
    assert len(owner) > 5 * len(states) and (np.diff(owner) >= 0).all()
    moved = pos[owner].copy()
    moved[:, 0] = spots
    reach = np.full(len(states), judge.constrained)
    expect = best_shot(geom, moved, masks[owner], reach[owner], judge.kernel_code())
    assert expect.max() > 0.0
    for threads in (1, 2, 7):
        got = best_shot_hand(geom, pos, masks, reach, judge.kernel_code(), owner, spots, threads)
        assert np.array_equal(got, expect)
    with pytest.raises(ValueError, match="owner must be sorted"):
        best_shot_hand(geom, pos, masks, reach, judge.kernel_code(), owner[::-1], spots[::-1])


def test_a_ball_frozen_on_a_rail_cannot_be_cut_away_from_it():
    """A ball on the foot rail: the pockets along that rail stay playable (the ghost ball
    fits at a window edge), a pocket across the table does not (its ghost ball would stand
    inside the cushion) — as shots.ghost_legal, on states built around rail balls."""
    R = 0.028575
    geom = GridGeometry.build(TABLE)
    L, W = TABLE.length, TABLE.width
    states = []
    for frac in (0.3, 0.5, 0.7):
        for cue in ((0.5 * L, 0.5 * W), (0.3 * L, 0.2 * W), (0.8 * L, 0.6 * W)):
            # ball 3 frozen on the y = 0 rail, ball 11 frozen on the x = L rail
            states.append(TableState.from_positions({0: cue, 3: (frac * L, R), 11: (L - R, frac * W)}))
    pos = np.stack([s.positions for s in states])
    grid = shot_grid(geom, pos, np.full(len(states), ALL, np.int64))
    mouths = TABLE.geometry(R).mouths[:, :2]
    far_side = int(np.argmax(mouths[:, 1] - np.abs(mouths[:, 0] - 0.5 * L)))  # the side pocket at y = W
    along = np.flatnonzero(mouths[:, 1] < 0.5 * W)  # the pockets on ball 3's rail
    illegal = along_ok = 0
    for n, state in enumerate(states):
        c, _, _, _, ok = _reference(state)
        np.testing.assert_array_equal(grid.ok[n, c.ball, c.pocket], ok)  # both ways, ghost legality included
        illegal += int((~c.ghost_legal).sum())
        assert not grid.ok[n, 3, far_side]  # straight across, away from the rail: never
        along_ok += int(grid.ok[n, 3, along].any())
    assert illegal > 0
    assert along_ok >= len(states) // 2  # along its rail the frozen ball stays playable (window edge)


PH_STEEP = HumanModel().kernel_code().copy()  # κh with cos θc's exponent falling below 0: no bound
PH_STEEP[4] = -10.0  # c31


@pytest.mark.parametrize("code", [ps_code(ROBOT_DEFAULT.sigma_theta), ps_code(0.02), ps_code(1e-5),
                                  HumanModel().kernel_code(), LAPSING.kernel_code(), PH_STEEP],
                         ids=["ps", "ps-wide", "ps-sharp", "ph", "ph-ceiling", "ph-steep"])
def test_shots_skipped_by_the_bound_could_not_have_won(states, code):
    """The leaf kernels skip a shot's object side (``_pre_bound``) or its cue side
    (``_bound``, ``_ph_bound``) when its bound does not beat the best so far.  The law
    behind it: every finished shot's value lies below both bounds (where bounds are claimed
    at all), the later no looser than the earlier; and the best computed with the skipping
    equals, bit for bit, the max over every shot finished by the same compiled steps."""
    geom = GridGeometry.build(TABLE)
    args = geom.kernel_args()
    mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut, reach, legal = args
    prune = grid_kernels._prunable(code, max_cut)
    assert prune == (code is not PH_STEEP)
    spans = grid_kernels._pocket_spans(mouths, jaws)
    res = np.empty(grid_kernels.RES_LEN)
    finished, best = 0, []
    for s in states:
        pos = s.positions
        top = 0.0
        for b in range(1, 16):
            if not s.has(b):
                continue
            for p in range(6):
                before = grid_kernels._pre_bound(pos, b, p, mouths, spans, jaw_clear, R, code)
                if not grid_kernels._object_side(pos, b, p, mouths, outward, jaws, jaw_clear, R, length, width, legal, res):
                    continue
                d1 = math.hypot(pos[b, 0] - pos[0, 0], pos[b, 1] - pos[0, 1])
                after = (grid_kernels._bound(res, d1, R, code) if code[0] == 0.0
                         else grid_kernels._ph_bound(d1, res[5], code))
                if grid_kernels._cue_side(pos, b, False, jaws, jaw_tip, R, length, width, max_cut, reach, res):
                    value = grid_kernels._value(res, code)
                    finished += 1
                    top = max(top, value)
                    if prune:
                        assert value < after <= before + 1e-9, (b, p, value, after, before)
        best.append(top)
    assert finished > 5 * len(states)
    got = best_shot(geom, np.stack([s.positions for s in states]), np.full(len(states), ALL, np.int64),
                    np.zeros(len(states), bool), code)
    assert np.array_equal(got, np.array(best))

"""A node's candidate strokes (planner.shots.actions): a search level's states judged in one
vectorised pass give, state by state, exactly what each state's own straightforward
computation gives (the candidates, the geometric AAD with throw, the judge, the ranking)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import CUE, Stroke, Table, TableState, break_stroke, rack, simulate
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.human.model import HumanModel
from planner.robot.reach import admissible, admissible_intervals
from planner.shots.actions import (
    KIND_POT,
    SAFETY_IMPULSES,
    pot_actions,
    pot_actions_many,
    safety_actions,
    safety_actions_many,
)
from planner.shots.candidates import MAX_CUT_DEFAULT, candidate_shots, pocket_outward
from planner.shots.geometric_aad import default_impulse, geometric_aad
from planner.shots.judge import Judge, JudgeKind
from planner.shots.probability import pocket_probability, pocket_probability_within

TABLE = Table.preset("8ft")
R = 0.028575
SOLIDS, STRIPES = sum(1 << b for b in range(1, 8)), sum(1 << b for b in range(9, 16))
JUDGES = [
    Judge(JudgeKind.ROBOT, ROBOT_DEFAULT),
    Judge(JudgeKind.ROBOT, ROBOT_DEFAULT, constrained=True),
    Judge(JudgeKind.HUMAN, HUMAN_DEFAULT, HumanModel()),
    Judge(JudgeKind.RATIONAL, HUMAN_DEFAULT),
]


@pytest.fixture(scope="module")
def tables():
    """Broken racks and the tables a random stroke later leaves (cue ball on), with a
    target mask each: solids, stripes, or the 8 alone."""
    rng = np.random.default_rng(3)
    states, masks = [], []
    for seed in range(10):
        s = rack(TABLE, seed)
        broken = simulate(TABLE, s, break_stroke(TABLE, s)).final
        for _ in range(3):
            shot = simulate(TABLE, broken, Stroke(float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(0.1, 0.5))))
            if shot.final.has(CUE):
                states.append(shot.final)
                masks.append(int(rng.choice([SOLIDS, STRIPES, 1 << 8])))
    assert len(states) >= 20
    return states, np.array(masks, np.int64)


def _reference_pots(state, mask, judge, limit, intensities):
    """One state's pots computed the plain way."""
    targets = [b for b in range(1, 16) if (mask >> b) & 1 and state.has(b)]
    if not targets:
        return np.zeros((0, 4)), np.zeros(0), {k: np.zeros(0) for k in ("ball", "pocket", "half_width")}
    c = candidate_shots(TABLE, state, targets)
    imp = default_impulse(c, skill=judge.skill)
    lo, hi, aim = geometric_aad(TABLE, c, impulse=imp)
    mouth = TABLE.geometry(R).mouths[c.pocket, :2]
    side = np.einsum("ij,ij->i", c.object_xy - mouth, pocket_outward(TABLE, R)[c.pocket]) < 0
    ok = side & c.ghost_legal & ~np.isnan(aim) & ~c.cue_blocked & ~c.object_blocked & (c.cut_angle < MAX_CUT_DEFAULT)
    rows = np.flatnonzero(ok)
    if judge.kind == JudgeKind.HUMAN:
        prob = judge.model.pocket_probability(c.d1[rows], c.d2[rows], c.cut_angle[rows])
    elif judge.constrained:
        adm = admissible_intervals(TABLE, state, judge.profile)
        prob = np.array([pocket_probability_within(lo[r], hi[r], aim[r], judge.skill.sigma_theta, adm) for r in rows])
    else:
        prob = pocket_probability(lo[rows], hi[rows], aim[rows], judge.skill.sigma_theta)
    keep = prob > 0
    rows, prob = rows[keep], prob[keep]
    order = np.argsort(-prob, kind="stable")[:limit]
    rows, prob = rows[order], prob[order]
    m = len(intensities)
    strokes = np.zeros((len(rows) * m, 4))
    strokes[:, 0] = np.repeat(aim[rows], m)
    strokes[:, 1] = judge.skill.clip_impulse(np.repeat(imp[rows], m) * np.tile(intensities, len(rows)))
    rest = {"ball": c.ball[rows], "pocket": c.pocket[rows], "half_width": 0.5 * (hi[rows] - lo[rows])}
    return strokes, np.repeat(prob, m), {k: np.repeat(v, m) for k, v in rest.items()}


@pytest.mark.parametrize("judge", JUDGES, ids=lambda j: f"{j.kind.value}{'-reach' if j.constrained else ''}")
def test_a_level_of_states_gets_each_states_own_pots(tables, judge):
    states, masks = tables
    intensities = (0.7, 1.0, 1.4)
    many = pot_actions_many(TABLE, states, masks, judge, 4, intensities)
    assert len(many) == len(states)
    assert sum(len(a) for a in many) >= 2 * len(states)  # the level has pots to compare
    for state, mask, acts in zip(states, masks.tolist(), many):
        strokes, prob, rest = _reference_pots(state, mask, judge, 4, intensities)
        assert np.array_equal(acts.strokes, strokes)
        assert np.array_equal(acts.prob, prob)
        assert np.array_equal(acts.ball, rest["ball"]) and np.array_equal(acts.pocket, rest["pocket"])
        assert np.array_equal(acts.half_widths(), rest["half_width"]) and not acts.stance.any()
        assert (acts.kind == KIND_POT).all() and len(acts) <= 4 * len(intensities)
        assert (np.diff(acts.prob[:: len(intensities)]) <= 0).all()  # best first
        assert all((mask >> int(b)) & 1 for b in acts.ball)


def _reference_safeties(state, mask, judge, limit):
    pos = state.positions
    cue = pos[CUE]
    own = [b for b in range(1, 16) if (mask >> b) & 1 and state.has(b)]
    own.sort(key=lambda b: math.hypot(*(pos[b] - cue)))
    clear = []
    for b in own:  # no other centre within 2R of the path cue → ball
        seg = pos[b] - cue
        t = np.clip(((pos - cue) @ seg) / (seg @ seg), 0, 1)
        gap = np.hypot(*(pos - cue - t[:, None] * seg).T)
        others = [k for k in range(1, 16) if k != b and state.has(k)]
        if all(gap[k] >= 2 * R - 1e-9 for k in others):
            clear.append(math.atan2(seg[1], seg[0]))
    angles = np.array(clear) if clear else np.linspace(-math.pi, math.pi, 16, endpoint=False)
    if judge.constrained:
        angles = angles[admissible(TABLE, state, angles, judge.profile)]
    return angles[:limit]


@pytest.mark.parametrize("judge", JUDGES[:2], ids=["free", "reach"])
def test_a_level_of_states_gets_each_states_own_safeties(tables, judge):
    states, masks = tables
    many = safety_actions_many(TABLE, states, masks, judge, 3)
    m = len(SAFETY_IMPULSES)
    for state, mask, acts in zip(states, masks.tolist(), many):
        angles = _reference_safeties(state, mask, judge, 3)
        if len(angles) == 0 and judge.constrained:  # no reachable hit: the middle of each reachable sector
            sectors = admissible_intervals(TABLE, state, judge.profile)
            assert len(acts) == len(SAFETY_IMPULSES) * min(3, len(sectors))
            assert admissible(TABLE, state, acts.strokes[:, 0], judge.profile).all()
            continue
        assert np.array_equal(acts.strokes[::m, 0], angles)
        assert np.array_equal(acts.strokes[:, 1], np.tile(judge.skill.clip_impulse(np.array(SAFETY_IMPULSES)), len(angles)))
        assert np.array_equal(safety_actions(TABLE, state, mask, judge, 3).strokes, acts.strokes)


def test_a_state_without_targets_or_limit_has_no_pots(tables):
    states, _ = tables
    judge = JUDGES[0]
    none = pot_actions_many(TABLE, states[:3], np.zeros(3, np.int64), judge, 4)
    assert [len(a) for a in none] == [0, 0, 0]
    assert [len(a) for a in pot_actions_many(TABLE, states[:3], np.full(3, SOLIDS), judge, 0)] == [0, 0, 0]
    assert pot_actions_many(TABLE, [], np.zeros(0, np.int64), judge, 4) == []


def test_a_state_with_its_cue_ball_off_the_table_is_named(tables):
    states, masks = tables
    off = states[1].with_ball(CUE, None)
    with pytest.raises(ValueError, match=r"positions\[1\].*cue ball"):
        pot_actions_many(TABLE, [states[0], off], masks[:2], JUDGES[0], 4)


def test_combinations_join_the_root_pots_only_where_no_direct_pot_is_good():
    """A straight combination 5 → 1 into pocket 4 (the direct shot at 1 is blocked by 5):
    offered, best first, aimed so that played as planned it pockets 1 off 5, where the
    best direct pot's chance is below the threshold; never at threshold 0 or None."""
    mouths = TABLE.geometry(R).mouths[:, :2]
    mx, my = mouths[4]
    state = TableState.from_positions({0: (mx, my - 1.0), 5: (mx, my - 0.6), 1: (mx, my - 0.3)})
    judge = Judge(JudgeKind.ROBOT, ROBOT_DEFAULT)
    mask = (1 << 1) | (1 << 5)
    plain = pot_actions(TABLE, state, mask, judge, 8, (0.8, 1.0), simulated=True)
    assert not ((plain.ball == 1) & (plain.pocket == 4)).any()
    never = pot_actions(TABLE, state, mask, judge, 8, (0.8, 1.0), simulated=True, indirect_below=0.0)
    np.testing.assert_array_equal(never.strokes, plain.strokes)
    both = pot_actions(TABLE, state, mask, judge, 8, (0.8, 1.0), simulated=True, indirect_below=1.0)
    assert np.all(np.diff(both.prob[::2]) <= 0) and np.all(both.prob[::2] == both.prob[1::2])
    k = int(np.flatnonzero((both.ball == 1) & (both.pocket == 4))[0])
    assert both.prob[k] > 0.5 and both.simulations > plain.simulations
    res = simulate(TABLE, state, Stroke(*both.strokes[k]), record=True)
    assert not res.final.has(1) and res.final.has(CUE)
    first = next(e for e in res.events if e.kind == "ball")
    assert set(first.balls) == {0, 5}

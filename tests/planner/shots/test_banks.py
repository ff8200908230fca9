"""One-rail banks (planner.shots.banks.bank_shots): the object ball aimed at the
pocket mirrored in a cushion line, found by the simulated AAD where the real rebound pots,
and offered at the root where no direct pot is good."""

from __future__ import annotations

import numpy as np
import pytest

from physics import CUE, DEFAULT_PARAMS, Stroke, Table, TableState, simulate
from planner.game.skill import ROBOT_DEFAULT
from planner.shots.actions import pot_actions
from planner.shots.banks import bank_shots, cushion_lines, object_window
from planner.shots.geometric_aad import default_impulse
from planner.shots.judge import Judge, JudgeKind
from planner.shots.simulated_aad import simulated_aad

TABLE = Table.preset("8ft")
R = DEFAULT_PARAMS.radius
MOUTHS = TABLE.geometry(R).mouths[:, :2]


def test_a_bank_aims_at_the_mirrored_pocket_and_bounces_on_the_cushion_proper():
    state = TableState.from_positions({CUE: (0.5, 0.5), 1: (1.0, 0.75)})
    c = bank_shots(TABLE, state, [1])
    lines = cushion_lines(TABLE, R)
    assert len(c) and (c.bank >= 0).all() and (c.via == -1).all()
    for k in range(len(c)):
        axis, at = lines[c.bank[k]]
        axis = int(axis)
        image = c.aim_point[k].copy()
        image[axis] = 2 * at - image[axis]
        toward = image - c.object_xy[k]
        assert c.object_angle[k] == pytest.approx(np.arctan2(toward[1], toward[0]), abs=1e-12)
        s = (at - c.object_xy[k, axis]) / toward[axis]
        bounce = c.object_xy[k] + s * toward
        assert 0 < s < 1 and np.min(np.hypot(*(MOUTHS - bounce).T)) > 0.15
        assert abs(c.aim_point[k, axis] - at) > 0.1  # never along the cushion the pocket lies on
        assert c.d2[k] == pytest.approx(np.hypot(*(bounce - c.object_xy[k])) + np.hypot(*(c.aim_point[k] - bounce)))
    # the window seen from the ball is the mirror of the direct window seen from its image
    np.testing.assert_allclose(object_window(c, TABLE, DEFAULT_PARAMS), c.window)
    with pytest.raises(ValueError, match="targets"):
        bank_shots(TABLE, state, [2])


def test_the_simulated_aad_finds_where_a_bank_pots():
    state = TableState.from_positions({CUE: (0.5, 0.5), 1: (1.0, 0.75)})
    c = bank_shots(TABLE, state, [1])
    imp = default_impulse(c)
    res = simulated_aad(TABLE, state, c, impulse=imp, rows=np.flatnonzero(c.feasible))
    found = np.flatnonzero(~res.empty)
    assert len(found)
    for k in found:
        out = simulate(TABLE, state, Stroke(float(res.theta_m[k]), float(imp[k])), record=True)
        assert not out.final.has(1) and out.final.has(CUE)
        kinds = [e.kind for e in out.events if 1 in getattr(e, "balls", ())]
        assert "cushion" in kinds  # it banked


def test_a_bank_joins_the_root_where_the_direct_shots_are_poor():
    """Offered only with ``indirect_below`` above the best direct pot's chance, ranked with
    the direct pots; played as planned it pots off the cushion."""
    state = TableState.from_positions({CUE: (0.5, 0.5), 1: (1.0, 0.75)})
    judge = Judge(JudgeKind.ROBOT, ROBOT_DEFAULT)
    plain = pot_actions(TABLE, state, 1 << 1, judge, 8, (1.0,), simulated=True)
    below = pot_actions(TABLE, state, 1 << 1, judge, 8, (1.0,), simulated=True, indirect_below=0.0)
    np.testing.assert_array_equal(below.strokes, plain.strokes)
    more = pot_actions(TABLE, state, 1 << 1, judge, 8, (1.0,), simulated=True, indirect_below=1.0)
    assert np.all(np.diff(more.prob) <= 0)
    new = [k for k in range(len(more)) if not (plain.strokes == more.strokes[k]).all(axis=1).any()]
    assert new
    for k in new:
        out = simulate(TABLE, state, Stroke(*more.strokes[k]), record=True)
        if not out.final.has(1):
            assert "cushion" in [e.kind for e in out.events if 1 in getattr(e, "balls", ())]
            break
    else:
        pytest.fail("no new pot pocketed its ball as planned")

"""The searched break (planner.game.breaks): the shipped breaks hold their rates under the
current physics on racks they never saw, the search is deterministic, a robot's break is
one it can reach, and the game plays it from its spot."""

from __future__ import annotations

import numpy as np
import pytest

from physics import CUE, DEFAULT_PARAMS, Table, simulate
from planner.agents import Greedy
from planner.game.breaks import BreakShot, break_key, candidate_of, measure, search_break, shipped
from planner.game.runner import execute
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT, own_break
from planner.game.state import break_from, new_game
from planner.robot.reach import DEFAULT_PROFILE, admissible
from planner.search.breaks import break_for, break_leave, searched_break

TABLE = Table.preset("8ft")
CHECK_RACKS = 3_000_000  # neither the search's nor the validation's racks


def _candidate(shot: BreakShot) -> np.ndarray:
    return candidate_of(TABLE, shot, ROBOT_DEFAULT)


def test_shipped_robot_break_holds_on_fresh_racks():
    """The robot's shipped 8 ft break, replayed on 200 racks no search saw: its legality is
    within sampling error of the recorded rate (≥ 0.7) and it rarely scratches."""
    key = break_key(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE)
    shot = shipped()[key]
    again = measure(TABLE, _candidate(shot), ROBOT_DEFAULT, DEFAULT_PROFILE, racks=200, first_rack=CHECK_RACKS)
    assert again.stroke.angle == pytest.approx(shot.stroke.angle, abs=1e-9)
    assert again.legal >= 0.7 and abs(again.legal - shot.legal) < 0.1
    assert again.scratch <= 0.06
    old = measure(TABLE, np.array([TABLE.head_string_x - DEFAULT_PARAMS.radius, TABLE.width / 2, 0, 0, 0, 1.0]),
                  ROBOT_DEFAULT, DEFAULT_PROFILE, racks=200, first_rack=CHECK_RACKS)
    assert again.legal > old.legal + 0.5  # the plain centre-ball break at 0.6 N·s is rarely legal


def test_every_standard_player_is_shipped():
    held = shipped()
    for name in ("7ft", "8ft", "9ft"):
        table = Table.preset(name)
        for skill, profile in ((ROBOT_DEFAULT, DEFAULT_PROFILE), (ROBOT_DEFAULT, None), (HUMAN_DEFAULT, None)):
            assert break_key(table, skill, profile) in held
    assert break_for(TABLE, HUMAN_DEFAULT).legal > 0.9  # the human breaks at 1.4 N·s


def test_search_is_deterministic_and_reachable():
    """A tiny search twice: the same shot; the robot's shot is admissible from its spot."""
    tiny = {"rounds": ((9, 2), (3, 4)), "refine": ((3, 0.05),), "validation": 8, "select": 8}
    a = search_break(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE, seed=3, **tiny)
    b = search_break(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE, seed=3, **tiny)
    assert a == b
    assert a.spot[0] <= TABLE.head_string_x
    game = break_from(new_game(TABLE, 5), a.spot)
    assert admissible(TABLE, game.balls, a.stroke.angle, DEFAULT_PROFILE)


def test_the_break_is_played_from_its_spot():
    """A player's break action carries its spot; the game puts the cue ball there."""
    game = new_game(TABLE, 11)
    placed, stroke, spot = searched_break(game, ROBOT_DEFAULT)
    assert tuple(placed.balls.positions[CUE]) == spot != tuple(game.balls.positions[CUE])
    agent = Greedy()
    action = agent.act(game, 0)
    assert action.placement == spot and action.stroke == stroke
    after, _, executed, _ = execute(game, action, agent, seed=0, number=0)
    assert executed is not None and not after.is_break
    with pytest.raises(ValueError, match="behind the head string"):
        break_from(game, (TABLE.head_string_x + 0.1, 0.5))
    with pytest.raises(ValueError, match="not at its break"):
        break_from(after, spot)


def test_break_leave_values_a_table_as_the_tree_does():
    """After a real break: the table is worth ≥ 0 to the breaker when it keeps it, ≤ 0 when
    the opponent comes to the table, and ball in hand never makes that better."""
    game = break_from(new_game(TABLE, 21), (TABLE.head_string_x - 0.05, TABLE.width / 2))
    after = simulate(TABLE, game.balls, own_break(TABLE, game.balls, HUMAN_DEFAULT)).final
    assert after.has(CUE)
    value = break_leave(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE)
    pos = np.repeat(after.positions[None], 3, axis=0)
    groups = np.zeros((3, 2), np.int8)
    v = value(pos, groups, np.array([0, 1, 1]), np.array([False, False, True]))
    assert v[0] >= 0.0 >= v[1] >= v[2]
    assert v[2] < 0.0  # with ball in hand on an opened rack the incoming player has a pot


def test_a_leave_search_keeps_legality_as_a_floor():
    """With a leave, a candidate's score is its mean leave less its scratches and the
    penalty for legality below the floor and scratches above the ceiling; a tiny leave search is deterministic and reports its leave."""
    from planner.game.breaks import (
        LEGAL_FLOOR,
        LEGAL_PENALTY,
        SCRATCH_CEILING,
        SCRATCH_WEIGHT,
        _racks,
        evaluate,
    )

    anywhere = break_leave(TABLE, ROBOT_DEFAULT)
    cands = np.array([[TABLE.head_string_x - 0.05, TABLE.width / 2, 0, 0, 0, 1.0],
                      [0.45, 0.04, 0.3, 0.0, 0.3, 0.85]])
    r = evaluate(TABLE, cands, ROBOT_DEFAULT, None, _racks(TABLE, CHECK_RACKS, 6, DEFAULT_PARAMS), 1, leave=anywhere)
    assert np.all((r["leave"] >= -1) & (r["leave"] <= 1))
    bounds = np.maximum(0.0, LEGAL_FLOOR - r["legal"]) + np.maximum(0.0, r["scratch"] - SCRATCH_CEILING)
    np.testing.assert_allclose(r["score"], r["leave"] - SCRATCH_WEIGHT * r["scratch"] - LEGAL_PENALTY * bounds)
    leave = break_leave(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE)
    tiny = {"rounds": ((9, 2), (3, 4)), "refine": ((3, 0.05),), "validation": 8, "select": 8}
    a = search_break(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE, seed=3, leave=leave, **tiny)
    assert a == search_break(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE, seed=3, leave=leave, **tiny)
    assert a.leave is not None and BreakShot.from_dict(a.to_dict()) == a
    held = shipped()[break_key(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE)]
    again = search_break(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE, seed=3, leave=leave, incumbents=(held,),
                         **{**tiny, "select": 200})
    assert again.stroke == held.stroke  # a tiny search does not beat the shipped break on 200 racks

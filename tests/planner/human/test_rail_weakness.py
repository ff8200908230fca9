"""A weakness the geometry does not show (HumanModel.rail): the factor applies exactly
where the cue ball lies near a cushion, round-trips through the model's JSON, and scales
the human's pot chances at a node and at the leaves."""

from __future__ import annotations

import numpy as np
import pytest

from physics import CUE, Table, TableState
from planner.game.state import GameState, Group
from planner.human.model import TWO_DIAMETERS, HumanModel, ModelFieldError, RailWeakness
from planner.search import PlanConfig
from planner.search.leaves import leaf_values
from planner.search.tree import SearchContext
from planner.shots.actions import pot_actions
from planner.shots.judge import Judge, JudgeKind
from workers import LocalBackend

TABLE = Table.preset("8ft")
SHY = HumanModel(weaknesses=(RailWeakness(),))


def test_the_factor_lies_along_the_cushions():
    d = TWO_DIAMETERS
    cue = np.array([[d / 2, 0.5], [1.0, TABLE.width - d / 2], [TABLE.length - d * 0.99, 0.6], [1.0, 0.5],
                    [d * 1.01, d * 1.01]])
    np.testing.assert_array_equal(SHY.stance_factor(TABLE, cue), [0.5, 0.5, 0.5, 1.0, 1.0])
    np.testing.assert_array_equal(HumanModel().stance_factor(TABLE, cue), np.ones(5))


def test_the_weakness_round_trips_and_bad_values_are_named():
    assert HumanModel.from_dict(SHY.to_dict()) == SHY
    assert "weaknesses" not in HumanModel().to_dict()
    old = {**HumanModel().to_dict(), "rail": {"factor": 0.5, "distance": TWO_DIAMETERS}}  # the form before weaknesses
    assert HumanModel.from_dict(old) == SHY
    bad = {**HumanModel().to_dict(), "rail": {"factor": -0.5, "distance": 0.1}}
    with pytest.raises(ModelFieldError, match="rail"):
        HumanModel.from_dict(bad)
    with pytest.raises(ModelFieldError, match="rail.distance"):
        HumanModel.from_dict({**HumanModel().to_dict(), "rail": {"factor": 0.5}})
    entry = SHY.to_dict()["weaknesses"][0]
    with pytest.raises(ModelFieldError, match=r"weaknesses\.0\.feature"):
        HumanModel.from_dict({**SHY.to_dict(), "weaknesses": [{**entry, "feature": "stance"}]})
    with pytest.raises(ModelFieldError, match=r"weaknesses\.0\.factor"):
        HumanModel.from_dict({**SHY.to_dict(), "weaknesses": [{**entry, "factor": "half"}]})


@pytest.mark.parametrize("cue, factor", [((0.05, 0.5), 0.5), ((0.6, 0.5), 1.0)])
def test_node_and_leaf_chances_are_scaled(cue, factor):
    balls = {CUE: cue, 1: (1.2, 0.5), 9: (1.9, 1.0), 8: (1.6, 0.3)}
    state = TableState.from_positions(balls)
    plain = pot_actions(TABLE, state, 1 << 1, Judge(JudgeKind.HUMAN, SHY.skill, HumanModel()), 4)
    shy = pot_actions(TABLE, state, 1 << 1, Judge(JudgeKind.HUMAN, SHY.skill, SHY), 4)
    assert len(plain) and np.allclose(shy.prob, factor * plain.prob)
    game = GameState(balls=state, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False, strokes=4,
                     is_break=False, winner=None, draw=False, table=TABLE)
    values = []
    for model in (HumanModel(), SHY):
        ctx = SearchContext(game, PlanConfig(human=model), LocalBackend(), None)
        values.append(leaf_values(ctx, state.positions[None], np.array([[1, 2]], np.int8), np.array([1]),
                                  np.array([False]), np.array([False]))[0])
    assert values[0] < 0 and values[1] == pytest.approx(factor * values[0])

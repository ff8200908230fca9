"""The break a player plays (SPEC §8, control of the table): the searched break of
``planner.game.breaks``, looked up in the shipped file or searched on first use, with the
table after the break valued as the tree values a leaf (``break_leave``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from physics import DEFAULT_PARAMS, Params, Stroke, Table
from planner.game.breaks import BreakShot, LeaveValue, break_key, search_break, shipped
from planner.game.skill import PlayerSkill, own_break
from planner.game.state import GameState, break_from, new_game, place_for_break
from planner.robot.reach import KinematicMode, RobotProfile
from planner.search.config import PlanConfig
from planner.search.leaves import leaf_values
from planner.search.tree import SearchContext
from planner.simulation import LocalBackend


def break_leave(table: Table, skill: PlayerSkill, profile: RobotProfile | None = None,
                params: Params = DEFAULT_PARAMS, threads: int = 1) -> LeaveValue:
    """The value of tables after a break to the breaker (``planner.search.leaves``): its own
    best pot chance (as the planner judges the robot: ``skill``, within ``profile``'s reach
    when given) where it keeps the table, minus the incoming player's (the default human
    model, with ball in hand after a foul) where it does not; the leaf grid on ``threads``."""
    mode = KinematicMode.WITHOUT_CONSTRAINTS if profile is None else KinematicMode.WITH_REPOSITIONING
    config = PlanConfig(depth=1, kinematic_mode=mode, robot=skill, params=params,
                        **({} if profile is None else {"profile": profile}))
    ctx = SearchContext(new_game(table, 0, 0, params=params), config, LocalBackend(threads=threads), None)

    def value(positions: np.ndarray, groups: np.ndarray, mover: np.ndarray, hand: np.ndarray) -> np.ndarray:
        return leaf_values(ctx, positions, groups, mover, hand, np.zeros(len(mover), bool))

    return value


@lru_cache(maxsize=64)
def break_for(table: Table, skill: PlayerSkill, profile: RobotProfile | None = None,
              params: Params = DEFAULT_PARAMS) -> BreakShot:
    """The player's searched break: the shipped one for its ``break_key`` (searched under
    the default physics, whatever ``params`` are), else searched now under ``params`` with
    its leave valued (a few minutes) and kept for the process."""
    found = _shipped_cached().get(break_key(table, skill, profile))
    if found is not None:
        return found
    return search_break(table, skill, profile, params, leave=break_leave(table, skill, profile, params))


@lru_cache(maxsize=1)
def _shipped_cached() -> dict[str, BreakShot]:
    return shipped()


def searched_break(game: GameState, skill: PlayerSkill, profile: RobotProfile | None = None,
                   params: Params = DEFAULT_PARAMS) -> tuple[GameState, Stroke, tuple[float, float]]:
    """The player's break of ``game``: the game with the cue ball on the searched spot,
    the stroke and the spot.  Where a ball lies on that spot (a rack not dealt by
    ``physics.rack``), the plain break from the head string (``own_break``)."""
    shot = break_for(game.table, skill, profile, params)
    try:
        return break_from(game, shot.spot, params), shot.stroke, shot.spot
    except ValueError:
        placed, spot = place_for_break(game.replace(ball_in_hand=True), params)
        return placed, own_break(game.table, placed.balls, skill, params), spot

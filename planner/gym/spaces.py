"""The environment's observation and action: their Gymnasium spaces, a game state as an
observation, an action array as a robopool ``Action`` and back.

Observation (a ``Dict``), always from the agent's side (the agent is player 0):

- ``balls`` (16, 2) float64, m: ball positions in the table frame (``physics.table``);
  0 where a ball is off the table — never NaN;
- ``present`` (16,) MultiBinary: 1 where the ball is on the table;
- ``groups`` MultiDiscrete [3, 3]: the agent's group, the opponent's (0 open, 1 solids,
  2 stripes; ``planner.game.state.Group``);
- ``to_move`` Discrete(2): 0 the agent, 1 the opponent (1 only in a final observation);
- ``ball_in_hand`` Discrete(2): the agent places the cue ball before its stroke;
- ``is_break`` Discrete(2): the stroke to play is the break.

Action (a ``Box`` of 6, float32): ``[angle, impulse, side, top, x, y]``

- ``angle`` rad in [−π, π] (from +x, counter-clockwise);
- ``impulse`` N·s in [p_min, p_max] of the agent's ``PlayerSkill``;
- ``side``, ``top``: hit offsets in units of the ball radius R, each in [−0.7, 0.7]; an
  offset beyond the miscue limit (|(side, top)| > 0.7 R) is pulled back radially onto it;
- ``x``, ``y`` in [0, 1]: the cue-ball spot as fractions of the table's length and width,
  used only with ball in hand; an illegal spot (on a ball, in a pocket) is moved to the
  nearest legal one (``planner.game.state.free_spot``).

The agent's stroke is executed with its skill's noise and, unless ``reach`` is
``without-constraints``, the robot's reach (an unreachable stroke is a foul).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from physics import (
    CUE,
    DEFAULT_PARAMS,
    MAX_OFFSET,
    N_BALLS,
    Params,
    Stroke,
    Table,
    TableState,
    validate_state,
)
from planner.game.agent import Action
from planner.game.skill import PlayerSkill
from planner.game.state import GameState, Group, free_spot

MARGIN = 0.1  # m: the ``balls`` box reaches this far beyond the playing surface (pocket mouths)
AGENT = 0  # the agent's player number


def observation_space(table: Table) -> spaces.Dict:
    """The observation's space on ``table`` (see the module docstring)."""
    low = np.full((N_BALLS, 2), -MARGIN)
    high = np.tile([table.length + MARGIN, table.width + MARGIN], (N_BALLS, 1))
    return spaces.Dict({
        "balls": spaces.Box(low, high, dtype=np.float64),
        "present": spaces.MultiBinary(N_BALLS),
        "groups": spaces.MultiDiscrete([3, 3]),
        "to_move": spaces.Discrete(2),
        "ball_in_hand": spaces.Discrete(2),
        "is_break": spaces.Discrete(2),
    })


def action_space(skill: PlayerSkill) -> spaces.Box:
    """The action's space for an agent with ``skill`` (see the module docstring)."""
    low = np.array([-math.pi, skill.p_min, -MAX_OFFSET, -MAX_OFFSET, 0.0, 0.0], np.float32)
    high = np.array([math.pi, skill.p_max, MAX_OFFSET, MAX_OFFSET, 1.0, 1.0], np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def observe(game: GameState, table: Table) -> dict[str, np.ndarray | int]:
    """The agent's observation of ``game``."""
    pos = game.balls.positions
    present = ~np.isnan(pos[:, 0])
    high = (table.length + MARGIN, table.width + MARGIN)
    balls = np.where(present[:, None], np.clip(np.nan_to_num(pos), -MARGIN, high), 0.0)
    return {
        "balls": balls.astype(np.float64),
        "present": present.astype(np.int8),
        "groups": np.array([int(game.groups[AGENT]), int(game.groups[1 - AGENT])], np.int64),
        "to_move": int(game.to_move != AGENT) if not game.over else 1,
        "ball_in_hand": int(game.ball_in_hand),
        "is_break": int(game.is_break),
    }


def game_from_observation(obs: dict, table: Table) -> GameState:
    """A ``GameState`` with the agent to move, rebuilt from an observation (the stroke
    count and rule parameters are not observed: defaults), for agents that plan."""
    present = np.asarray(obs["present"]).astype(bool)
    pos = np.where(present[:, None], np.asarray(obs["balls"], np.float64), np.nan)
    own, other = (Group(int(g)) for g in obs["groups"])
    return GameState(balls=TableState(pos), groups=(own, other), to_move=AGENT,
                     ball_in_hand=bool(obs["ball_in_hand"]), strokes=0, is_break=bool(obs["is_break"]),
                     winner=None, draw=False, table=table)


def decode(action: np.ndarray, game: GameState, skill: PlayerSkill, params: Params = DEFAULT_PARAMS) -> Action:
    """The robopool ``Action`` of an action array for ``game`` (bounds in the module
    docstring; values outside them are clipped; a placement where the cue ball of
    ``params`` may not stand is moved to the nearest legal spot)."""
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape != (6,) or not np.isfinite(a).all():
        raise ValueError(f"an action is 6 finite numbers [angle, impulse, side, top, x, y], got {action!r}")
    angle = float(a[0])
    impulse = float(np.clip(a[1], skill.p_min, skill.p_max))
    side, top = float(np.clip(a[2], -MAX_OFFSET, MAX_OFFSET)), float(np.clip(a[3], -MAX_OFFSET, MAX_OFFSET))
    offset = math.hypot(side, top)
    if offset > MAX_OFFSET:
        scale = MAX_OFFSET / offset * (1.0 - 1e-9)
        side, top = side * scale, top * scale
    placement = None
    if game.ball_in_hand:
        table = game.table
        xy = (float(np.clip(a[4], 0.0, 1.0)) * table.length, float(np.clip(a[5], 0.0, 1.0)) * table.width)
        placement = legal_spot(table, game.balls, xy, params)
    return Action(Stroke(angle, impulse, side, top), placement)


def legal_spot(table: Table, balls: TableState, xy: tuple[float, float],
               params: Params = DEFAULT_PARAMS) -> tuple[float, float]:
    """``xy`` if the cue ball (of ``params``) may stand there, else the nearest legal spot."""
    try:
        validate_state(table, balls.with_ball(CUE, xy), params)
    except ValueError:
        return free_spot(table, balls, xy, params)
    return xy


def encode(action: Action, table: Table) -> np.ndarray:
    """An action array for a robopool ``Action`` (a planner's decision through the same
    API as any other agent).  No stroke (the planner found none it can reach) becomes the
    feeblest push along +x; the placement defaults to the head spot."""
    s = action.stroke if action.stroke is not None else Stroke(0.0, 0.05)
    x, y = action.placement if action.placement is not None else (0.25 * table.length, 0.5 * table.width)
    angle = math.atan2(math.sin(s.angle), math.cos(s.angle))
    return np.array([angle, s.impulse, s.side, s.top, x / table.length, y / table.width], np.float32)

"""Reading the CLI's JSON files: table states and strokes.

A state file is ``planner.game.state.GameState.to_dict()``'s shape (docs/service.md, "One
state, two spellings"): ``{"table": "8ft", "balls": {"0": [x, y], "8": [x, y], ...}}`` with
positions in metres, and optionally the game fields, which ``game_from_file`` fills with
``GAME_DEFAULTS``.  A stroke is
``{"angle_deg": 12.5, "impulse": 0.17, "side": 0.0, "top": 0.0}`` (degrees at the edge)
or ``{"angle": 0.218, ...}`` in radians.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from physics import Stroke, Table, TableState, validate_state

if TYPE_CHECKING:
    from planner.game.state import GameState


def load_json(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise ValueError(f"{p}: no such file") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{p}: not valid JSON ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{p}: expected a JSON object at the top level")  # noqa: TRY004 (the CLI reports ValueErrors)
    return data


def table_from_file(data: dict[str, Any], source: str = "state") -> Table:
    name = data.get("table", "8ft")
    if not isinstance(name, str):
        raise ValueError(f"{source}.table must be a preset name such as '8ft'")  # noqa: TRY004 (as above)
    return Table.preset(name)


def balls_from_file(data: dict[str, Any], source: str = "state") -> TableState:
    balls = data.get("balls")
    if not isinstance(balls, dict) or not balls:
        raise ValueError(f"{source}.balls must be an object mapping ball id to [x, y]")
    positions = {}
    for key, xy in balls.items():
        try:
            ball = int(key)
        except ValueError:
            raise ValueError(f"{source}.balls: unknown ball id {key!r}") from None
        if not (isinstance(xy, list | tuple) and len(xy) == 2 and all(isinstance(v, int | float) for v in xy)):
            raise ValueError(f"{source}.balls.{key} must be [x, y] in metres")
        positions[ball] = (float(xy[0]), float(xy[1]))
    return TableState.from_positions(positions)


def stroke_from_file(data: dict[str, Any], source: str = "stroke") -> Stroke:
    if "angle_deg" in data:
        angle = math.radians(float(data["angle_deg"]))
    elif "angle" in data:
        angle = float(data["angle"])
    else:
        raise ValueError(f"{source} needs 'angle_deg' (degrees) or 'angle' (radians)")
    if "impulse" not in data:
        raise ValueError(f"{source}.impulse (N·s) is required")
    return Stroke(angle, float(data["impulse"]), float(data.get("side", 0.0)), float(data.get("top", 0.0)))


GAME_DEFAULTS = {
    "groups": ["open", "open"],
    "to_move": 0,
    "ball_in_hand": False,
    "strokes": 0,
    "is_break": False,
    "winner": None,
    "draw": False,
}


def game_from_file(data: dict[str, Any]) -> GameState:
    """A planner GameState from a state file: ``table`` and ``balls`` as above, and the
    optional game fields ``groups`` (["open", "open"] or ["solids", "stripes"] per player),
    ``to_move`` (0/1), ``ball_in_hand``, ``strokes``, ``is_break`` (defaults: open table,
    player 0 to move, no ball in hand).  Raises ValueError naming the first ball off the
    table, in a pocket or overlapping another (``physics.validate_state``), as the REST
    API's 422 does."""
    from planner.game.state import GameState

    merged = {**GAME_DEFAULTS, "table": data.get("table", "8ft"), **data}
    merged.pop("stroke", None)
    game = GameState.from_dict(merged)
    try:
        validate_state(game.table, game.balls, need_cue=not (game.ball_in_hand or game.over))
    except ValueError as err:
        raise ValueError(f"state.balls: {err}") from None
    return game

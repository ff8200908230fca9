"""Game record files and their pictures: write the games a runner played, read them back,
replay each turn's executed stroke (recorded, for its paths) and draw a game as a grid
of frames (PNG) or an animated GIF, one frame per turn.

A record file (JSON) is::

    {"format": "robopool-game-record", "version": 1,
     "games": [{"table": "8ft" | {...table dimensions},   # GameState.to_dict()["table"]
                "seed", "breaker", "winner", "draw", "agents": [name 0, name 1],
                "strokes": [TurnRecord.to_dict(), ...],   # planner.game.runner
                "final": GameState.to_dict()}, ...]}

A turn's stroke starts from ``state_before`` with the cue ball moved to ``placement``
(ball in hand), or to ``reposition`` (where a robot moved it to reach the stroke);
``executed`` is [angle rad, impulse N·s, side R, top R], null when no stroke was played;
``q`` and ``ps`` the planner's value and pot probability of the stroke (null for agents
that do not plan).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, ShotResult, Stroke, Table, TableState, simulate
from planner.drawing.pictures import close, shot_figure, text_below
from planner.drawing.table import draw_balls, render_array, table_figure
from planner.game.runner import GameRecord
from planner.game.state import GameState

RECORD_FORMAT = "robopool-game-record"
RECORD_VERSION = 1


def record_dict(records: list[GameRecord]) -> dict[str, Any]:
    """The record file's JSON object for ``records``."""
    games = []
    for rec in records:
        final = rec.final.to_dict()
        games.append({"table": final["table"], **rec.to_dict(), "final": final})
    return {"format": RECORD_FORMAT, "version": RECORD_VERSION, "games": games}


def write_record(path: str | Path, records: list[GameRecord]) -> Path:
    """Write ``records`` as a record file (folders created)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(record_dict(records), indent=1))
    return p


def record_games(data: dict[str, Any], source: str = "record") -> list[dict[str, Any]]:
    """The games of a record file's JSON object (``record_dict``'s shape); raises ValueError,
    naming ``source``, when it is not one."""
    if data.get("format") != RECORD_FORMAT:
        raise ValueError(f"{source}: not a game record (expected \"format\": \"{RECORD_FORMAT}\"; "
                         "write one with `robopool play --record FILE`)")
    games = data.get("games")
    if not isinstance(games, list) or not games:
        raise ValueError(f"{source}: the record holds no games")
    return games


def game_table(game: dict[str, Any]) -> Table:
    """The table a recorded game was played on."""
    return GameState.from_dict(game["final"]).table


def turn_start(turn: dict[str, Any]) -> TableState:
    """The balls as the turn's stroke met them: ``state_before`` with the placement, and the
    cue ball where a robot moved it to reach (``reposition``; absent in older records)."""
    balls = TableState.from_positions({int(b): tuple(xy) for b, xy in turn["state_before"].items()})
    if turn.get("placement") is not None:
        balls = balls.with_ball(CUE, tuple(turn["placement"]))
    if turn.get("reposition") is not None:
        balls = balls.with_ball(CUE, tuple(turn["reposition"]))
    return balls


def replay_turn(table: Table, turn: dict[str, Any], params: Params = DEFAULT_PARAMS) -> ShotResult | None:
    """The turn's executed stroke simulated again with its events and paths (None: no
    stroke).  Physics is deterministic: the result is the one the game saw."""
    if turn.get("executed") is None:
        return None
    return simulate(table, turn_start(turn), Stroke(*map(float, turn["executed"])), params, record=True)


def turn_lines(turn: dict[str, Any]) -> tuple[str, str]:
    """Two short lines for a turn's frame: who and the intent; the rules' verdict."""
    intent = (f"ball {turn['ball']} → pocket {turn['pocket']}" if turn.get("ball") is not None
              else "break" if turn["number"] == 0 else "no stroke" if turn.get("planned") is None else "safety")
    return f"#{turn['number']} P{turn['player']} {turn['agent']}: {intent}", turn["describe"].split(": ", 1)[-1]


def turn_image(table: Table, turn: dict[str, Any], width_px: int = 480, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """One frame: the turn's start, its paths and resting balls, its aim and two lines of
    text, as an (H, W, 3) uint8 image."""
    result = replay_turn(table, turn, params)
    start = turn_start(turn)
    lines = turn_lines(turn)
    if result is None:
        fig, ax = table_figure(table, width_px, params, text_rows=len(lines))
        draw_balls(ax, start, params)
        text_below(fig, lines)
    else:
        planned = turn.get("planned")
        stroke = None if planned is None else Stroke(*map(float, planned))
        fig, ax = shot_figure(table, start, result, stroke, turn.get("ball"), turn.get("pocket"), None, lines,
                              width_px, params)
    image = render_array(fig)
    close(fig)
    return image


def game_frames(game: dict[str, Any], width_px: int = 480, params: Params = DEFAULT_PARAMS) -> list[np.ndarray]:
    """Every turn of a recorded game as a frame (same size each)."""
    table = game_table(game)
    return [turn_image(table, turn, width_px, params) for turn in game["strokes"]]


def tile(frames: list[np.ndarray], cols: int, gap: int = 6, background: int = 0x1d) -> np.ndarray:
    """Frames (equal sizes) in a grid ``cols`` wide, ``gap`` pixels apart."""
    if not frames:
        raise ValueError("tile: no frames")
    h, w, _ = frames[0].shape
    cols = max(1, min(cols, len(frames)))
    rows = math.ceil(len(frames) / cols)
    out = np.full((rows * h + (rows - 1) * gap, cols * w + (cols - 1) * gap, 3), background, np.uint8)
    for i, f in enumerate(frames):
        r, c = divmod(i, cols)
        out[r * (h + gap): r * (h + gap) + h, c * (w + gap): c * (w + gap) + w] = f
    return out


def write_image(image: np.ndarray, out: str | Path) -> Path:
    """An RGB array written as PNG (folders created)."""
    from PIL import Image

    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(p)
    return p


def write_gif(frames: list[np.ndarray], out: str | Path, frame_ms: int = 900) -> Path:
    """Frames as an animated GIF looping forever, ``frame_ms`` per frame."""
    from PIL import Image

    if not frames:
        raise ValueError("write_gif: no frames")
    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    images[0].save(p, save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    return p

"""``robopool plot shot|plan|game``, ``play --record`` and ``demo`` through the real CLI:
each writes a non-empty image of the expected size whose balls are where the simulator
put them."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from PIL import Image

from physics import DEFAULT_PARAMS, Stroke, Table, TableState, simulate
from planner.drawing.table import BALL_COLOURS, RAIL, table_pixels
from services.cli import main as cli_main

TABLE = Table.preset("8ft")
R = DEFAULT_PARAMS.radius
BALLS = {"0": [0.6, 0.5], "1": [1.2, 0.56], "3": [1.6, 0.3], "9": [0.5, 0.9], "8": [1.9, 0.8], "12": [1.4, 0.9]}


def state_file(tmp_path, **extra):
    path = tmp_path / "state.json"
    path.write_text(json.dumps({"table": "8ft", "balls": BALLS, "groups": ["solids", "stripes"], **extra}))
    return str(path)


def pixel(image: np.ndarray, width: int, xy) -> np.ndarray:
    """The pixel 0.75 R right of a ball centre, from the table's extent (the table fills
    the image's width; y up)."""
    scale = width / (TABLE.length + 2 * RAIL)
    col = (xy[0] + 0.75 * R + RAIL) * scale
    row = (TABLE.width + RAIL - xy[1]) * scale
    return image[round(row), round(col)].astype(int)


def rgb(ball: int) -> np.ndarray:
    c = BALL_COLOURS[ball if ball <= 8 else ball - 8]
    return np.array([int(c[i:i + 2], 16) for i in (1, 3, 5)])


def test_plot_shot_draws_the_balls_where_the_stroke_left_them(tmp_path, capsys):
    out = tmp_path / "shot.png"
    assert cli_main(["plot", "shot", state_file(tmp_path), "--angle", "5", "--impulse", "0.4", "--out", str(out)]) == 0
    image = np.asarray(Image.open(out).convert("RGB"))
    w, h = table_pixels(TABLE, 900)
    assert image.shape == (h + 2 * 18 + 8, w, 3)
    balls = TableState.from_positions({int(b): tuple(xy) for b, xy in BALLS.items()})
    result = simulate(TABLE, balls, Stroke(math.radians(5), 0.4))
    assert result.final != balls  # something moved
    for b in result.final.on_table:
        assert np.abs(pixel(image, w, result.final.positions[b]) - rgb(int(b))).max() <= 12, b


def test_plot_shot_takes_the_files_stroke_and_needs_one(tmp_path):
    out = tmp_path / "shot.png"
    path = state_file(tmp_path, stroke={"angle_deg": 5, "impulse": 0.4})
    assert cli_main(["plot", "shot", path, "--out", str(out), "--width", "600"]) == 0
    assert Image.open(out).size[0] == 600
    assert cli_main(["plot", "shot", state_file(tmp_path), "--out", str(out)]) == 2


def test_plot_plan_draws_the_table_and_the_suggestions(tmp_path, capsys):
    out = tmp_path / "plan.png"
    args = ["plot", "plan", state_file(tmp_path), "--out", str(out), "--depth", "0",
            "--kinematic-mode", "without-constraints", "--top", "3"]
    assert cli_main(args) == 0
    image = np.asarray(Image.open(out).convert("RGB"))
    w, h = table_pixels(TABLE, 900)
    assert image.shape == (h + 4 * 18 + 8, w, 3)  # a header line and three suggestions
    assert np.abs(pixel(image, w, BALLS["3"]) - rgb(3)).max() <= 12


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "games.json"
    assert cli_main(["play", "--games", "2", "--opponent", "random", "--depth", "0", "--samples", "3",
                     "--record", str(path), "--json"]) == 0
    return path


def test_play_record_holds_every_game_stroke_by_stroke(record):
    data = json.loads(record.read_text())
    assert data["format"] == "robopool-game-record" and data["version"] == 1
    assert len(data["games"]) == 2
    for g in data["games"]:
        assert g["table"] == "8ft" and g["strokes"]
        assert g["final"]["winner"] == g["winner"]
        first = g["strokes"][0]
        assert {"number", "player", "agent", "placement", "planned", "executed", "state_before", "describe"} <= set(first)


def test_plot_game_writes_a_grid_and_a_gif(record, tmp_path):
    data = json.loads(record.read_text())
    n = min(5, len(data["games"][1]["strokes"]))
    grid = tmp_path / "game.png"
    assert cli_main(["plot", "game", str(record), "--game", "1", "--out", str(grid), "--cols", "3",
                     "--width", "240", "--strokes", ":5"]) == 0
    w, h = table_pixels(TABLE, 240)
    frame_h = h + 2 * 18 + 8
    rows = math.ceil(n / 3)
    assert Image.open(grid).size == (min(3, n) * w + (min(3, n) - 1) * 6, rows * frame_h + (rows - 1) * 6)
    gif = tmp_path / "game.gif"
    assert cli_main(["plot", "game", str(record), "--game", "1", "--out", str(gif), "--width", "240",
                     "--strokes=-3:"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 3 and im.size == (w, frame_h)
    assert cli_main(["plot", "game", str(record), "--game", "7", "--out", str(gif)]) == 2


def test_plot_game_refuses_a_file_that_is_not_a_record(tmp_path, capsys):
    state = tmp_path / "state.json"
    state.write_text('{"table": "8ft", "balls": {"0": [0.5, 0.5]}}')
    assert cli_main(["plot", "game", str(state), "--out", str(tmp_path / "g.png")]) == 2
    assert f"{state}: not a game record" in capsys.readouterr().err
    assert cli_main(["plot", "game", str(tmp_path / "none.json"), "--out", str(tmp_path / "g.png")]) == 2
    assert "none.json: no such file" in capsys.readouterr().err


def test_demo_plays_a_game_with_a_picture_per_stroke(tmp_path, capsys):
    assert cli_main(["demo", "--depth", "0", "--max-strokes", "6", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    pictures = sorted(tmp_path.glob("stroke-*.png"))
    assert pictures and (tmp_path / "record.json").exists()
    strokes = json.loads((tmp_path / "record.json").read_text())["games"][0]["strokes"]
    assert len(pictures) == len(strokes)
    durations = [float(x) for x in re.findall(r"over ([0-9.]+) s", text)]
    assert durations and all(d > 0 for d in durations)
    assert f"in {tmp_path}" in text

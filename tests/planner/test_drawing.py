"""planner.drawing: what is drawn is where the simulator put it, in the dashboard's geometry."""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from physics import (
    CUE,
    DEFAULT_PARAMS,
    EIGHT,
    Stroke,
    Table,
    TableState,
    break_stroke,
    rack,
    simulate,
)
from planner.agents import Greedy, RandomLegal
from planner.drawing.games import (
    record_dict,
    record_games,
    replay_turn,
    tile,
    turn_start,
    write_record,
)
from planner.drawing.pictures import close, plan_figure, shot_figure
from planner.drawing.strokes import ghost_ball
from planner.drawing.table import (
    BALL_COLOURS,
    CUSHION_DEPTH,
    RAIL,
    draw_balls,
    positions_drawn,
    render_array,
    table_figure,
    table_pixels,
    to_pixels,
)
from planner.game.runner import play_game
from planner.search import PlanResult, Suggestion, TreeStats
from services.convert import geometry_out

ROOT = Path(__file__).resolve().parents[2]
TABLE = Table.preset("8ft")
R = DEFAULT_PARAMS.radius


def hex_rgb(colour: str) -> np.ndarray:
    return np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])


def colour_at(image: np.ndarray, ax, xy) -> np.ndarray:
    """The pixel 0.75 R right of a ball centre (outside the number disc, inside the ball)."""
    col, row = to_pixels(ax, np.array([xy[0] + 0.75 * R, xy[1]]))
    return image[round(row), round(col)].astype(int)


def test_the_dashboard_draws_the_same_rails_and_colours():
    js = (ROOT / "services/dashboard/app.js").read_text()
    assert float(re.search(r"const RAIL = ([0-9.]+)", js).group(1)) == RAIL
    assert float(re.search(r"const CUSHION_DEPTH = ([0-9.]+)", js).group(1)) == CUSHION_DEPTH
    colours = dict(re.findall(r"(\d+): \"(#[0-9a-f]{6})\"", js.split("const COLOURS")[1].split("};")[0]))
    assert {int(k): v for k, v in colours.items()} == BALL_COLOURS


def test_pockets_are_the_geometry_the_dashboard_is_sent():
    fig, ax = table_figure(TABLE)
    drawn = {p.get_gid(): p for p in ax.patches if (p.get_gid() or "").startswith("pocket-")}
    wire = geometry_out(TABLE)
    for k, pocket in enumerate(wire.pockets):
        assert drawn[f"pocket-{k}"].center == pytest.approx((pocket.x, pocket.y), abs=1e-12)
        assert drawn[f"pocket-{k}"].radius == pytest.approx(pocket.r, abs=1e-12)
    assert wire.ball_radius == R
    close(fig)


def test_a_figure_has_the_size_it_announces_and_balls_sit_at_their_pixels():
    balls = rack(TABLE, seed=4)
    fig, ax = table_figure(TABLE, 700)
    drawn = draw_balls(ax, balls)
    image = render_array(fig)
    assert image.shape[:2] == table_pixels(TABLE, 700)[::-1]
    np.testing.assert_array_equal(positions_drawn(drawn), balls.positions)
    for b in (CUE, 1, 5, EIGHT, 11):
        want = hex_rgb(BALL_COLOURS[b if b <= 8 else b - 8])
        assert np.abs(colour_at(image, ax, balls.positions[b]) - want).max() <= 12, b
    close(fig)


def test_ghost_ball_touches_the_target_on_the_stroke_line():
    assert ghost_ball((0.0, 0.0), 0.0, (1.0, 0.0), None, R) == pytest.approx((1.0 - 2 * R, 0.0))
    gx, gy = ghost_ball((0.0, 0.0), 0.0, (1.0, R), None, R)  # a half-ball hit
    assert math.hypot(1.0 - gx, R - gy) == pytest.approx(2 * R)
    assert gy == pytest.approx(0.0)
    # a line that misses: behind the target on the pocket line
    assert ghost_ball((0.0, 0.0), math.pi, (1.0, 0.0), (1.0, 1.0), R) == pytest.approx((1.0, -2 * R))


def test_a_shot_picture_draws_the_simulated_resting_balls_and_paths():
    start = rack(TABLE, seed=2)
    stroke = break_stroke(TABLE, start)
    result = simulate(TABLE, start, stroke, record=True)
    fig, ax = shot_figure(TABLE, start, result, stroke, lines=("a", "b"))
    solid = {int(p.get_gid()[5:]): p.center for p in ax.patches if (p.get_gid() or "").startswith("ball-")}
    faint = {int(p.get_gid()[6:]): p.center for p in ax.patches if (p.get_gid() or "").startswith("start-")}
    assert set(solid) == {int(b) for b in result.final.on_table}
    for b, xy in solid.items():
        assert xy == pytest.approx(tuple(result.final.positions[b]), abs=1e-12)
    assert set(faint) == set(range(16))
    paths = {int(line.get_gid()[5:]): line for line in ax.lines if (line.get_gid() or "").startswith("path-")}
    assert CUE in paths
    for b, line in paths.items():
        x, y = line.get_data()
        assert (x[0], y[0]) == pytest.approx(tuple(start.positions[b]), abs=1e-9)
        if result.final.has(b):
            assert (x[-1], y[-1]) == pytest.approx(tuple(result.final.positions[b]), abs=1e-9)
    image = render_array(fig)
    w, h = table_pixels(TABLE, 900)
    assert image.shape[:2] == (h + 2 * 18 + 8, w)
    close(fig)


def test_a_plan_picture_draws_the_ghost_ball_of_the_chosen_stroke():
    balls = TableState.from_positions({0: (0.5, 0.3), 1: (1.0, 0.3), 8: (1.8, 0.8)})
    pocket = TABLE.geometry(R).pockets[2]
    angle = math.atan2(0.0, 1.0)
    chosen = Suggestion(Stroke(angle, 0.3), q=0.8, ps=0.9, ball=1, pocket=2, kind="pot")
    other = Suggestion(Stroke(2.0, 0.2), q=0.1, ps=0.0, ball=None, pocket=None, kind="safety")
    result = PlanResult((chosen, other), TreeStats(1, 10, 1, 0.1, 1), player=0)
    fig, ax = plan_figure(TABLE, balls, result)
    (ghost,) = [p for p in ax.patches if p.get_gid() == "ghost-ball"]
    assert ghost.center == pytest.approx(ghost_ball((0.5, 0.3), angle, (1.0, 0.3), pocket[:2], R))
    assert ghost.center == pytest.approx((1.0 - 2 * R, 0.3))
    (ring,) = [p for p in ax.patches if p.get_gid() == "target-pocket"]
    assert ring.center == pytest.approx(tuple(pocket[:2]))
    close(fig)


def assert_replays(turns: list[dict]) -> None:
    """Each recorded turn, replayed, ends where the next one starts."""
    for now, nxt in itertools.pairwise(turns):
        result = replay_turn(TABLE, now)
        after = turn_start(now) if result is None else result.final
        if now["number"] == 0 and result is not None and EIGHT in dict(result.pocketed):
            continue  # the 8 re-spotted after the break
        want = TableState.from_positions({int(b): tuple(xy) for b, xy in nxt["state_before"].items()})
        assert after == want, now["number"]


def test_a_recorded_game_replays_stroke_by_stroke(tmp_path):
    rec = play_game((Greedy(), RandomLegal()), seed=5, table=TABLE)
    games = record_games(json.loads(write_record(tmp_path / "r.json", [rec]).read_text()))
    (game,) = games
    assert game["table"] == "8ft" and len(game["strokes"]) == len(rec.strokes)
    turns = game["strokes"]
    assert_replays(turns)


def test_record_games_refuses_other_files():
    with pytest.raises(ValueError, match="x.json: not a game record"):
        record_games({"table": "8ft"}, "x.json")
    with pytest.raises(ValueError, match="holds no games"):
        record_games({**record_dict([]), "games": []})


def test_tile_lays_frames_in_a_grid():
    frames = [np.full((10, 20, 3), i, np.uint8) for i in range(5)]
    out = tile(frames, cols=2, gap=3)
    assert out.shape == (3 * 10 + 2 * 3, 2 * 20 + 3, 3)
    assert out[0, 0, 0] == 0 and out[0, 23, 0] == 1 and out[13, 0, 0] == 2 and out[26, 0, 0] == 4


def test_a_repositioning_robot_s_record_replays_and_carries_its_plan(tmp_path):
    """The record says where the robot moved the cue ball to reach its stroke, and the
    planner's Q and Ps of each of its strokes; the turns replay through the reposition."""
    from planner.agents import RobotPlanner
    from planner.search import PlanConfig
    from workers import LocalBackend

    cfg = PlanConfig(depth=1, samples=3, candidates=3, intensities=(1.0,), safeties=1,
                     kinematic_mode="with-repositioning")
    robot = RobotPlanner(cfg, LocalBackend())
    for seed in range(1, 9):
        rec = play_game((robot, Greedy()), seed=seed, table=TABLE)
        if any(t.reposition is not None for t in rec.strokes):
            break
    else:
        pytest.fail("no robot stroke needed a reposition in eight games")
    (game,) = record_games(json.loads(write_record(tmp_path / "r.json", [rec]).read_text()))
    turns = game["strokes"]
    planned = [t for t in turns if t["player"] == 0 and t["number"] > 0 and t["executed"] is not None]
    assert planned and all(t["q"] is not None and 0.0 <= t["ps"] <= 1.0 for t in planned)
    assert all(t["q"] is None and t["ps"] is None for t in turns if t["player"] == 1)
    moved = [t for t in turns if t["reposition"] is not None]
    assert moved and all(turn_start(t).positions[0].tolist() == t["reposition"] for t in moved)
    assert_replays(turns)

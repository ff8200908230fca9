"""``robopool perceive`` as the CLI runs it: one frame, a video's states at rest, and
``perceive calibrate`` on rendered checkerboards and an empty table."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from conftest import still_video

from perception.board import board_pose, render_board
from perception.calibration import Calibration, table_corners
from perception.render import render_background
from perception.scene import R, Scene, overhead_camera, overhead_lights, random_rotations
from physics import TableState
from services.cli import main
from services.io import game_from_file


def test_perceive_prints_a_state_file_with_confidences(busy_shot, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "frame.png"), busy_shot.frame)
    cv2.imwrite(str(tmp_path / "empty.png"), busy_shot.background)
    cal = busy_shot.calibration.to_dict() | {"background": "empty.png"}
    (tmp_path / "cal.json").write_text(json.dumps(cal))
    assert main(["perceive", str(tmp_path / "frame.png"), "--calibration", str(tmp_path / "cal.json"),
                 "--table", "8ft", "--json", "--draw", str(tmp_path / "drawn.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["table"] == "8ft" and out["method"] == "pnp"
    assert len(out["balls"]) + len(out["ambiguous"]) == 16
    truth = busy_shot.scene.balls.positions
    for b, xy in out["balls"].items():
        assert np.hypot(*(truth[int(b)] - xy)) < 0.005
        assert 0.9 <= out["confidence"][b] <= 1.0
    game_from_file({"table": out["table"], "balls": out["balls"]})
    drawn = cv2.imread(str(tmp_path / "drawn.png"))
    assert drawn.shape == busy_shot.frame.shape
    changed = np.any(drawn != busy_shot.frame, axis=2)
    truth_px = busy_shot.scene.camera.project(np.column_stack([truth[busy_shot.scene.balls.on_table], np.full(16, R)]))
    for u, v in np.rint(truth_px).astype(int):  # a cross on every ball's centre
        assert changed[v - 1:v + 2, u - 1:u + 2].any()


def test_perceive_names_a_missing_background(busy_shot, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "frame.png"), busy_shot.frame)
    (tmp_path / "cal.json").write_text(json.dumps(busy_shot.calibration.to_dict()))
    assert main(["perceive", str(tmp_path / "frame.png"), "--calibration", str(tmp_path / "cal.json")]) == 2
    assert "background: no file given" in capsys.readouterr().err


def test_perceive_calibrate_writes_a_calibration_that_finds_the_lens_and_the_corners(table, tmp_path, capsys):
    rng = np.random.default_rng(2)
    cam = overhead_camera(table, size=(640, 360), dist=np.array([-0.15, 0.03, 0.0, 0.0, 0.0]))
    boards = []
    for i in range(16):  # close boards, so that they reach the image's edges where the table's corners are
        path = tmp_path / f"board{i}.png"
        cv2.imwrite(str(path), render_board(cam, *board_pose(rng, 0.6), (9, 6), 0.04, rng))
        boards.append(str(path))
    scene = Scene(table, TableState.from_positions({}), cam, random_rotations(rng), overhead_lights(table))
    (tmp_path / "shots").mkdir()
    cv2.imwrite(str(tmp_path / "empty.png"), render_background(scene, rng, 4))
    out = tmp_path / "shots" / "cal.json"
    assert main(["perceive", "calibrate", *boards, "--corners", "9x6", "--square", "0.04",
                 "--empty", str(tmp_path / "empty.png"), "--out", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["rms_px"] < 0.3 and len(report["boards_used"]) >= 12
    assert json.loads(out.read_text())["background"] == "../empty.png"  # relative to the file
    cal = Calibration.load(out)
    assert cal.image_size == (640, 360)
    assert cal.camera_matrix[0, 0] == pytest.approx(cam.K[0, 0], rel=0.01)
    # the proposal sees the lens as calibrated, extrapolated to the image's edges
    assert np.abs(cal.corners_px - cam.project(table_corners(table))).max() < 1.5
    assert cv2.imread(cal.background) is not None


@pytest.mark.parametrize(("extra", "message"), [
    (["--corners", "9by6", "--square", "0.04"], "--corners must be"),
    (["--corners", "9x6"], "--square"),
    (["--corners", "9x6", "--square", "0.04", "--table-corners", "1,2 3,4"], "--table-corners must be four"),
])
def test_perceive_calibrate_names_a_bad_option(tmp_path, capsys, extra, message):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((360, 640, 3), 128, np.uint8))
    argv = ["perceive", "calibrate", str(blank), *extra, "--empty", str(blank), "--out", str(tmp_path / "c.json")]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_perceive_video_prints_each_state_at_rest_once(table, tmp_path, capsys):
    """Two seconds of a still table, a ball moved, two more seconds: two states, each once,
    each where the balls are."""
    fps, frames_each = 4.0, 8
    first = TableState.from_positions({0: (0.6, 0.5), 1: (1.5, 0.3), 3: (1.8, 0.8), 8: (1.2, 0.7)})
    second = TableState.from_positions({0: (0.6, 0.5), 1: (1.5, 0.3), 3: (0.9, 0.25), 8: (1.2, 0.7)})
    video, _ = still_video(table, tmp_path, (first, second), fps, frames_each)
    assert main(["perceive", "--video", str(video), "--calibration", str(tmp_path / "cal.json"),
                 "--still", "1.0"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["t"] for line in lines] == [1.0, frames_each / fps + 1.0]
    for line, truth in zip(lines, (first, second), strict=True):
        assert line["table"] == "8ft"
        assert {int(b) for b in line["balls"]} == set(truth.on_table.tolist())
        for b, xy in line["balls"].items():
            assert np.hypot(*(truth.positions[int(b)] - xy)) < 0.003
        game_from_file({"table": line["table"], "balls": line["balls"]})


def test_perceive_video_names_a_missing_file(busy_shot, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "empty.png"), busy_shot.background)
    (tmp_path / "cal.json").write_text(json.dumps(busy_shot.calibration.to_dict() | {"background": "empty.png"}))
    assert main(["perceive", "--video", str(tmp_path / "none.avi"), "--calibration", str(tmp_path / "cal.json")]) == 2
    assert "--video" in capsys.readouterr().err

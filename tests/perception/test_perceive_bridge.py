"""``robopool perceive --video FILE --bridge``: each state at rest published on the bridge's
state key, received by a real Zenoh peer on loopback (explicit tcp/127.0.0.1 endpoints,
multicast scouting off, sessions closed explicitly); ``--camera`` without a camera."""

from __future__ import annotations

import json
import socket
import threading
import time

import cv2
import numpy as np
from conftest import still_video

from physics import TableState
from services.bridge import Keys, PerceptionState, ZenohSettings, decode
from services.cli import main
from services.convert import game_from_wire

FIRST = TableState.from_positions({0: (0.6, 0.5), 1: (1.5, 0.3), 3: (1.8, 0.8), 8: (1.2, 0.7)})
SECOND = TableState.from_positions({0: (0.6, 0.5), 1: (1.5, 0.3), 3: (0.9, 0.25), 8: (1.2, 0.7)})
FPS, FRAMES_EACH = 4.0, 7


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_perceive_video_publishes_each_state_at_rest_on_the_bridge(table, tmp_path, capsys):
    video, cal = still_video(table, tmp_path, (FIRST, SECOND), FPS, FRAMES_EACH)
    port = free_port()
    listener = ZenohSettings(mode="peer", listen=f"tcp/127.0.0.1:{port}", multicast_scouting=False).open()
    got: list[PerceptionState] = []
    arrived = threading.Condition()

    def on_sample(sample) -> None:
        with arrived:
            got.append(decode(PerceptionState, sample.payload.to_bytes()))
            arrived.notify_all()

    try:
        sub = listener.declare_subscriber(Keys.of("t7").state, on_sample)
        assert main(["perceive", "--video", str(video), "--calibration", str(cal), "--still", "1.0",
                     "--bridge", "--table-id", "t7", "--to-move", "1",
                     "--connect", f"tcp/127.0.0.1:{port}", "--no-multicast"]) == 0
        deadline = time.monotonic() + 20
        with arrived:
            while len(got) < 2 and time.monotonic() < deadline:
                arrived.wait(0.2)
        sub.undeclare()
    finally:
        listener.close()
    printed = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(printed) == 2 and len(got) == 2
    assert [m.seq for m in got] == [0, 1] and got[0].stamp <= got[1].stamp
    for message, line, truth in zip(got, printed, (FIRST, SECOND), strict=True):
        game = game_from_wire(message.state, "8ft")  # the bridge's own checks
        assert game.to_move == 1 and not game.ball_in_hand
        assert set(game.balls.on_table.tolist()) == set(truth.on_table.tolist())
        for b in truth.on_table:
            assert np.hypot(*(game.balls.positions[b] - truth.positions[b])) < 0.003
            assert np.allclose(game.balls.positions[b], line["balls"][str(int(b))], atol=1e-6)


def test_perceive_camera_without_a_camera_says_so(busy_shot, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "empty.png"), busy_shot.background)
    (tmp_path / "cal.json").write_text(json.dumps(busy_shot.calibration.to_dict() | {"background": "empty.png"}))
    assert main(["perceive", "--camera", "7", "--calibration", str(tmp_path / "cal.json")]) == 2
    assert "--camera 7: cannot open the camera device" in capsys.readouterr().err


def test_perceive_bridge_needs_a_stream(busy_shot, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "frame.png"), busy_shot.frame)
    assert main(["perceive", str(tmp_path / "frame.png"), "--bridge"]) == 2
    assert "--bridge: publishes the states at rest of a --video or --camera stream" in capsys.readouterr().err

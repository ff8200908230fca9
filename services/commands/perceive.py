"""``robopool perceive``: the ceiling camera's side of robopool (perception/,
docs/perception.md).

- ``perceive FRAME --calibration FILE --table 8ft --json``: the balls in one frame as a
  state file (``GameState.to_dict``'s shape, metres in the table frame) with per-ball
  confidences and the ambiguous balls alongside.
- ``perceive --video FILE --calibration FILE``: each state at rest in a video (every ball
  still for ``--still`` s), one JSON line each; ``--camera N`` reads camera N instead, until
  interrupted.  With ``--bridge`` each state at rest is also published on the Zenoh
  bridge's state key (``robopool/{table}/perception/state``) as a ``PerceptionState``.
- ``perceive calibrate IMAGES… --corners 9x6 --square 0.025 --empty FRAME --out FILE``:
  OpenCV's checkerboard calibration of the lens, the table's four corners proposed from
  an empty-table frame (or given with ``--table-corners``), written as the calibration file.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path

from physics import PRESETS, Table
from services.commands.bridge import add_zenoh_arguments, zenoh_settings_from


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("perceive", help="the table state in ceiling-camera frames; 'perceive calibrate' makes the calibration",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="*", metavar="FRAME | calibrate IMAGES…",
                   help="one image of the table, or 'calibrate' and the checkerboard images")
    p.add_argument("--calibration", help="calibration JSON (docs/perception.md)")
    p.add_argument("--background", help="empty-table frame (default: the calibration's background)")
    p.add_argument("--table", default="8ft", choices=sorted(PRESETS), help="table preset")
    p.add_argument("--min-confidence", type=float, default=0.9, help="below this a ball's identity is ambiguous")
    p.add_argument("--json", action="store_true", help="print the state file as JSON (the default prints a summary)")
    p.add_argument("--draw", metavar="PNG", help="write the frame with the detections drawn on it")
    v = p.add_argument_group("video or camera")
    v.add_argument("--video", help="video file: print each state at rest as a JSON line")
    v.add_argument("--camera", type=int, metavar="N", help="camera device N (OpenCV's index): as --video, until interrupted")
    v.add_argument("--fps", type=float, help="frames per second when the file does not say")
    v.add_argument("--still", type=float, default=1.0, help="seconds every ball must be still (default 1)")
    v.add_argument("--tolerance", type=float, default=0.003, help="how far a still ball may wander, m (default 0.003)")
    b = p.add_argument_group("bridge (with --video or --camera)")
    b.add_argument("--bridge", action="store_true", help="publish each state at rest on the bridge's state key")
    b.add_argument("--table-id", default="default", help="the physical table: robopool/{table}/... (default 'default')")
    b.add_argument("--to-move", type=int, choices=(0, 1), default=0,
                   help="the player to move in the published states (the camera does not see whose turn it is)")
    add_zenoh_arguments(p)
    c = p.add_argument_group("calibrate")
    c.add_argument("--corners", help="checkerboard inner corners, COLSxROWS (e.g. 9x6)")
    c.add_argument("--square", type=float, help="checkerboard square side, m")
    c.add_argument("--empty", help="empty-table frame from the camera: its corners are proposed, and it is the background")
    c.add_argument("--table-corners", help="the four table corners 'u,v u,v u,v u,v' (px), instead of the proposal")
    c.add_argument("--out", help="where to write the calibration JSON")
    p.set_defaults(func=run)


def _image(path: str | None, what: str):
    import cv2

    if path is None:
        raise ValueError(f"{what}: no file given (--background, or 'background' in the calibration)")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"{what}: {path} is not a readable image")
    return img


def run(args: argparse.Namespace) -> int:
    if not 0.0 < args.min_confidence <= 1.0:
        raise ValueError(f"--min-confidence must lie in (0, 1], got {args.min_confidence}")
    if args.inputs[:1] == ["calibrate"]:
        return _calibrate(args, args.inputs[1:])
    if args.video is not None or args.camera is not None:
        if args.inputs or (args.video is not None and args.camera is not None):
            raise ValueError("perceive: give one of FRAME, --video FILE or --camera N")
        return _video(args)
    if args.bridge:
        raise ValueError("--bridge: publishes the states at rest of a --video or --camera stream")
    if len(args.inputs) != 1:
        raise ValueError("perceive: give one FRAME, --video FILE, or 'calibrate IMAGES…'")
    return _frame(args, args.inputs[0])


def _detector(args: argparse.Namespace):
    from perception import Calibration, Detector

    if args.calibration is None:
        raise ValueError("perceive: --calibration is required")
    cal = Calibration.load(args.calibration)
    table = Table.preset(args.table)
    return Detector(cal, table, _image(args.background or cal.background, "background"))


def _frame(args: argparse.Namespace, path: str) -> int:
    import cv2

    from perception import draw, state_dict

    detector = _detector(args)
    frame = _image(path, "frame")
    det = detector.detect(frame)
    out = state_dict(det, detector.table, args.min_confidence)
    if args.draw is not None and not cv2.imwrite(str(args.draw), draw(frame, det, args.min_confidence)):
        raise ValueError(f"--draw: could not write {args.draw}")
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{Path(path).name}: {len(out['balls'])} balls identified, {len(out['ambiguous'])} ambiguous "
              f"({out['method']} lift)")
    return 0


def _video(args: argparse.Namespace) -> int:
    from perception import RestDetector, rest_states

    if args.fps is not None and not args.fps > 0:
        raise ValueError(f"--fps must be > 0, got {args.fps}")
    rest = RestDetector(args.still, args.tolerance)
    detector = _detector(args)
    cap, frames = _camera(args) if args.camera is not None else _video_file(args)
    publish = _Publisher(args, detector.table.name) if args.bridge else None
    try:
        for state in rest_states(detector, frames, rest, args.min_confidence):
            print(json.dumps(state), flush=True)
            if publish is not None:
                publish(state)
    except KeyboardInterrupt:
        pass
    finally:
        cap.release()
        if publish is not None:
            publish.close()
    return 0


def _video_file(args: argparse.Namespace):
    import cv2

    if not Path(args.video).is_file():
        raise ValueError(f"--video: {args.video}: no such file")
    cap = cv2.VideoCapture(str(args.video))
    if not cap.isOpened():
        raise ValueError(f"--video: {args.video} is not a readable video")
    fps = args.fps or cap.get(cv2.CAP_PROP_FPS)
    if not fps or fps <= 0:
        cap.release()
        raise ValueError(f"--video: {args.video} does not give its frame rate; pass --fps")

    def frames() -> Iterator[tuple[float, object]]:
        i = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                return
            yield i / fps, frame
            i += 1

    return cap, frames()


def _camera(args: argparse.Namespace):
    """Camera ``--camera N``'s frames, timed by the clock as they arrive."""
    import time

    import cv2

    if args.camera < 0:
        raise ValueError(f"--camera must be a device index ≥ 0, got {args.camera}")
    cap = cv2.VideoCapture(args.camera)
    if not cap.isOpened():
        cap.release()
        raise ValueError(f"--camera {args.camera}: cannot open the camera device (is it connected, and is "
                         f"/dev/video{args.camera} readable?)")

    def frames() -> Iterator[tuple[float, object]]:
        t0 = time.monotonic()
        while True:
            ok, frame = cap.read()
            if not ok:
                raise ValueError(f"--camera {args.camera}: the camera stopped giving frames")
            yield time.monotonic() - t0, frame

    return cap, frames()


class _Publisher:
    """Publishes states at rest (``rest_states``' dicts) on the bridge's state key as
    ``PerceptionState`` messages (seq from 0, stamped now); owns its Zenoh session."""

    def __init__(self, args: argparse.Namespace, table: str) -> None:
        from services.bridge import Keys

        self.key = Keys.of(args.table_id).state
        self.to_move = args.to_move
        self.table = table
        self.seq = 0
        self.session = zenoh_settings_from(args).open()
        self.publisher = self.session.declare_publisher(self.key)

    def __call__(self, state: dict) -> None:
        import time

        from pydantic import ValidationError

        from services.bridge import PerceptionState, encode

        balls = [{"id": int(b), "x": xy[0], "y": xy[1]} for b, xy in state["balls"].items()]
        game = {"table": self.table, "balls": balls, "groups": ["open", "open"], "to_move": self.to_move,
                "ball_in_hand": "0" not in state["balls"]}
        try:
            message = PerceptionState.model_validate({"seq": self.seq, "stamp": time.time(), "state": game})
        except ValidationError as err:  # e.g. no ball certain: nothing a planner could use
            print(f"robopool perceive: state at t={state['t']} s not published: {err.errors()[0]['msg']}",
                  file=sys.stderr, flush=True)
            return
        self.publisher.put(encode(message))
        self.seq += 1

    def close(self) -> None:
        try:
            self.publisher.undeclare()
        finally:
            self.session.close()


def _pattern(text: str | None) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in (text or "").lower().split("x"))
    except ValueError:
        raise ValueError(f"--corners must be the checkerboard's inner corners COLSxROWS, e.g. 9x6; got {text!r}") from None
    return cols, rows


def _table_corners(text: str):
    import numpy as np

    try:
        pts = np.array([[float(v) for v in p.split(",")] for p in text.split()])
    except ValueError:
        pts = np.zeros((0,))
    if pts.shape != (4, 2):
        raise ValueError(f"--table-corners must be four 'u,v' pixel pairs, (0, 0) (L, 0) (L, W) (0, W); got {text!r}")
    return pts


def _calibrate(args: argparse.Namespace, images: list[str]) -> int:
    from perception import Calibration, calibrate_camera, propose_corners

    pattern = _pattern(args.corners)
    if args.square is None:
        raise ValueError("perceive calibrate: --square (the checkerboard's square side, m) is required")
    if args.empty is None or args.out is None:
        raise ValueError("perceive calibrate: --empty (an empty-table frame) and --out (the calibration file) are required")
    if not images:
        raise ValueError("perceive calibrate: no checkerboard images given")
    given = _table_corners(args.table_corners) if args.table_corners is not None else None
    boards = [_image(p, "checkerboard image") for p in images]
    empty = _image(args.empty, "--empty")
    if empty.shape != boards[0].shape:
        raise ValueError(f"--empty: {empty.shape[1]} × {empty.shape[0]} px, but the checkerboard images are "
                         f"{boards[0].shape[1]} × {boards[0].shape[0]}")
    lens = calibrate_camera(boards, pattern, args.square)
    corners = given if given is not None else propose_corners(empty, lens.camera_matrix, lens.dist_coeffs)
    out = Path(args.out)
    background = os.path.relpath(Path(args.empty).resolve(), out.resolve().parent)
    cal = Calibration(corners, (empty.shape[1], empty.shape[0]), lens.camera_matrix, lens.dist_coeffs, background)
    cal.save(out)
    print(json.dumps({"calibration": str(out), "rms_px": round(lens.rms_px, 4),
                      "boards_used": [images[i] for i in lens.used],
                      "corners_px": [[round(float(v), 2) for v in p] for p in corners],
                      "corners": "given" if given is not None else
                                 "proposed: check them on the empty frame (docs/perception.md), or pass --table-corners"}))
    return 0

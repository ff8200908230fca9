"""Perception on rendered frames (issue 29 item 8): how well the detector recovers a table
state it has never seen.

Each frame (seeded): a random rack broken with a perturbed break stroke and simulated to
rest (a post-break table), seen by a random ceiling camera (1.5–1.9 m up, off centre,
yawed, a random lens), balls turned at random, three lamps at a random height, the
default sensor (blur, noise, JPEG 90).  The calibration is exact (the corners projected
through the true camera; with ``camera_matrix`` and ``dist_coeffs``: the PnP lift); the
cloth homography (corners alone, no lens model) is measured as a lift only: the true
centres projected through the true camera and lifted back, with this lens and with the same
camera without distortion.

Per frame the detections are matched to the true balls (one to one, nearest first,
within one radius).  Reported: position error (mm, of the settled positions the state file
holds) median / p95 / p99 / max; identities among the matched balls: certain and correct,
certain and wrong, ambiguous (reported as such, never guessed); missed balls (true balls
with no detection) and phantom balls (detections of no ball) as shares of the true balls;
the detection time per frame (ms, median; rendering not counted).  Prints JSON.

Usage: nice python bench/perception.py [--frames 100] [--seed 0] [--size 1280x720]
       [--checkpoint FILE]  (one JSON line per frame appended; a rerun resumes)
       taskset -c 1 nice python bench/perception.py --timing 30
       (detection time alone: frames rendered first, then each detected 3 times, the best
       kept; pin it to one core)
       python bench/perception.py --summary FILE [FILE…]
       (the frames of checkpoint files, e.g. of runs over disjoint seeds side by side,
       summarised as they are; nothing measured)
       python bench/perception.py --seed 3 --draw docs/images/perception-detections.jpg
       (frame ``seed``'s detections drawn, docs/perception.md's picture; nothing measured)
       nice python bench/perception.py --plans 30 [--seed 2000] [--control CHECKPOINT…] [--checkpoint FILE]
       (end to end: frames ``seed``… planned at depth 1 from the true state, from the
       detected one (the state file's certain balls) and, with ``--control``, from the true
       state moved by errors drawn from those checkpoints' detections; each plan's choice
       against the true plan's (the same shot: kind, ball and pocket; the same stroke: also
       within ``ANGLE_TOL`` and ``IMPULSE_TOL``) and judged on the true table: ``plan_case``)
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import cv2
import numpy as np

from perception import Calibration, Detector, draw, settle, state_dict
from perception.calibration import table_corners
from perception.camera import Camera
from perception.lift import lift_from
from perception.render import render, render_background
from perception.scene import R, Scene, overhead_lights, random_camera, random_rotations
from physics import Stroke, Table, break_stroke, rack, simulate

MIN_CONFIDENCE = 0.9
ANGLE_TOL, IMPULSE_TOL = math.radians(0.5), 0.05  # the same stroke: this close in aim and in impulse (relative)
EXECUTIONS = 64  # noisy executions of each chosen stroke on the true table


def post_break_state(table: Table, rng: np.random.Generator, seed: int):
    """A random rack after a break aimed up to 1.5° off the apex at 80–100 % of break speed."""
    state = rack(table, seed)
    base = break_stroke(table, state)
    stroke = Stroke(angle=base.angle + math.radians(rng.uniform(-1.5, 1.5)),
                    impulse=base.impulse * rng.uniform(0.8, 1.0))
    return simulate(table, state, stroke).final


def frame_case(table: Table, seed: int, size: tuple[int, int]):
    rng = np.random.default_rng(seed)
    balls = post_break_state(table, rng, seed)
    cam = random_camera(rng, table, size)
    scene = Scene(table, balls, cam, random_rotations(rng), overhead_lights(table, rng.uniform(0.8, 1.2)))
    frame = render(scene, rng)
    background = render_background(scene, rng, 8)
    corners = cam.project(table_corners(table))
    return scene, frame, background, corners


def match(truth: np.ndarray, found: np.ndarray) -> list[tuple[int, int, float]]:
    """(true id, detection index, distance m) pairs, nearest first, one to one, < R apart."""
    ids = np.flatnonzero(~np.isnan(truth[:, 0]))
    if len(found) == 0 or len(ids) == 0:
        return []
    d = np.hypot(truth[ids, 0][:, None] - found[None, :, 0], truth[ids, 1][:, None] - found[None, :, 1])
    pairs, used_t, used_d = [], set(), set()
    for flat in np.argsort(d, axis=None):
        i, k = np.unravel_index(flat, d.shape)
        if d[i, k] >= R:
            break
        if i in used_t or k in used_d:
            continue
        used_t.add(i)
        used_d.add(k)
        pairs.append((int(ids[i]), int(k), float(d[i, k])))
    return pairs


def measure(det, truth: np.ndarray, table: Table) -> dict:
    xy = settle(det.xy, table) if len(det) else det.xy
    pairs = match(truth, xy)
    certain = det.certain(MIN_CONFIDENCE)
    right = sum(1 for b, k, _ in pairs if certain[k] and det.ids[k] == b)
    wrong = sum(1 for b, k, _ in pairs if certain[k] and det.ids[k] != b)
    n_true = int((~np.isnan(truth[:, 0])).sum())
    return {"errors_mm": [round(e * 1000, 4) for _, _, e in pairs], "right": right, "wrong": wrong,
            "ambiguous": len(pairs) - right - wrong, "true": n_true, "missed": n_true - len(pairs),
            "phantom": len(det) - len(pairs)}


def run_frame(table: Table, seed: int, size: tuple[int, int]) -> dict:
    scene, frame, background, corners = frame_case(table, seed, size)
    cam, truth = scene.camera, scene.balls.positions
    out: dict = {"seed": seed}
    detector = Detector(Calibration(corners, cam.size, cam.K, cam.dist), table, background)
    t0 = time.perf_counter()
    det = detector.detect(frame)
    ms = (time.perf_counter() - t0) * 1000
    out["pnp"] = measure(det, truth, table) | {"ms": round(ms, 2)}
    out["homography_mm"] = homography_errors(cam, truth, table)
    return out


def homography_errors(cam: Camera, truth: np.ndarray, table: Table) -> dict:
    """The cloth homography's error (mm) at the true ball centres, with the frame's lens
    and with the same pose through a distortion-free lens."""
    xy = truth[~np.isnan(truth[:, 0])]
    centres = np.column_stack([xy, np.full(len(xy), R)])
    out = {}
    for name, c in (("lens", cam), ("no_lens", Camera(cam.K, np.zeros(5), cam.R, cam.t, cam.size))):
        lift = lift_from(Calibration(c.project(table_corners(table)), c.size), table)
        out[name] = [round(float(e) * 1000, 3) for e in np.hypot(*(lift.to_table(c.project(centres)) - xy).T)]
    return out


def summary(rows: list[dict], lift: str) -> dict:
    errors = np.array([e for r in rows for e in r[lift]["errors_mm"]])
    total = {k: sum(r[lift][k] for r in rows) for k in ("right", "wrong", "ambiguous", "true", "missed", "phantom")}
    matched = total["right"] + total["wrong"] + total["ambiguous"]
    return {
        "position_error_mm": percentiles(errors),
        "identity_share": {k: round(total[k] / max(matched, 1), 4) for k in ("right", "wrong", "ambiguous")},
        "missed_share": round(total["missed"] / max(total["true"], 1), 4),
        "phantom_share": round(total["phantom"] / max(total["true"], 1), 4),
        "balls": total["true"], "matched": matched, "missed": total["missed"], "phantom": total["phantom"],
        "frames_with_a_miss": sum(1 for r in rows if r[lift]["missed"]),
        "frame_ms_median": round(float(np.median([r[lift]["ms"] for r in rows])), 1),
    }


def homography_summary(rows: list[dict]) -> dict:
    return {k: percentiles([e for r in rows for e in r["homography_mm"][k]]) for k in ("lens", "no_lens")}


def _ranges(seeds: list[int]) -> list[list[int]]:
    """[[first, last], …] runs of consecutive seeds."""
    out: list[list[int]] = []
    for s in seeds:
        if out and s == out[-1][1] + 1:
            out[-1][1] = s
        else:
            out.append([s, s])
    return out


def percentiles(values) -> dict:
    v = np.asarray(values, dtype=np.float64)
    if len(v) == 0:
        return {"median": None, "p95": None, "p99": None, "max": None}
    return {k: round(float(np.percentile(v, p)), 3) for k, p in (("median", 50), ("p95", 95), ("p99", 99), ("max", 100))}


def plan_case(table: Table, seed: int, size: tuple[int, int], errors_mm: np.ndarray | None = None,
              executions: int = EXECUTIONS) -> dict:
    """One frame's plans (depth 1, the planner's defaults, seed ``seed``) from the true
    state and from the detected state file (its certain balls); with ``errors_mm`` also
    from the control: the true state with each ball moved by an error drawn from those
    (the detector's own distribution, in a random direction; redrawn while balls overlap).

    Each plan's choice is compared with the true state's: the same shot (kind, ball,
    pocket) and the same stroke (also within ``ANGLE_TOL`` and ``IMPULSE_TOL``).  Each is
    then judged on the true table: ``q_regret``, the true plan's Q of its best less its Q
    of the same shot (kind, ball, pocket, spin; the nearest impulse), None where the true
    plan has no such shot; and the stroke itself executed ``executions`` times on the true
    table with the robot's noise (common random numbers across the plans): the share that
    pots legally, fouls, wins and loses."""
    from planner.search import PlanConfig, plan
    from services.io import game_from_file
    from workers import LocalBackend

    scene, frame, background, corners = frame_case(table, seed, size)
    cam = scene.camera
    det = Detector(Calibration(corners, cam.size, cam.K, cam.dist), table, background).detect(frame)
    seen = state_dict(det, table, MIN_CONFIDENCE)["balls"]
    true = {str(int(b)): [float(v) for v in scene.balls.positions[b]] for b in scene.balls.on_table}
    config, backend = PlanConfig(depth=1, seed=seed, suggestions=1000), LocalBackend()
    out: dict = {"seed": seed, "balls": len(true), "seen": len(seen)}
    games = {"true": game_from_file(_state_file(table, true))}
    try:
        games["detected"] = game_from_file(_state_file(table, seen))
    except ValueError as err:
        out["detected_error"] = str(err)
    if errors_mm is not None:
        games["control"] = _control_game(table, true, errors_mm, np.random.default_rng(10_000 + seed))
    plans = {name: plan(game, config, backend) for name, game in games.items()}
    truth = plans["true"]
    outcomes = {name: executed_outcomes(games["true"], p, config, seed, executions) for name, p in plans.items()}
    for name, p in plans.items():
        b = p.best
        row = {"kind": b.kind, "ball": b.ball, "pocket": b.pocket, "angle": b.stroke.angle, "impulse": b.stroke.impulse,
               "foul": p.foul, "q": b.q, **outcomes[name]}
        if name != "true":
            same_shot = _shot(truth) == _shot(p)
            da = abs(math.remainder(truth.stroke.angle - p.stroke.angle, 2 * math.pi))
            row |= {"same_shot": same_shot, "angle_diff_deg": round(math.degrees(da), 4),
                    "same_stroke": bool(same_shot and da <= ANGLE_TOL and abs(truth.stroke.impulse - p.stroke.impulse)
                                        <= IMPULSE_TOL * truth.stroke.impulse),
                    "q_regret": q_regret(truth, p),
                    "pot_regret": outcomes["true"]["pots"] - outcomes[name]["pots"]}
        out[name] = row
    return out


def _state_file(table: Table, balls: dict) -> dict:
    return {"table": table.name, "balls": balls, "ball_in_hand": "0" not in balls}


def _control_game(table: Table, true: dict, errors_mm: np.ndarray, rng: np.random.Generator):
    """The true state with each ball moved by one of ``errors_mm`` in a random direction,
    redrawn (up to 50 times) while a ball overlaps another or leaves the table."""
    from services.io import game_from_file

    for _ in range(50):
        e = rng.choice(errors_mm, len(true)) / 1000
        a = rng.uniform(0, 2 * math.pi, len(true))
        moved = {b: [xy[0] + e[i] * math.cos(a[i]), xy[1] + e[i] * math.sin(a[i])] for i, (b, xy) in enumerate(true.items())}
        try:
            return game_from_file(_state_file(table, moved))
        except ValueError:
            continue
    raise RuntimeError("the control: no draw of the errors left the balls apart in 50 tries")


def _shot(p) -> tuple:
    return (p.foul, p.best.kind, p.best.ball, p.best.pocket)


def q_regret(truth, other) -> float | None:
    """The true plan's Q of its best less its Q of ``other``'s chosen pot: the suggestion
    of the same ball, pocket and spin with the nearest impulse, then angle (None: ``other``
    chose a safety, or found no stroke while the true plan did, or the true plan has no
    such pot; 0 where both plans found no stroke)."""
    if truth.foul or other.foul:
        return 0.0 if truth.foul and other.foul else None
    b = other.best
    if b.kind != "pot":  # a safety has no ball or pocket to match it by
        return None
    same = [s for s in truth.suggestions if (s.kind, s.ball, s.pocket) == (b.kind, b.ball, b.pocket)
            and abs(s.stroke.top - b.stroke.top) < 1e-9 and abs(s.stroke.side - b.stroke.side) < 1e-9]
    if not same:
        return None
    m = min(same, key=lambda s: (abs(math.log(s.stroke.impulse / b.stroke.impulse)),
                                 abs(math.remainder(s.stroke.angle - b.stroke.angle, 2 * math.pi))))
    return float(truth.q - m.q)


def executed_outcomes(game, p, config, seed: int, n: int) -> dict:
    """``p``'s chosen stroke played ``n`` times on ``game`` (the true table) as the world
    plays it (planner.game.runner.execute: placement, reach, the robot's noise, physics,
    rules), execution i with the noise of stroke number i of game ``seed``: shares that pot
    legally, foul, win and lose."""
    from planner.game.agent import Action
    from planner.game.runner import execute

    class Robot:
        name, skill, reach = "robot", config.robot, config.kinematic_mode

    action = Action(None if p.foul else p.stroke, placement=p.placement, ball=p.ball, pocket=p.pocket,
                    reposition=p.repositioned)
    verdicts = [execute(game, action, Robot(), seed, i, config.profile, config.params)[1] for i in range(n)]
    me = game.to_move
    return {"pots": sum(v.legal_pot for v in verdicts) / n, "fouls": sum(bool(v.foul) for v in verdicts) / n,
            "wins": sum(v.winner == me for v in verdicts) / n,
            "losses": sum(v.winner is not None and v.winner != me for v in verdicts) / n}


def plans_summary(rows: list[dict]) -> dict:
    out: dict = {"states": len(rows)}
    for name in ("detected", "control"):
        have = [r for r in rows if name in r]
        if not have:
            continue
        qs = [r[name]["q_regret"] for r in have if r[name]["q_regret"] is not None and r[name]["kind"] != "safety"]
        pots = [r[name]["pot_regret"] for r in have]
        fouls = [r[name]["fouls"] - r["true"]["fouls"] for r in have]
        out[name] = {
            "states": len(have),
            "same_shot": sum(r[name]["same_shot"] for r in have),
            "same_stroke": sum(r[name]["same_stroke"] for r in have),
            "same_stroke_share": round(sum(r[name]["same_stroke"] for r in have) / len(have), 4),
            "q_regret": {"matched": len(qs), "mean": _mean(qs), "median": _median(qs),
                         "p90": None if not qs else round(float(np.percentile(qs, 90)), 4),
                         "above_0.05": sum(q > 0.05 for q in qs)},
            "pot_regret": _mean_se(pots), "more_fouls": _mean_se(fouls),
            "chose": {k: sum(r[name]["kind"] == k for r in have) for k in ("pot", "safety", "foul")},
            "pots": _mean([r[name]["pots"] for r in have]), "fouls": _mean([r[name]["fouls"] for r in have]),
        }
    out["true"] = {"pots": _mean([r["true"]["pots"] for r in rows]), "fouls": _mean([r["true"]["fouls"] for r in rows])}
    out["true"]["chose"] = {k: sum(r["true"]["kind"] == k for r in rows) for k in ("pot", "safety", "foul")}
    if "control" in out:  # perception against the control, state by state
        both = [r for r in rows if "detected" in r and "control" in r]
        out["detected_minus_control"] = {
            "states": len(both),
            "same_stroke": _mean_se([int(r["detected"]["same_stroke"]) - int(r["control"]["same_stroke"]) for r in both]),
            "pot_regret": _mean_se([r["detected"]["pot_regret"] - r["control"]["pot_regret"] for r in both]),
            "fouls": _mean_se([r["detected"]["fouls"] - r["control"]["fouls"] for r in both]),
        }
    return out


def _mean_se(v: list[float]) -> dict:
    """The mean and its standard error (None below two values)."""
    return {"mean": _mean(v), "se": None if len(v) < 2 else round(float(np.std(v, ddof=1) / math.sqrt(len(v))), 4)}


def _mean(v) -> float | None:
    return None if len(v) == 0 else round(float(np.mean(v)), 4)


def _median(v) -> float | None:
    return None if len(v) == 0 else round(float(np.median(v)), 4)


def timing(table: Table, seed: int, n: int, size: tuple[int, int]) -> dict:
    """Detection time per frame (ms; the best of 3 after a first run), frames ``seed``…"""
    import os

    cases = [frame_case(table, s, size) for s in range(seed, seed + n)]
    load0 = os.getloadavg()[0]
    best = []
    for scene, frame, background, corners in cases:
        cam = scene.camera
        detector = Detector(Calibration(corners, cam.size, cam.K, cam.dist), table, background)
        detector.detect(frame)
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            detector.detect(frame)
            runs.append((time.perf_counter() - t0) * 1000)
        best.append(min(runs))
    return {"frame_ms": percentiles(best), "load_average": [round(load0, 2), round(os.getloadavg()[0], 2)]}


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _resume(checkpoint: str | None) -> dict[int, dict]:
    """The rows of a JSON-lines checkpoint by seed (none when it does not exist yet)."""
    if not checkpoint or not Path(checkpoint).exists():
        return {}
    return {r["seed"]: r for r in map(json.loads, Path(checkpoint).read_text().splitlines())}


def _append(checkpoint: str | None, row: dict) -> None:
    if checkpoint:
        with Path(checkpoint).open("a") as f:
            f.write(json.dumps(row) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0, help="frame i uses seed + i")
    ap.add_argument("--size", default="1280x720", help="WIDTHxHEIGHT px")
    ap.add_argument("--table", default="8ft")
    ap.add_argument("--checkpoint", help="JSON-lines file of per-frame results; a rerun resumes from it")
    ap.add_argument("--draw", metavar="PNG", help="only draw frame --seed's detections into PNG")
    ap.add_argument("--plans", type=int, metavar="N", help="only the end-to-end plans of N frames from --seed")
    ap.add_argument("--control", nargs="+", metavar="FILE",
                    help="with --plans: also plan the true state with each ball moved by a position error drawn "
                         "from these checkpoints' (the detector's own errors)")
    ap.add_argument("--summary", nargs="+", metavar="FILE", help="only summarise these checkpoints' frames")
    ap.add_argument("--timing", type=int, metavar="N", help="only time the detection of N frames from --seed")
    args = ap.parse_args(argv)
    head = commit()  # the code this run measures (frames resumed from a checkpoint were measured earlier)
    if args.frames < 1:
        raise SystemExit("--frames must be ≥ 1")
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size must be WIDTHxHEIGHT, got {args.size!r}") from None
    table = Table.preset(args.table)
    if args.draw:
        scene, frame, background, corners = frame_case(table, args.seed, (w, h))
        cam = scene.camera
        det = Detector(Calibration(corners, cam.size, cam.K, cam.dist), table, background).detect(frame)
        cv2.imwrite(args.draw, draw(frame, det, MIN_CONFIDENCE))
        return 0
    if args.plans is not None:
        if args.plans < 1:
            raise SystemExit("--plans must be ≥ 1")
        errors = None
        if args.control:
            errors = np.array([e for f in args.control for r in map(json.loads, Path(f).read_text().splitlines())
                               for e in r["pnp"]["errors_mm"]])
        done = _resume(args.checkpoint)
        rows = []
        for s in range(args.seed, args.seed + args.plans):
            if s not in done:
                done[s] = plan_case(table, s, (w, h), errors)
                _append(args.checkpoint, done[s])
            rows.append(done[s])
        print(json.dumps({"plans": args.plans, "seed": args.seed, "size": [w, h], "table": args.table, "depth": 1,
                          "control_errors": None if errors is None else {"from": args.control, "n": len(errors)},
                          "executions": EXECUTIONS,
                          "angle_tol_deg": math.degrees(ANGLE_TOL), "impulse_tol": IMPULSE_TOL, "commit": head,
                          "python": platform.python_version(), **plans_summary(rows)}, indent=2))
        return 0
    if args.timing is not None:
        if args.timing < 1:
            raise SystemExit("--timing must be ≥ 1")
        print(json.dumps({"timing": args.timing, "seed": args.seed, "size": [w, h], "commit": head,
                          "python": platform.python_version(), **timing(table, args.seed, args.timing, (w, h))},
                         indent=2))
        return 0
    if args.summary:
        done = {r["seed"]: r for f in args.summary for r in map(json.loads, Path(f).read_text().splitlines())}
        chosen = [done[k] for k in sorted(done)]
        print(json.dumps({"frames": len(chosen), "seeds": _ranges(sorted(done)), "size": [w, h], "table": args.table,
                          "min_confidence": MIN_CONFIDENCE, "summarised_at": head, "python": platform.python_version(),
                          "pnp": summary(chosen, "pnp"), "homography_lift_error_mm": homography_summary(chosen)},
                         indent=2))
        return 0
    rows = _resume(args.checkpoint)
    seeds = range(args.seed, args.seed + args.frames)
    for s in seeds:
        if s not in rows:
            rows[s] = run_frame(table, s, (w, h))
            _append(args.checkpoint, rows[s])
    chosen = [rows[s] for s in seeds]
    print(json.dumps({
        "frames": args.frames, "seed": args.seed, "size": [w, h], "table": args.table,
        "min_confidence": MIN_CONFIDENCE, "commit": head, "python": platform.python_version(),
        "pnp": summary(chosen, "pnp"), "homography_lift_error_mm": homography_summary(chosen),
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

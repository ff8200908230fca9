"""``robopool plot <kind>``: figures written to image files.  Each kind is one entry in
``PLOTS`` — a function adding its sub-subparser; add a plot by adding an entry.

``shot``: one stroke on a state file, every ball's path and the events; ``plan``: the
planner's stroke for a state file with its top suggestions; ``game``: a game record
(``robopool play --record``, ``robopool demo``) as a grid of frames (PNG) or a GIF;
``reach``: the robot's reach (paper Fig. 3); ``break``: a player's searched break on one
rack, with its rates measured on fresh racks.  Angles are degrees here, radians inside.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from physics import DEFAULT_PARAMS, Stroke, Table, simulate
from planner.drawing.games import game_frames, record_games, tile, write_gif, write_image
from planner.drawing.pictures import plan_figure, shot_figure, write
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.game.state import new_game
from planner.robot.reach import DEFAULT_PROFILE, RobotProfile
from planner.robot.reach_plot import plot_reach
from planner.search import plan
from planner.search.breaks import break_for, searched_break
from services.commands.plan import (
    add_backend_arguments,
    add_plan_arguments,
    backend_from,
    config_from,
    human_model_arg,
)
from services.io import game_from_file, load_json, stroke_from_file


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="draw a figure to an image file")
    kinds = p.add_subparsers(dest="plot", required=True, metavar="KIND")
    for add in PLOTS.values():
        add(kinds)


def _add_reach(kinds: argparse._SubParsersAction) -> None:
    p = kinds.add_parser("reach", help="the robot's reach over the table (paper Fig. 3)")
    p.add_argument("--out", required=True, help="output image path (PNG)")
    p.add_argument("--table", default="8ft", help="table preset")
    p.add_argument("--l-min", type=float, default=DEFAULT_PROFILE.l_min,
                   help="closest admissible cue-ball–cushion distance behind the ball, m")
    p.add_argument("--l-max", type=float, default=DEFAULT_PROFILE.l_max,
                   help="farthest admissible cue-ball–cushion distance behind the ball, m")
    p.add_argument("--grid", type=float, default=0.01, help="grid spacing of cue-ball positions, m")
    p.set_defaults(func=run_reach)


def run_reach(args: argparse.Namespace) -> int:
    profile = RobotProfile(l_min=args.l_min, l_max=args.l_max)
    out = plot_reach(Table.preset(args.table), args.out, profile=profile, grid=args.grid)
    print(f"wrote {out}")
    return 0


def _add_width(p: argparse.ArgumentParser, default: int) -> None:
    p.add_argument("--width", type=int, default=default, help="image width of one table, pixels")


def _add_shot(kinds: argparse._SubParsersAction) -> None:
    p = kinds.add_parser("shot", help="one stroke on a state file: every ball's path, events marked")
    p.add_argument("state", help="JSON state file (GameState.to_dict's shape; may hold a 'stroke')")
    p.add_argument("--out", required=True, help="output image path (PNG)")
    p.add_argument("--angle", type=float, help="stroke angle, degrees (overrides the file's stroke)")
    p.add_argument("--impulse", type=float, help="stroke impulse, N·s")
    p.add_argument("--side", type=float, default=0.0, help="side offset, units of R")
    p.add_argument("--top", type=float, default=0.0, help="top offset, units of R")
    _add_width(p, 900)
    p.set_defaults(func=run_shot)


def shot_stroke(data: dict, args: argparse.Namespace) -> Stroke:
    """The stroke of a state file's ``stroke`` with the command line's values over it."""
    stroke = dict(data.get("stroke", {}))
    if args.angle is not None:
        stroke["angle_deg"] = args.angle
        stroke.pop("angle", None)
    if args.impulse is not None:
        stroke["impulse"] = args.impulse
    if not stroke:
        raise ValueError("no stroke: give --angle and --impulse, or a 'stroke' in the state file")
    stroke.setdefault("side", args.side)
    stroke.setdefault("top", args.top)
    return stroke_from_file(stroke)


def run_shot(args: argparse.Namespace) -> int:
    data = load_json(args.state)
    game = game_from_file(data)
    stroke = shot_stroke(data, args)
    result = simulate(game.table, game.balls, stroke, record=True)
    pots = ", ".join(f"ball {b} → pocket {p}" for b, p in result.pocketed) or "nothing"
    lines = ((f"stroke {math.degrees(stroke.angle):.2f}°, {stroke.impulse:.3f} N·s "
             f"({stroke.impulse / DEFAULT_PARAMS.mass:.2f} m/s), side {stroke.side:+.2f} R, top {stroke.top:+.2f} R"),
             (f"first contact: {result.first_contact}; pocketed: {pots}; {result.n_events} events over "
             f"{result.duration:.2f} s"))
    fig, _ = shot_figure(game.table, game.balls, result, stroke, lines=lines, width_px=args.width)
    print(f"wrote {write(fig, args.out)}")
    return 0


def _add_plan(kinds: argparse._SubParsersAction) -> None:
    p = kinds.add_parser("plan", help="the planner's stroke for a state file: ghost ball, pocket, suggestions")
    p.add_argument("state", help="JSON state file (GameState.to_dict's shape)")
    p.add_argument("--out", required=True, help="output image path (PNG)")
    p.add_argument("--seed", type=int, default=0, help="plan seed (same seed, same plan)")
    p.add_argument("--top", type=int, default=4, help="suggestions drawn and listed")
    add_plan_arguments(p)
    add_backend_arguments(p)
    _add_width(p, 900)
    p.set_defaults(func=run_plan)


def run_plan(args: argparse.Namespace) -> int:
    game = game_from_file(load_json(args.state))
    backend = backend_from(args)
    try:
        result = plan(game, config_from(args, args.seed, human_model_arg(args)), backend)
    finally:
        backend.close()
    st = result.stats
    lines = ((f"player {result.player} to move; depth {st.depth}, {args.opponent_mode} opponent, "
             f"{args.kinematic_mode}; {st.simulations} simulations, {st.seconds:.2f} s"),)
    fig, _ = plan_figure(game.table, game.balls, result, args.top, lines, args.width)
    print(f"wrote {write(fig, args.out)}")
    return 0


def _add_game(kinds: argparse._SubParsersAction) -> None:
    p = kinds.add_parser("game", help="a recorded game, one frame per stroke: a grid (PNG) or an animated GIF")
    p.add_argument("record", help="game record (JSON) from `robopool play --record` or `robopool demo`")
    p.add_argument("--out", required=True, help="output image: .png (grid of frames) or .gif (animation)")
    p.add_argument("--game", type=int, default=0, help="which game of the record (0-based)")
    p.add_argument("--strokes", metavar="A:B", help="only strokes A to B−1 (a Python slice: 0:8; --strokes=-6: for the last six)")
    p.add_argument("--cols", type=int, default=4, help="frames per row of the grid")
    p.add_argument("--frame-ms", type=int, default=900, help="GIF: milliseconds per frame")
    _add_width(p, 360)
    p.set_defaults(func=run_game)


def stroke_slice(text: str) -> slice:
    """``A:B`` (either side may be empty) as a slice."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        return slice(*(int(p) if p.strip() else None for p in parts))
    except ValueError:
        raise ValueError(f"--strokes {text!r}: expected A:B, e.g. 0:8 or -6:") from None


def run_game(args: argparse.Namespace) -> int:
    games = record_games(load_json(args.record), str(args.record))
    if not 0 <= args.game < len(games):
        raise ValueError(f"--game {args.game}: the record holds games 0 to {len(games) - 1}")
    game = games[args.game]
    if args.strokes:
        game = {**game, "strokes": game["strokes"][stroke_slice(args.strokes)]}
    frames = game_frames(game, args.width)
    if not frames:
        raise ValueError(f"game {args.game} of the record has no strokes")
    if str(args.out).lower().endswith(".gif"):
        out = write_gif(frames, args.out, args.frame_ms)
    else:
        out = write_image(tile(frames, args.cols), args.out)
    print(f"wrote {out} ({len(frames)} strokes)")
    return 0


BREAK_PLAYERS = {"robot": (ROBOT_DEFAULT, DEFAULT_PROFILE), "robot-anywhere": (ROBOT_DEFAULT, None),
                 "human": (HUMAN_DEFAULT, None)}


def _add_break(kinds: argparse._SubParsersAction) -> None:
    p = kinds.add_parser("break", help="a player's searched break on a rack, with its measured rates")
    p.add_argument("--out", required=True, help="output image path (PNG)")
    p.add_argument("--table", default="8ft", help="table preset")
    p.add_argument("--player", choices=sorted(BREAK_PLAYERS), default="robot",
                   help="robot (with its reach), robot-anywhere (without constraints) or human")
    p.add_argument("--rack", type=int, default=1, help="rack seed drawn")
    _add_width(p, 900)
    p.set_defaults(func=run_break)


def run_break(args: argparse.Namespace) -> int:
    table = Table.preset(args.table)
    skill, profile = BREAK_PLAYERS[args.player]
    shot = break_for(table, skill, profile)
    game, stroke, spot = searched_break(new_game(table, args.rack), skill, profile)
    result = simulate(table, game.balls, stroke, record=True)
    lines = ((f"{args.player} on {args.table}: cue ball at ({spot[0]:.3f}, {spot[1]:.3f}) m, "
              f"{math.degrees(stroke.angle):.2f}°, {stroke.impulse:.3f} N·s, side {stroke.side:+.2f} R, "
              f"top {stroke.top:+.2f} R"),
             (f"over {shot.racks} fresh racks with its noise: legal {shot.legal:.1%}, scratch {shot.scratch:.1%}, "
              f"keeps the table {shot.keep:.1%}, {shot.pocketed:.2f} balls pocketed"))
    fig, _ = shot_figure(table, game.balls, result, stroke, placement=spot, lines=lines, width_px=args.width)
    print(f"wrote {write(fig, args.out)}")
    return 0


PLOTS: dict[str, Callable[[argparse._SubParsersAction], None]] = {
    "reach": _add_reach, "shot": _add_shot, "plan": _add_plan, "game": _add_game, "break": _add_break,
}

"""``robopool plot <kind>``: figures written to image files.  Each kind is one entry in
``PLOTS`` — a function adding its sub-subparser; add a plot by adding an entry."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from physics import Table
from planner.robot.reach import DEFAULT_PROFILE, RobotProfile
from planner.robot.reach_plot import plot_reach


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


PLOTS: dict[str, Callable[[argparse._SubParsersAction], None]] = {"reach": _add_reach}

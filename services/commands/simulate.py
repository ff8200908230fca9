"""``robopool simulate``: the break, or one stroke on a table state from a JSON file."""

from __future__ import annotations

import argparse
import json
import math

from physics import DEFAULT_PARAMS, ShotResult, Table, TableState, break_stroke, rack, simulate
from services.io import balls_from_file, load_json, stroke_from_file, table_from_file


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate the break or a given stroke")
    p.add_argument("state", nargs="?", help="JSON state file (default: a random rack and the break)")
    p.add_argument("--table", default="8ft", help="table preset when no state file is given")
    p.add_argument("--seed", type=int, default=1, help="rack seed when no state file is given")
    p.add_argument("--angle", type=float, help="stroke angle, degrees (overrides the file's stroke)")
    p.add_argument("--impulse", type=float, help="stroke impulse, N·s")
    p.add_argument("--side", type=float, default=0.0, help="side offset, units of R")
    p.add_argument("--top", type=float, default=0.0, help="top offset, units of R")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.state:
        data = load_json(args.state)
        table, state = table_from_file(data), balls_from_file(data)
        stroke_data = dict(data.get("stroke", {}))
    else:
        table = Table.preset(args.table)
        state = rack(table, seed=args.seed)
        stroke_data = {}
    if args.angle is not None:
        stroke_data["angle_deg"] = args.angle
        stroke_data.pop("angle", None)
    if args.impulse is not None:
        stroke_data["impulse"] = args.impulse
    if stroke_data:
        stroke_data.setdefault("side", args.side)
        stroke_data.setdefault("top", args.top)
        stroke = stroke_from_file(stroke_data)
    else:
        stroke = break_stroke(table, state)
    result = simulate(table, state, stroke, record=True)
    if args.json:
        print(json.dumps(result_to_dict(table, state, stroke, result), indent=2))
    else:
        print(describe(result, stroke))
    return 0


def result_to_dict(table: Table, state: TableState, stroke, result: ShotResult) -> dict:
    return {
        "table": table.to_dict(),
        "stroke": {"angle": stroke.angle, "impulse": stroke.impulse, "side": stroke.side, "top": stroke.top},
        "start": {str(b): list(xy) for b, xy in state.to_dict().items()},
        "pocketed": [{"ball": b, "pocket": p} for b, p in result.pocketed],
        "first_contact": result.first_contact,
        "cushion_before_contact": list(result.cushion_hits.before),
        "cushion_after_contact": list(result.cushion_hits.after),
        "final": {str(b): list(xy) for b, xy in result.final.to_dict().items()},
        "n_events": result.n_events,
        "capped": result.capped,
        "duration_s": result.duration,
        "events": [
            {"t": e.time, "kind": e.kind, "balls": list(e.balls), "other": e.other} for e in result.events
        ],
    }


def describe(result: ShotResult, stroke) -> str:
    lines = [
        (f"stroke: angle {math.degrees(stroke.angle):.2f} deg, impulse {stroke.impulse:.3f} N·s "
         f"(cue ball {stroke.impulse / DEFAULT_PARAMS.mass:.2f} m/s), side {stroke.side:+.2f} R, top {stroke.top:+.2f} R"),
        f"{result.n_events} events over {result.duration:.2f} s" + (" (event cap hit)" if result.capped else ""),
        f"first contact: {'none' if result.first_contact is None else f'ball {result.first_contact}'}",
        "pocketed: " + (", ".join(f"ball {b} in pocket {p}" for b, p in result.pocketed) or "nothing"),
        "cushions after contact: " + (", ".join(map(str, result.cushion_hits.after)) or "none"),
    ]
    return "\n".join(lines)

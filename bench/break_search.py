"""The searched breaks (``planner.game.breaks``) of the standard players, written to the
file the planner ships (``planner/game/breaks.json``), each with its rates on fresh racks.

    python bench/break_search.py [--tables 7ft 8ft 9ft] [--threads 2] [--out planner/game/breaks.json]

Players: the robot (``ROBOT_DEFAULT``) with its reach (``DEFAULT_PROFILE``) and without
(``without-constraints``, and the Greedy / RandomLegal baselines), and the human
(``HUMAN_DEFAULT``: the model human and the human-like opponent).  Each search values the
table the break leaves (``planner.search.breaks.break_leave``) within bounds on legality
and scratches, and keeps the file's entry where that scores better on the final choice's
racks.  Prints the file's JSON; an entry already in the file for the same key is searched
again only with ``--again``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from physics import DEFAULT_PARAMS, Table
from planner.game.breaks import SHIPPED, BreakShot, break_key, physics_digest, search_break, shipped
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.robot.reach import DEFAULT_PROFILE
from planner.search.breaks import break_leave

PLAYERS = {"robot": (ROBOT_DEFAULT, DEFAULT_PROFILE), "robot-anywhere": (ROBOT_DEFAULT, None),
           "human": (HUMAN_DEFAULT, None)}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tables", nargs="+", default=["7ft", "8ft", "9ft"])
    ap.add_argument("--players", nargs="+", default=list(PLAYERS), choices=list(PLAYERS))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--again", action="store_true", help="search entries the file already holds")
    ap.add_argument("--out", type=Path, default=SHIPPED)
    args = ap.parse_args(argv)
    out = args.out if args.out.is_absolute() else Path.cwd() / args.out
    data = json.loads(out.read_text()) if out.exists() else {"breaks": {}, "players": {}}
    have = shipped() if out == SHIPPED else {}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    for name in args.tables:
        table = Table.preset(name)
        for player in args.players:
            skill, profile = PLAYERS[player]
            key = break_key(table, skill, profile)
            if key in have and not args.again:
                continue
            began = time.perf_counter()
            leave = break_leave(table, skill, profile, DEFAULT_PARAMS, threads=args.threads)
            held = (BreakShot.from_dict(data["breaks"][key]),) if key in data["breaks"] else ()
            shot = search_break(table, skill, profile, DEFAULT_PARAMS, seed=args.seed, threads=args.threads,
                                leave=leave, incumbents=held)
            data["breaks"][key] = shot.to_dict()
            data["players"][key] = {"table": name, "player": player, "seed": args.seed, "commit": commit,
                                    "objective": "leave within legality and scratch bounds; incumbent kept if better",
                                    "physics": physics_digest(DEFAULT_PARAMS),
                                    "seconds": round(time.perf_counter() - began, 1),
                                    "machine": f"{platform.machine()} {os.cpu_count()} cores"}
            out.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
            print(json.dumps({"table": name, "player": player, **shot.to_dict()}), flush=True)


if __name__ == "__main__":
    main()

"""How often the robot's safeties foul, measured per decision (issue 26): the tables where
the robot chose a safety in games against ``HumanLike``, each planned again and its chosen
stroke played ``--plays`` times with the robot's noise from where it is struck (after the
planner's placement and repositioning).  A game plays each stroke once; this plays it 80
times, so one run of a few hundred tables measures a foul rate the games need thousands
of games for, and two planners compare on the same tables.

    python bench/safety_fouls.py --games 80 --save docs/results/safety-tables.json   # collect, then measure
    python bench/safety_fouls.py --tables docs/results/safety-tables.json             # measure saved tables

Game i of the collection is rack ``--seed + i // 2`` with breaker ``i % 2`` (player 0 the
robot, ``control``, depth 1, ``--mode``); each table keeps the decision seed the game gave
it, so a plan of a saved table is the plan the game made (for the planner that played).
Prints JSON: the foul rate of the chosen safeties (mean over tables of the share of noisy
plays that fouled), the same over every chosen stroke, fouls by kind, the share of tables
where the cue ball was moved, CPU per plan.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np

from bench.report import emit
from bench.strength import config_override
from physics import Table, TableState
from planner.agents import Action, HumanLike, RobotPlanner
from planner.game.rules import Foul, judge_batch
from planner.game.runner import play_game, reach
from planner.game.skill import noisy_strokes
from planner.game.state import GameState, Group, place_cue_ball
from planner.human.model import HumanModel
from planner.search import PlanConfig, plan
from workers import LocalBackend


class _Collector(RobotPlanner):
    """The robot, keeping (game, decision seed) of every safety it chooses."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.kept: list[tuple[GameState, int]] = []

    def act(self, game: GameState, seed: int) -> Action:
        action = super().act(game, seed)
        if action.stroke is not None and action.ball is None and not game.is_break:
            self.kept.append((game, seed))
        return action


def collect(games: int, seed: int, cfg: PlanConfig, backend) -> list[tuple[GameState, int]]:
    out = []
    for i in range(games):
        robot = _Collector(cfg, backend, name="robot-control")
        play_game((robot, HumanLike(HumanModel(), backend)), seed + i // 2, Table.preset("8ft"), breaker=i % 2)
        out += robot.kept
    return out


def table_to_json(game: GameState, seed: int) -> dict:
    pos = game.balls.positions
    return {"balls": {str(b): [float(pos[b, 0]), float(pos[b, 1])] for b in range(16) if not np.isnan(pos[b, 0])},
            "groups": [int(g) for g in game.groups], "to_move": game.to_move, "ball_in_hand": game.ball_in_hand,
            "strokes": game.strokes, "table": "8ft", "seed": seed}


def table_from_json(row: dict) -> tuple[GameState, int]:
    balls = TableState.from_positions({int(b): tuple(xy) for b, xy in row["balls"].items()})
    game = GameState(balls=balls, groups=tuple(Group(g) for g in row["groups"]), to_move=int(row["to_move"]),
                     ball_in_hand=bool(row["ball_in_hand"]), strokes=int(row["strokes"]), is_break=False, winner=None,
                     draw=False, table=Table.preset(row["table"]))
    return game, int(row["seed"])


def measure(tables: list[tuple[GameState, int]], cfg: PlanConfig, backend, plays: int) -> dict:
    rows = []
    began = time.process_time()
    for game, seed in tables:
        result = plan(game, replace(cfg, seed=seed), backend)
        if result.foul:
            rows.append({"kind": "none", "foul": 1.0, "kinds": {"unreachable": plays}, "moved": False})
            continue
        best = result.best
        action = Action(best.stroke, best.placement, best.ball, best.pocket, result, result.repositioned)
        at = place_cue_ball(game, best.placement) if game.ball_in_hand and best.placement is not None else game
        at, reachable, _ = reach(at, action, cfg.kinematic_mode, cfg.profile, cfg.params)
        if not reachable:
            rows.append({"kind": best.kind, "foul": 1.0, "kinds": {"unreachable": plays}, "moved": False})
            continue
        normals = np.random.default_rng(seed).standard_normal((plays, 4))
        executed = noisy_strokes(np.repeat(best.stroke.as_array()[None], plays, 0), cfg.robot, normals)
        batch = backend.run(at.table, cfg.params, at.balls.positions[None], np.zeros(plays, np.int64), executed)
        fouls = judge_batch(at, batch).foul
        rows.append({"kind": best.kind, "foul": float(np.mean(fouls != Foul.NONE)),
                     "kinds": dict(Counter(Foul(int(f)).name.lower() for f in fouls if f != Foul.NONE)),
                     "moved": result.repositioned is not None})
    cpu = time.process_time() - began
    safeties = [r for r in rows if r["kind"] == "safety"]
    kinds = Counter()
    for r in safeties:
        kinds.update(r["kinds"])
    n = max(len(safeties), 1)
    return {
        "tables": len(rows), "safeties_chosen": len(safeties),
        "safety_foul_rate": round(float(np.mean([r["foul"] for r in safeties])) if safeties else 0.0, 4),
        "safety_foul_se": round(float(np.std([r["foul"] for r in safeties]) / np.sqrt(n)), 4),
        "safety_fouls_by_kind": {k: round(v / (n * plays), 4) for k, v in sorted(kinds.items())},
        "stroke_foul_rate": round(float(np.mean([r["foul"] for r in rows])), 4),
        "moved_share": round(float(np.mean([r["moved"] for r in rows])), 4),
        "cpu_ms_per_plan": round(1e3 * cpu / max(len(rows), 1), 1),
        "per_table": [round(r["foul"], 4) for r in rows],
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=80, help="games played to collect tables (without --tables)")
    ap.add_argument("--seed", type=int, default=27_000)
    ap.add_argument("--mode", default="with-repositioning")
    ap.add_argument("--plays", type=int, default=80)
    ap.add_argument("--tables", type=Path, default=None, help="measure these saved tables instead of collecting")
    ap.add_argument("--save", type=Path, default=None, help="write the collected tables here (JSON)")
    ap.add_argument("--robot", nargs="+", default=[], metavar="KEY=VALUE",
                    help="PlanConfig fields of the robot measured (JSON values), as bench/strength.py's")
    args = ap.parse_args(argv)
    backend = LocalBackend(threads=1)
    cfg = replace(PlanConfig(depth=1, kinematic_mode=args.mode), **dict(config_override(item) for item in args.robot))
    if args.tables is not None:
        data = json.loads(args.tables.read_text())
        if data.get("mode") != args.mode:
            raise SystemExit(f"--tables {args.tables}: collected in mode {data.get('mode')!r}, not {args.mode!r}")
        tables = [table_from_json(row) for row in data["tables"]]
    else:
        tables = collect(args.games, args.seed, cfg, backend)
        if args.save is not None:
            args.save.write_text(json.dumps({"mode": args.mode, "games": args.games, "seed": args.seed,
                                             "tables": [table_to_json(g, s) for g, s in tables]}) + "\n")
    emit(measure(tables, cfg, backend, args.plays), args, indent=1, config=cfg)


if __name__ == "__main__":
    main()

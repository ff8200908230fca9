"""``robopool play``: games between the planner and an opponent, with a summary."""

from __future__ import annotations

import argparse
import json
import sys
import time

from physics import Table
from planner.agents import Greedy, ModelHuman, RandomLegal, RobotPlanner, persona
from planner.drawing.games import write_record
from planner.experiments.stats import wilson
from planner.game.runner import play_game
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS
from services.commands.plan import (
    add_backend_arguments,
    add_plan_arguments,
    backend_from,
    config_from,
    human_model_arg,
)

OPPONENTS = ("model-human", "greedy", "random", *PERSONAS)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="play games: the robot planner against an opponent")
    p.add_argument("--opponent", default="model-human", choices=OPPONENTS,
                   help="model-human, greedy, random, or a persona: human-like (the studies' opponent), rail-shy, "
                        "short-reach, cut-weak, never-safe (planner/human/personas.py)")
    p.add_argument("--games", type=int, default=10, help="games; half with each player breaking")
    p.add_argument("--seed", type=int, default=1, help="first rack seed (game i uses seed + i)")
    p.add_argument("--table", default="8ft")
    p.add_argument("--gamma-h", type=float, default=None, help="the model human's γh")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.add_argument("--record", metavar="FILE",
                   help="write every game, stroke by stroke, to this JSON file (read by `robopool plot game`; "
                        "shape: planner/drawing/games.py)")
    add_plan_arguments(p)
    add_backend_arguments(p)
    p.set_defaults(func=run)


def _opponent(name: str, backend, gamma: float | None):
    model = HumanModel() if gamma is None else HumanModel(gamma=gamma)
    if name == "model-human":
        return ModelHuman(model, backend)
    if name in PERSONAS:
        return persona(name, backend, truth=model)
    return Greedy() if name == "greedy" else RandomLegal()


def run(args: argparse.Namespace) -> int:
    if args.games < 1:
        raise ValueError("--games must be at least 1")
    table = Table.preset(args.table)
    human = human_model_arg(args)  # read once: every game plans with the same model
    backend = backend_from(args)
    wins = [0, 0]
    draws = strokes = 0
    success = [[0, 0], [0, 0]]
    started = time.perf_counter()
    records = []
    try:
        for i in range(args.games):
            seed = args.seed + i
            robot = RobotPlanner(config_from(args, seed, human), backend)
            agents = (robot, _opponent(args.opponent, backend, args.gamma_h))
            rec = play_game(agents, seed, table, breaker=i % 2)
            if args.record:
                records.append(rec)
            if rec.winner is not None:
                wins[rec.winner] += 1
            draws += rec.draw
            strokes += len(rec.strokes)
            for p in (0, 1):
                k, n = rec.successful_share(p)
                success[p][0] += k
                success[p][1] += n
            if not args.json:
                print(f"\rgame {i + 1}/{args.games}: robot {wins[0]} – {args.opponent} {wins[1]}, draws {draws}",
                      end="", file=sys.stderr, flush=True)
    finally:
        backend.close()
    if not args.json:
        print(file=sys.stderr)
    if args.record:
        print(f"wrote {write_record(args.record, records)}", file=sys.stderr)
    summary = {
        "games": args.games, "robot_wins": wins[0], "opponent_wins": wins[1], "draws": draws,
        "robot_win_rate_ci95": wilson(wins[0], args.games),
        "strokes_per_game": strokes / args.games,
        "robot_successful_share": success[0][0] / max(1, success[0][1]),
        "opponent_successful_share": success[1][0] / max(1, success[1][1]),
        "seconds": time.perf_counter() - started, "opponent": args.opponent, "depth": args.depth,
        "opponent_mode": args.opponent_mode, "kinematic_mode": args.kinematic_mode,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        lo, hi = summary["robot_win_rate_ci95"]
        print(f"robot {wins[0]} / opponent {wins[1]} / draws {draws} of {args.games} games "
              f"(robot win rate 95% CI [{lo:.2f}, {hi:.2f}]); {summary['strokes_per_game']:.1f} strokes per game; "
              f"successful strokes robot {summary['robot_successful_share']:.2f}, "
              f"opponent {summary['opponent_successful_share']:.2f}; {summary['seconds']:.1f} s")
    return 0

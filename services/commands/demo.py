"""``robopool demo``: a game between the planner (the robot's reach) and the simulated
human, printed stroke by stroke, with one picture per stroke and the game's record."""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from physics import DEFAULT_PARAMS, Table
from planner.agents import ModelHuman, RobotPlanner
from planner.drawing.games import replay_turn, turn_start, write_record
from planner.drawing.pictures import shot_figure, text_below, write
from planner.drawing.table import draw_balls, table_figure
from planner.game.agent import Action, Watched
from planner.game.runner import play_game
from planner.game.state import RulesConfig
from planner.human.model import HumanModel
from planner.robot.reach import KinematicMode
from planner.search import PlanConfig
from planner.simulation import LocalBackend


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="play a game, planner against the simulated human, with pictures")
    p.add_argument("--seed", type=int, default=1, help="rack and game seed")
    p.add_argument("--depth", type=int, default=1, help="the planner's depth")
    p.add_argument("--table", default="8ft", help="table preset")
    p.add_argument("--max-strokes", type=int, default=60,
                   help="the game is a draw once this many strokes are played (the rules' stroke cap)")
    p.add_argument("--out", help="folder for the pictures and record.json (default: a new temporary folder)")
    p.add_argument("--no-pictures", action="store_true", help="print only")
    p.set_defaults(func=run)


def plan_text(turn: dict, action: Action) -> str:
    """Who plays and the planned shot: ball, pocket, Ps and Q (robot), intensity."""
    who = f"#{turn['number']:<2} {turn['agent']:<11} (player {turn['player']})"
    if turn["planned"] is None:
        return f"{who}: no reachable stroke"
    angle, impulse = turn["planned"][0], turn["planned"][1]
    target = ("break" if turn["number"] == 0 else
              f"ball {turn['ball']:>2} → pocket {turn['pocket']}" if turn["ball"] is not None else "safety")
    scores = ""
    if action.plan is not None and action.plan.best.kind != "break":
        best = action.plan.best
        scores = f"  Ps {best.ps:.2f}  Q {best.q:+.2f}"
    placed = "" if turn["placement"] is None else f"  cue ball placed at ({turn['placement'][0]:.2f}, " \
                                                   f"{turn['placement'][1]:.2f}) m"
    return (f"{who}: {target:<18}{scores}  angle {math.degrees(angle):7.2f}°  impulse {impulse:.3f} N·s "
            f"({impulse / DEFAULT_PARAMS.mass:.2f} m/s){placed}")


def outcome_text(turn: dict, result) -> str:
    """What happened: pots, events and duration, the rules' verdict."""
    if result is None:
        return f"     → {turn['describe']}"
    pots = ", ".join(f"{b}→{p}" for b, p in result.pocketed) or "nothing"
    return (f"     → pocketed {pots}; {result.n_events} events over {result.duration:.2f} s; "
            f"{turn['describe'].split(': ', 1)[1]}")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    table = Table.preset(args.table)
    backend = LocalBackend()
    config = PlanConfig(depth=args.depth, kinematic_mode=KinematicMode.WITHOUT_REPOSITIONING, seed=args.seed)
    actions: dict[int, list[Action]] = {0: [], 1: []}  # each player's decisions in order (the record keeps no plans)
    robot = Watched(RobotPlanner(config, backend), after=lambda _, action: actions[0].append(action))
    human = Watched(ModelHuman(HumanModel(), backend), after=lambda _, action: actions[1].append(action))
    print(f"robopool demo: the planner (depth {args.depth}, the robot's reach: "
          f"{KinematicMode.WITHOUT_REPOSITIONING.value}) against the simulated human, rack seed {args.seed}")
    record = play_game((robot, human), args.seed, table, rules=RulesConfig(stroke_cap=args.max_strokes))
    played = time.perf_counter() - started
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="robopool-demo-"))
    out.mkdir(parents=True, exist_ok=True)
    taken = {player: iter(decisions) for player, decisions in actions.items()}
    for turn in record.to_dict()["strokes"]:
        action = next(taken[turn["player"]])
        result = replay_turn(table, turn)
        head, tail = plan_text(turn, action), outcome_text(turn, result)
        print(head)
        print(tail)
        if not args.no_pictures:
            _picture(table, turn, action, result, (head.strip(), tail.strip()), out / f"stroke-{turn['number']:02d}.png")
    write_record(out / "record.json", [record])
    end = ("a draw (stroke cap)" if record.draw else
           f"player {record.winner} ({record.agents[record.winner]}) wins")
    print(f"\n{end} after {len(record.strokes)} strokes; game {played:.1f} s, all {time.perf_counter() - started:.1f} s")
    print(f"pictures and record.json in {out}  (`robopool plot game {out / 'record.json'} --out game.png`)")
    return 0


def _picture(table: Table, turn: dict, action: Action, result, lines: tuple[str, str], path: Path) -> None:
    start = turn_start(turn)
    if result is None:
        fig, ax = table_figure(table, 900, text_rows=2)
        draw_balls(ax, start)
        text_below(fig, lines)
    else:
        fig, ax = shot_figure(table, start, result, action.stroke, turn["ball"], turn["pocket"], turn["placement"], lines)
    write(fig, path)

"""Control of the table, measured (issue 26): the planner's action sets against each other
and against the human-like opponent, per kinematic mode, in whole games.

    python bench/strength.py [--games 1200] [--modes with-repositioning ...] [--depth 1]
                             [--arms control-vs-human-like paper-vs-human-like control-vs-paper]
                             [--robot KEY=VALUE ...] [--out docs/results/strength.json] [--jobs 1]
                             [--stop-after N] [--report]

Arms (player 0 is always the robot under test, with the mode's reach; game i is rack
``seed + i // 2`` with breaker ``i % 2``, the same racks in every arm):
  control-vs-human-like  ``actions="control"`` (searched break, legal safeties, spin) vs ``HumanLike``
  paper-vs-human-like    ``actions="paper"`` (the planner as it was) vs ``HumanLike``
  control-vs-paper       the two planners head to head (both with the mode's reach)
``--robot halving_keep=18 node_budget=198`` sets those ``PlanConfig`` fields (JSON values) of
the robot under test (player 0) — a variant measured on the same racks as the arms without it.
Every finished game is a line of the checkpoint beside ``--out`` (``<out stem>-run/``), so
a run stopped anywhere resumes; ``--out`` gets the summary: per arm the robot's win rate
(Wilson 95 % interval), fouls per stroke by kind, safeties played and their foul rate, its
break's legality and scratch rate, the successful-stroke share; per mode the paired
comparison of the two arms against ``HumanLike`` (McNemar) and the head-to-head's binomial
test against 1/2.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from physics import Table
from planner.agents import HumanLike, RobotPlanner
from planner.experiments.runner import Task, code_stamp, read_checkpoint, run_tasks
from planner.experiments.stats import binomial_half, paired_test, proportion
from planner.game.rules import Foul
from planner.game.runner import play_game
from planner.human.model import HumanModel
from planner.search import PlanConfig
from workers import LocalBackend

ARMS = ("control-vs-human-like", "paper-vs-human-like", "control-vs-paper")
MODES = ("with-repositioning", "without-repositioning", "without-constraints")


@dataclass(frozen=True)
class StrengthGame:
    """One game of an arm: ``arm``, the robot's ``mode`` and ``depth``, rack ``seed``,
    ``breaker``."""

    arm: str
    mode: str
    depth: int
    seed: int
    breaker: int
    table: str = "8ft"
    robot: tuple[tuple[str, object], ...] = ()  # PlanConfig fields of player 0 (``--robot``)

    def agents(self, backend) -> tuple:
        base = PlanConfig(depth=self.depth, kinematic_mode=self.mode)
        mine, other = self.arm.split("-vs-")
        robot = RobotPlanner(replace(base, actions=mine, **dict(self.robot)), backend, name=f"robot-{mine}")
        if other == "human-like":
            return robot, HumanLike(HumanModel(), backend)
        return robot, RobotPlanner(replace(base, actions=other), backend, name=f"robot-{other}")

    def run(self, backend) -> dict:
        began = time.perf_counter()
        rec = play_game(self.agents(backend), self.seed, Table.preset(self.table), breaker=self.breaker)
        fouls, safety_fouls = Counter(), Counter()
        safeties = strokes = successful = 0
        for s in rec.strokes:
            if s.player != 0 or s.number == 0:
                continue
            strokes += 1
            successful += s.successful
            foul = s.verdict.foul
            if foul != Foul.NONE:
                fouls[foul.name.lower()] += 1
            if s.planned is not None and s.ball is None:
                safeties += 1
                if foul != Foul.NONE:
                    safety_fouls[foul.name.lower()] += 1
        opening = rec.strokes[0]
        return {"winner": rec.winner, "draw": rec.draw, "strokes": strokes, "successful": successful,
                "fouls": dict(fouls), "safeties": safeties, "safety_fouls": dict(safety_fouls),
                "break": {"by_robot": opening.player == 0, "foul": opening.verdict.foul.name.lower(),
                          "scratch": opening.verdict.cue_pocketed},
                "seconds": round(time.perf_counter() - began, 2)}


def tasks(arms, modes, games: int, depth: int, seed: int, robot: tuple = ()) -> list[Task]:
    out = []
    for i in range(games):
        for mode in modes:
            for arm in arms:
                game = StrengthGame(arm, mode, depth, seed + i // 2, i % 2, robot=robot)
                out.append(Task(f"{arm}/{mode}/{i}", f"{arm}/{mode}", i, game))
    return out


def summarise(rows: dict[str, dict], arms, modes) -> dict:
    out: dict = {"arms": {}, "comparisons": {}}
    by_group: dict[str, list[dict]] = {}
    for row in rows.values():
        by_group.setdefault(row["group"], []).append(row)
    for group, rs in sorted(by_group.items()):
        rs.sort(key=lambda r: r["index"])
        n = len(rs)
        strokes = sum(r["strokes"] for r in rs)
        fouls = Counter()
        safety_fouls = Counter()
        for r in rs:
            fouls.update(r["fouls"])
            safety_fouls.update(r["safety_fouls"])
        safeties = sum(r["safeties"] for r in rs)
        breaks = [r["break"] for r in rs if r["break"]["by_robot"]]
        out["arms"][group] = {
            "games": n, "wins": proportion(sum(r["winner"] == 0 for r in rs), n),
            "draws": sum(r["draw"] for r in rs),
            "strokes": strokes, "fouls_per_stroke": round(sum(fouls.values()) / max(strokes, 1), 4),
            "fouls_by_kind": {k: round(v / max(strokes, 1), 4) for k, v in sorted(fouls.items())},
            "safeties": safeties, "safety_foul_rate": round(sum(safety_fouls.values()) / max(safeties, 1), 4),
            "safety_fouls_by_kind": dict(sorted(safety_fouls.items())),
            "successful_share": round(sum(r["successful"] for r in rs) / max(strokes, 1), 4),
            "breaks": len(breaks), "break_legal": round(sum(b["foul"] == "none" for b in breaks) / max(len(breaks), 1), 4),
            "break_scratch": round(sum(b["scratch"] for b in breaks) / max(len(breaks), 1), 4),
        }
    for mode in modes:
        a, b = by_group.get(f"control-vs-human-like/{mode}", []), by_group.get(f"paper-vs-human-like/{mode}", [])
        common = sorted({r["index"] for r in a} & {r["index"] for r in b})
        if common:
            wa = {r["index"]: int(r["winner"] == 0) for r in a}
            wb = {r["index"]: int(r["winner"] == 0) for r in b}
            out["comparisons"][f"{mode}: control vs paper against human-like"] = {
                "games": len(common), **paired_test([wa[i] for i in common], [wb[i] for i in common])}
        h = by_group.get(f"control-vs-paper/{mode}", [])
        if h:
            k = sum(r["winner"] == 0 for r in h)
            decided = sum(r["winner"] is not None for r in h)
            out["comparisons"][f"{mode}: control head to head with paper"] = {
                "games": len(h), "control_wins": k, "decided": decided, "p_vs_half": binomial_half(k, decided)}
    return out


def against(rows: dict[str, dict], other: dict[str, dict]) -> dict:
    """Per arm, this run's games paired with another run's of the same key (same rack and
    breaker): wins of each, McNemar; and the safeties' foul rates side by side."""
    out = {}
    for group in sorted({r["group"] for r in rows.values()}):
        keys = sorted((k for k, r in rows.items() if r["group"] == group and k in other and "error" not in other[k]),
                      key=lambda k: rows[k]["index"])
        if not keys:
            continue
        mine = [int(rows[k]["winner"] == 0) for k in keys]
        theirs = [int(other[k]["winner"] == 0) for k in keys]

        def safety_fouls(rs):
            return round(sum(sum(r["safety_fouls"].values()) for r in rs) / max(sum(r["safeties"] for r in rs), 1), 4)

        out[group] = {"games": len(keys), "wins": sum(mine), "wins_against": sum(theirs),
                      "diff": round((sum(mine) - sum(theirs)) / len(keys), 4), **paired_test(mine, theirs),
                      "safety_foul_rate": safety_fouls([rows[k] for k in keys]),
                      "safety_foul_rate_against": safety_fouls([other[k] for k in keys])}
    return out


def config_override(item: str) -> tuple[str, object]:
    """``KEY=VALUE`` → (key, value): the value as JSON (lists become tuples), else the text."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise SystemExit(f"--robot: {item!r} is not KEY=VALUE")
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        value = text
    return key, tuple(value) if isinstance(value, list) else value


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=1200)
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    ap.add_argument("--arms", nargs="+", default=list(ARMS), choices=ARMS)
    ap.add_argument("--depth", type=int, default=1)
    ap.add_argument("--seed", type=int, default=26_000)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--stop-after", type=int, default=None)
    ap.add_argument("--robot", nargs="+", default=[], metavar="KEY=VALUE",
                    help="PlanConfig fields of the robot under test, JSON values (halving_keep=18)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs/results/strength.json")
    ap.add_argument("--checkpoint", type=Path, default=None, help="default: <out stem>-run/checkpoint.jsonl")
    ap.add_argument("--against", type=Path, default=None, metavar="CHECKPOINT",
                    help="another run's checkpoint (same racks): each arm's games paired with its (McNemar)")
    ap.add_argument("--report", action="store_true",
                    help="summarise the checkpoint's finished games (of any code stamp) without playing")
    args = ap.parse_args(argv)
    out = args.out if args.out.is_absolute() else Path.cwd() / args.out
    checkpoint = args.checkpoint or out.parent / f"{out.stem}-run" / "checkpoint.jsonl"
    checkpoint = checkpoint if checkpoint.is_absolute() else Path.cwd() / checkpoint
    robot = tuple(config_override(item) for item in args.robot)
    replace(PlanConfig(), **dict(robot))  # a bad field or value fails here, before any game
    wanted = tasks(args.arms, args.modes, args.games, args.depth, args.seed, robot)
    if args.report:
        keys = {t.key for t in wanted}
        rows = {k: r for k, r in read_checkpoint(checkpoint).items() if k in keys and "error" not in r}
        complete, errors = len(rows) == len(keys), {}
    else:
        report = run_tasks(wanted, checkpoint, LocalBackend, jobs=args.jobs, label="strength",
                           stop_after=args.stop_after, code=code_stamp(ROOT))
        rows, complete, errors = report.rows, report.complete, report.errors
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    summary = {"command": "python bench/strength.py " + " ".join(argv if argv is not None else sys.argv[1:]),
               "commit": commit, "code_stamps": sorted({r.get("code") for r in rows.values()}),
               "complete": complete, "depth": args.depth, "robot": dict(robot),
               "checkpoint": str(checkpoint.relative_to(ROOT) if checkpoint.is_relative_to(ROOT) else checkpoint),
               "errors": errors,
               **summarise(rows, args.arms, args.modes)}
    if args.against is not None:
        summary["against"] = {"checkpoint": str(args.against), **against(rows, read_checkpoint(args.against))}
    out.write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()

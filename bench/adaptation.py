"""Online adaptation gain (issue 7): win rates of a robot that adapts its human model
during play against one that keeps the default, facing a simulated human whose γh differs
from the default 0.55.

Arms (same racks, breakers and noise streams in every arm — game i of one arm pairs with
game i of another): ``default`` plans with HumanModel() (γh 0.55, the paper's player one
fp); ``adapt-gamma`` updates a posterior over γh after each observed human decision;
``adapt-gamma-fp`` also refits fp after each human stroke; ``oracle-gamma`` plans with the
human's true γh from the start (what adapting γh can at best reach).  A session is
``--games-per-session`` games against the same human; the adaptive model starts from the
default at each session.  The robot plans at depth 2 in the predictive opponent mode (the
human's predicted choice is where γh enters the tree) with a reduced tree.

Prints JSON (win rates with Wilson 95 % intervals, McNemar's exact test of each arm
against ``default`` on the paired games).  Resumable: rows go to a checkpoint file.
``--opponent human-like`` plays the human-like opponent (SPEC §10: its pots carry the
noise that matches its fp) instead of the model human, with the same γh.
Usage: python bench/adaptation.py [--gamma 0.0] [--sessions 15] [--games-per-session 10]
       [--jobs 2] [--opponent model-human] [--out bench/out/adaptation-g0.jsonl]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from planner.experiments.adaptation import play_session
from planner.experiments.runner import Task, run_tasks
from planner.experiments.stats import paired_test, proportion
from planner.human.model import HumanModel
from planner.search import PlanConfig
from workers import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit

ARMS = {"default": "none", "adapt-gamma": "gamma", "adapt-gamma-fp": "gamma+fp", "oracle-gamma": "none"}


def robot_config() -> PlanConfig:
    return PlanConfig(depth=2, opponent_mode="predictive", kinematic_mode="without-constraints", samples=5,
                      candidates=4, intensities=(1.0,), safeties=1, placements=2, root_simulated_aad=False)


@dataclass(frozen=True)
class Session:
    arm: str
    gamma: float
    seeds: tuple[tuple[int, int], ...]
    opponent: str = "model-human"

    def run(self, backend) -> dict:
        prior = HumanModel(gamma=self.gamma) if self.arm == "oracle-gamma" else HumanModel()
        return play_session(robot_config(), HumanModel(gamma=self.gamma), backend, list(self.seeds),
                            adapt=ARMS[self.arm], prior=prior, opponent=self.opponent)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gamma", type=float, default=0.0, help="the simulated human's γh")
    ap.add_argument("--sessions", type=int, default=15)
    ap.add_argument("--games-per-session", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1, help="first rack seed")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--arms", default=",".join(ARMS))
    ap.add_argument("--opponent", choices=("model-human", "human-like"), default="model-human")
    ap.add_argument("--out", default=None, help="checkpoint (JSON lines)")
    args = ap.parse_args()
    arms = args.arms.split(",")
    unknown = [a for a in arms if a not in ARMS]
    if unknown:
        raise SystemExit(f"unknown arms {unknown}; choose from {list(ARMS)}")
    g = args.games_per_session
    tasks = []
    for s in range(args.sessions):
        seeds = tuple((args.seed + s * g + k, k % 2) for k in range(g))
        for arm in arms:
            tasks.append(Task(f"{arm}/{s}", arm, s, Session(arm, args.gamma, seeds, args.opponent)))
    suffix = "" if args.opponent == "model-human" else f"-{args.opponent}"
    out = Path(args.out or f"bench/out/adaptation-g{args.gamma:g}{suffix}.jsonl")
    report = run_tasks(tasks, out, LocalBackend, jobs=args.jobs, label="adaptation")
    by_arm: dict[str, list[dict]] = {a: [] for a in arms}
    for key in sorted(report.rows, key=lambda k: (k.split("/")[0], int(k.split("/")[1]))):
        row = report.rows[key]
        by_arm[row["group"]] += row["games"]
    wins = {a: [int(r["winner"] == 0) for r in rows] for a, rows in by_arm.items()}
    summary = {}
    for arm, rows in by_arm.items():
        entry = {"wins": proportion(sum(wins[arm]), len(rows)), "draws": sum(r["draw"] for r in rows)}
        if arm != "default" and "default" in wins and len(wins[arm]) == len(wins["default"]):
            entry["vs_default"] = paired_test(wins[arm], wins["default"])
        if rows and "gamma" in rows[0]:
            entry["final_gamma_median"] = statistics.median(r["gamma"] for r in rows[g - 1::g])
            entry["gamma_after_game"] = [statistics.median(r["gamma"] for r in rows[k::g]) for k in range(g)]
            entry["final_fp_median"] = {
                k: statistics.median(r["fp"][k] for r in rows[g - 1::g]) for k in ("slope", "intercept")}
        summary[arm] = entry
    emit({
        "human_gamma": args.gamma, "opponent": args.opponent, "sessions": args.sessions, "games_per_session": g,
        "arms": summary, "complete": report.complete, "run_seconds": report.seconds,
        "machine": {"python": platform.python_version(), "cores": 2},
    }, args, robot=robot_config())


if __name__ == "__main__":
    main()

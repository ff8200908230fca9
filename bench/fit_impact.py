"""Do two human models plan differently?  States before player 0's decisions (every third
stroke) of greedy self-play, games 0 … ``--games`` − 1, planned at ``--depth`` with each
model as the planner's human (predictive, without constraints, seed = the state's index);
prints how often the chosen (kind, ball, pocket) agrees, how often the whole stroke does,
and the median |ΔQ| of the chosen strokes (``bench.report``).  Default models: the studies' fit and its refit with the lapse
rate (docs/results/human-like/fit/, fit-lapse/).

``--fig7h KIN`` compares instead the two arms of the fig7h study's kinematic run KIN with
the model of ``--a`` (and the baseline σθ of its model.json): the fitted human model
(minimax) against no human model (rational), each with the study's own configuration and
tree size — how often understanding the human changes the robot's stroke at all.

Usage: python bench/fit_impact.py [--games 12] [--depth 2] [--a PATH] [--b PATH]
       [--fig7h without-constraints]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository, not bench/ (bench/physics.py)

from bench.report import emit
from physics import Table
from planner.agents import Greedy
from planner.experiments.game_studies import GAME_STUDIES
from planner.experiments.options import StudyOptions
from planner.game.agent import Watched
from planner.game.runner import play_game
from planner.game.state import RulesConfig
from planner.human.fit import load_baseline_sigma, load_model
from planner.search import PlanConfig, plan
from workers import LocalBackend


def states_of(games: int) -> list:
    states = []

    def keep(game) -> None:
        if not game.is_break and not game.over and game.to_move == 0 and game.strokes % 3 == 1:
            states.append(game)

    for seed in range(games):
        play_game((Watched(Greedy(), before=keep), Greedy()), seed=seed, table=Table.preset("8ft"),
                  rules=RulesConfig(stroke_cap=30))
    return states


def configs(args) -> tuple[PlanConfig, PlanConfig]:
    """The two planners compared: two model files' (predictive), or fig7h's model and no-model arms."""
    if args.fig7h:
        options = StudyOptions(depth=args.depth, planner_human=load_model(ROOT / args.a),
                               rational_sigma=load_baseline_sigma(ROOT / args.a))
        arms = {arm.name: arm.robot for arm in GAME_STUDIES["fig7h"].arms(options)}
        return arms[f"{args.fig7h}/model"], arms[f"{args.fig7h}/rational"]
    cfg = PlanConfig(depth=args.depth, opponent_mode="predictive", kinematic_mode="without-constraints")
    return replace(cfg, human=load_model(ROOT / args.a)), replace(cfg, human=load_model(ROOT / args.b))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=12)
    ap.add_argument("--depth", type=int, default=2)
    ap.add_argument("--a", default="docs/results/human-like/fit/model.json")
    ap.add_argument("--b", default="docs/results/human-like/fit-lapse/model.json")
    ap.add_argument("--fig7h", metavar="KIN", choices=("without-repositioning", "with-repositioning",
                                                       "without-constraints"))
    args = ap.parse_args()
    cfg_a, cfg_b = configs(args)
    backend, same, same_stroke, dq, fouls = LocalBackend(), 0, 0, [], 0
    states = states_of(args.games)
    for i, game in enumerate(states):
        pa, pb = plan(game, replace(cfg_a, seed=i), backend), plan(game, replace(cfg_b, seed=i), backend)
        if pa.foul or pb.foul:
            fouls += 1
            continue
        same += (pa.best.kind, pa.best.ball, pa.best.pocket) == (pb.best.kind, pb.best.ball, pb.best.pocket)
        same_stroke += pa.stroke == pb.stroke
        dq.append(abs(pa.best.q - pb.best.q))
    emit({"states": len(states), "planned": len(dq), "fouls": fouls, "same_choice": same, "same_stroke": same_stroke,
          "median_abs_dq": round(float(np.median(dq)), 5), "max_abs_dq": round(float(np.max(dq)), 5)}, args)


if __name__ == "__main__":
    main()

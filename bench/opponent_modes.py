"""Do the `predictive` and `minimax` opponent modes plan differently? (docs/RESULTS.md, modes)

Mid-game positions: a rack (seed s), the break, then 1–4 strokes of ``Greedy``; positions
with the groups assigned and no ball in hand, where the (constrained) robot can reach a
stroke.  Each is planned at depth 2 in both modes (same seed, same tree: only the human
nodes' backup differs).  Prints one JSON object:

    states                  positions planned
    root_same               positions where both modes choose the same root action
    human_nodes             human nodes with a prediction in the predictive trees
    predicted_is_argmin     of those, nodes where the predicted stroke is also the one
                            worst for the robot (what minimax assumes)
    human_gap_median, _mean Q(predicted) − min Q at those nodes (≥ 0)
    root_value_gap_median, _mean
                            V(root) predictive − V(root) minimax

Run: ``python bench/opponent_modes.py [--states 20]`` (≈ 12 s per position here).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

# bench/physics.py is named like the package: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import Table, simulate
from planner.agents import Greedy
from planner.rules import GameState, apply_shot, new_game, place_cue_ball
from planner.search import PlanConfig, _Planner
from workers.local import LocalBackend


def positions(table: Table, n: int) -> list[GameState]:
    greedy = Greedy()
    out = []
    for seed in range(1, 100 * n):
        game = new_game(table, seed, breaker=seed % 2)
        for k in range(seed % 4 + 2):  # the break and 1–4 strokes
            if game.over:
                break
            action = greedy.act(game, seed * 10 + k)
            if action.placement is not None:
                game = place_cue_ball(game, action.placement)
            game, _ = apply_shot(game, simulate(game.board, game.table, action.stroke))
        if not game.over and not game.ball_in_hand and game.groups is not None:
            out.append(game)
        if len(out) == n:
            break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7, help="the planner's seed")
    args = ap.parse_args()
    backend = LocalBackend(1)
    stats = {"states": 0, "root_same": 0, "human_nodes": 0, "predicted_is_argmin": 0}
    human_gap, root_gap = [], []
    for game in positions(Table.preset("8ft"), args.states):
        roots = {}
        for mode in ("minimax", "predictive"):
            planner = _Planner(game, PlanConfig(depth=2, opponent_mode=mode, seed=args.seed), backend, None)
            root = planner.search(2)
            if root.forced is not None:  # the robot cannot reach a stroke: nothing to compare
                break
            planner._backup_tree(root)
            roots[mode] = root
        if len(roots) < 2:
            continue
        stats["states"] += 1
        stats["root_same"] += int(np.argmax(roots["minimax"].q) == np.argmax(roots["predictive"].q))
        root_gap.append(roots["predictive"].value - roots["minimax"].value)
        stack = [roots["predictive"]]
        while stack:
            node = stack.pop()
            stack.extend(child for child in node.children or () if child is not None)
            if not node.robot_turn and node.predicted is not None:
                stats["human_nodes"] += 1
                stats["predicted_is_argmin"] += int(np.argmin(node.q) == node.predicted)
                human_gap.append(float(node.q[node.predicted] - node.q.min()))
    stats.update(
        human_gap_median=round(float(np.median(human_gap)), 4), human_gap_mean=round(float(np.mean(human_gap)), 4),
        root_value_gap_median=round(float(np.median(root_gap)), 4),
        root_value_gap_mean=round(float(np.mean(root_gap)), 4),
    )
    print(json.dumps(stats))


if __name__ == "__main__":
    main()

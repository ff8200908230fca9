"""Do two opponent models make the planner decide differently? (docs/RESULTS.md, Fig. 7, modes)

Mid-game positions: a rack (seed s), the break, then 1–4 strokes of ``Greedy``; positions
with the groups assigned and no ball in hand, where the (constrained) robot can reach a
stroke.  Each is planned by two opponent models A and B (``--models``, default
``minimax,predictive``: an opponent mode, optionally ``:MODEL`` a model.json of ``robopool
fit`` as the planner's human model) at ``--depth`` with one seed, so the trees are the same
but for how the human is judged.  Prints one JSON object:

    states                  positions planned
    root_same               positions where A and B choose the same root action
    root_value_gap_median, _mean
                            V(root) of B − V(root) of A
    with a ``predictive`` B at depth ≥ 2, also:
    human_nodes             human nodes with a prediction in B's trees
    predicted_is_argmin     of those, nodes where the predicted stroke is also the one
                            worst for the robot (what minimax assumes)
    human_gap_median, _mean Q(predicted) − min Q at those nodes (≥ 0)

Run: ``python bench/opponent_modes.py [--states 20] [--depth 2] [--models minimax,predictive]``
(≈ 12 s per position at depth 2 here).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

# bench/physics.py is named like the package: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import Table, simulate
from planner.agents import Greedy
from planner.game.rules import apply_shot
from planner.game.state import GameState, Group, new_game, place_cue_ball
from planner.human.fit import load_model
from planner.human.model import HumanModel
from planner.search import PlanConfig
from planner.search.deepening import search
from planner.search.tree import SearchContext
from workers import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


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
            game, _ = apply_shot(game, simulate(game.table, game.balls, action.stroke))
        if not game.over and not game.ball_in_hand and game.groups[0] != Group.OPEN:
            out.append(game)
        if len(out) == n:
            break
    return out


def opponent_model(spec: str) -> tuple[str, HumanModel]:
    """``mode`` or ``mode:MODEL`` → (opponent mode, the planner's human model)."""
    mode, _, path = spec.partition(":")
    return mode, load_model(path) if path else HumanModel()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--depth", type=int, default=2)
    ap.add_argument("--models", default="minimax,predictive", help="A,B: each MODE or MODE:model.json")
    ap.add_argument("--seed", type=int, default=7, help="the planner's seed")
    args = ap.parse_args()
    specs = args.models.split(",")
    if len(specs) != 2:
        raise SystemExit(f"--models: expected two comma-separated models, got {args.models!r}")
    models = [opponent_model(spec) for spec in specs]
    backend = LocalBackend(1)
    stats = {"models": specs, "depth": args.depth, "states": 0, "root_same": 0}
    human_gap, root_gap = [], []
    predictive = models[1][0] == "predictive" and args.depth >= 2
    if predictive:
        stats |= {"human_nodes": 0, "predicted_is_argmin": 0}
    for game in positions(Table.preset("8ft"), args.states):
        roots = []
        for mode, human in models:
            cfg = PlanConfig(depth=args.depth, opponent_mode=mode, human=human, seed=args.seed)
            root = search(SearchContext(game, cfg, backend, None), args.depth)  # backed up when depth ≥ 1
            if root.forced is not None:  # the robot cannot reach a stroke: nothing to compare
                break
            if args.depth == 0:
                root.value = float(root.q.max())
            roots.append(root)
        if len(roots) < 2:
            continue
        stats["states"] += 1
        stats["root_same"] += int(np.argmax(roots[0].q) == np.argmax(roots[1].q))
        root_gap.append(roots[1].value - roots[0].value)
        if not predictive:
            continue
        stack = [roots[1]]
        while stack:
            node = stack.pop()
            stack.extend(child for child in node.children or () if child is not None)
            if not node.robot_turn and node.predicted is not None:
                stats["human_nodes"] += 1
                stats["predicted_is_argmin"] += int(np.argmin(node.q) == node.predicted)
                human_gap.append(float(node.q[node.predicted] - node.q.min()))
    stats.update(root_value_gap_median=round(float(np.median(root_gap)), 4),
                 root_value_gap_mean=round(float(np.mean(root_gap)), 4))
    if predictive:
        stats.update(human_gap_median=round(float(np.median(human_gap)), 4),
                     human_gap_mean=round(float(np.mean(human_gap)), 4))
    emit(stats, args)


if __name__ == "__main__":
    main()

"""How well do the planner's two models of the opponent predict the simulated human's pots?

Plays games of the depth-0 robot against ``ModelHuman`` and, at every pot the human
chooses, records the planner's predictions of its success — Ph = fp(κh) (the human model,
``minimax`` mode) and Ps (11) with the human's σθ (``rational`` mode) — and whether the
executed stroke was a legal pot.  Prints JSON: mean predictions, the observed rate, and
both by Ph bin.  Explains docs/RESULTS.md, Fig. 7.

    python bench/human_calibration.py --games 40
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from itertools import pairwise
from pathlib import Path

import numpy as np

# bench/physics.py is named like the package: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import Table
from planner.actions import Judge, pot_actions
from planner.agents import ModelHuman, RobotPlanner
from planner.game import play_game
from planner.human_model import HumanModel
from planner.rules import place_cue_ball
from planner.search import PlanConfig
from workers.local import LocalBackend


class RecordingHuman(ModelHuman):
    """ModelHuman that notes, for each pot it chooses, Ph and the rational Ps."""

    def __init__(self, model: HumanModel, backend) -> None:
        super().__init__(model, backend)
        self.log: list[tuple[int, float, float]] = []  # (game stroke count at decision, Ph, Ps)

    def act(self, game, seed):
        action = super().act(game, seed)
        if action.ball is None or game.is_break:
            return action
        g = place_cue_ball(game, action.placement, self.params) if game.ball_in_hand else game
        rational = Judge("rational", self.model.skill)
        human = Judge("human", self.model.skill, self.model)
        mask = g.target_mask()
        probs = []
        for judge in (human, rational):
            acts = pot_actions(g.board, g.table, mask, judge, 64, (1.0,), self.params)
            hit = np.flatnonzero((acts.ball == action.ball) & (acts.pocket == action.pocket))
            probs.append(float(acts.prob[hit[0]]) if len(hit) else 0.0)
        self.log.append((game.strokes, probs[0], probs[1]))
        return action


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--games", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    backend = LocalBackend()
    table = Table.preset("8ft")
    ph, ps, pot = [], [], []
    started = time.perf_counter()
    for i in range(args.games):
        human = RecordingHuman(HumanModel(), backend)
        robot = RobotPlanner(PlanConfig(depth=0), backend)
        rec = play_game((robot, human), args.seed + i // 2, table, breaker=i % 2)
        outcome = {s.number: s.verdict.legal_pot for s in rec.strokes if s.player == 1}
        numbers = [s.number for s in rec.strokes if s.player == 1 and s.ball is not None and s.number > 0]
        for number, (_, h, r) in zip(numbers, human.log, strict=True):
            ph.append(h)
            ps.append(r)
            pot.append(outcome[number])
    ph, ps, pot = np.array(ph), np.array(ps), np.array(pot, float)
    bins = [0.0, 0.6, 0.8, 0.95, 1.01]
    by_bin = []
    for lo, hi in pairwise(bins):
        sel = (ph >= lo) & (ph < hi)
        if sel.any():
            by_bin.append({"ph_range": [lo, min(hi, 1.0)], "pots": int(sel.sum()), "mean_ph": float(ph[sel].mean()),
                           "mean_ps": float(ps[sel].mean()), "observed": float(pot[sel].mean())})
    print(json.dumps({
        "games": args.games, "human_pots": len(pot), "mean_ph": float(ph.mean()), "mean_ps_rational": float(ps.mean()),
        "observed_rate": float(pot.mean()), "brier_ph": float(np.mean((ph - pot) ** 2)),
        "brier_ps": float(np.mean((ps - pot) ** 2)), "by_ph": by_bin, "seconds": time.perf_counter() - started,
    }, indent=2))


if __name__ == "__main__":
    main()

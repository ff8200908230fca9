"""How well do the planner's two models of the opponent predict the simulated human's pots?

Plays games of the depth-0 robot against ``ModelHuman`` and, at every pot the human
chooses, records the planner's predictions of its success — Ph = fp(κh) (the human model,
``minimax`` mode) and Ps (11) with the human's σθ (``rational`` mode) — and whether the
executed stroke was a legal pot.  Prints JSON: mean predictions, the observed rate, and
both by Ph bin.  Explains docs/RESULTS.md, Fig. 7.

With ``--log FILE`` it also writes the human's pots as a stroke log (d1, d2, θc of the
chosen shot on the table before the stroke, and whether it was a legal pot; format of
docs/human-data.md) for ``robopool fit``; with ``--model MODEL`` (a model.json from
``robopool fit``) the Ph judged is that model's instead of the shipped default.

    python bench/human_calibration.py --games 40 [--log strokes.jsonl] [--model fit/model.json]
"""

from __future__ import annotations

import argparse
import sys
import time
from itertools import pairwise
from pathlib import Path

import numpy as np

# bench/physics.py is named like the package: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import Table
from planner.agents import ModelHuman, RobotPlanner
from planner.game.runner import play_game
from planner.game.state import place_cue_ball
from planner.human.data.strokes import StrokeLog, StrokeRecord, write_strokes
from planner.human.fit import load_model
from planner.human.model import HumanModel
from planner.search import PlanConfig
from planner.shots.actions import pot_actions
from planner.shots.candidates import candidate_shots
from planner.shots.judge import Judge, JudgeKind
from workers import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


class RecordingHuman(ModelHuman):
    """ModelHuman that notes, for each pot it chooses, Ph (of ``judged``, default: its own
    model), the rational Ps and the shot's geometry (d1, d2, θc)."""

    def __init__(self, model: HumanModel, backend, judged: HumanModel | None = None) -> None:
        super().__init__(model, backend)
        self.judged = model if judged is None else judged
        self.log: list[tuple[int, float, float, tuple[float, float, float]]] = []

    def act(self, game, seed):
        action = super().act(game, seed)
        if action.ball is None or game.is_break:
            return action
        g = place_cue_ball(game, action.placement, self.params) if game.ball_in_hand else game
        rational = Judge(JudgeKind.RATIONAL, self.model.skill)
        human = Judge(JudgeKind.HUMAN, self.model.skill, self.judged)
        mask = g.target_mask()
        probs = []
        for judge in (human, rational):
            acts = pot_actions(g.table, g.balls, mask, judge, 64, (1.0,), self.params)
            hit = np.flatnonzero((acts.ball == action.ball) & (acts.pocket == action.pocket))
            probs.append(float(acts.prob[hit[0]]) if len(hit) else 0.0)
        shots = candidate_shots(g.table, g.balls, [action.ball], self.params)
        row = int(np.flatnonzero(shots.pocket == action.pocket)[0])
        geometry = (float(shots.d1[row]), float(shots.d2[row]), float(shots.cut_angle[row]))
        self.log.append((game.strokes, probs[0], probs[1], geometry))
        return action


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--games", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--log", help="write the human's pots as a stroke log (JSON Lines) for `robopool fit`")
    ap.add_argument("--model", help="judge Ph with this fitted model.json instead of the default")
    args = ap.parse_args()
    judged = load_model(args.model) if args.model else None
    backend = LocalBackend()
    table = Table.preset("8ft")
    ph, ps, pot, records = [], [], [], []
    started = time.perf_counter()
    for i in range(args.games):
        human = RecordingHuman(HumanModel(), backend, judged)
        robot = RobotPlanner(PlanConfig(depth=0), backend)
        rec = play_game((robot, human), args.seed + i // 2, table, breaker=i % 2)
        outcome = {s.number: s.verdict.legal_pot for s in rec.strokes if s.player == 1}
        numbers = [s.number for s in rec.strokes if s.player == 1 and s.ball is not None and s.number > 0]
        for number, (_, h, r, (d1, d2, cut)) in zip(numbers, human.log, strict=True):
            ph.append(h)
            ps.append(r)
            pot.append(outcome[number])
            records.append(StrokeRecord("model-human", d1, d2, cut, bool(outcome[number]),
                                        id=f"g{i}s{number}", game=f"g{i}"))
    if args.log:
        write_strokes(args.log, StrokeLog(tuple(records)))
    ph, ps, pot = np.array(ph), np.array(ps), np.array(pot, float)
    bins = [0.0, 0.6, 0.8, 0.95, 1.01]
    by_bin = []
    for lo, hi in pairwise(bins):
        sel = (ph >= lo) & (ph < hi)
        if sel.any():
            by_bin.append({"ph_range": [lo, min(hi, 1.0)], "pots": int(sel.sum()), "mean_ph": float(ph[sel].mean()),
                           "mean_ps": float(ps[sel].mean()), "observed": float(pot[sel].mean())})
    emit({
        "games": args.games, "seed": args.seed, "ph_model": args.model or "default", "human_pots": len(pot), "mean_ph": float(ph.mean()), "mean_ps_rational": float(ps.mean()),
        "observed_rate": float(pot.mean()), "brier_ph": float(np.mean((ph - pot) ** 2)),
        "brier_ps": float(np.mean((ps - pot) ** 2)), "by_ph": by_bin, "seconds": time.perf_counter() - started,
    }, args)


if __name__ == "__main__":
    main()

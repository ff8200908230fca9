"""Does the human-like opponent's matched noise pot at p*, shot by shot?  Two ``HumanLike``
players of the paper's player one play ``--games`` games on racks from 7 200 000 (no
study's, nor the calibration's); each pot it matched (σ* solved) is executed again
``--executions`` times with its aim, impulse and noise, through the physics, and judged by
the AAD's criterion.  Per p* band it prints the Monte Carlo pot rate against p* and the
game's own one outcome against p* (``bench.report``): the first shows whether the matching
is right, the second what one calibration sample looks like.

Usage: python bench/human_like_matched.py [--games 60] [--executions 600]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np

from physics import Table, simulate_batch
from planner.agents import HumanLike
from planner.game.runner import play_game
from planner.game.skill import noisy_strokes
from planner.human.model import HumanModel
from planner.shots.candidates import candidate_shots
from planner.shots.simulated_aad import pot_mask
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit

SEED0 = 7_200_000
BANDS = ((0.0, 0.55), (0.55, 0.65), (0.65, 0.75), (0.75, 0.85), (0.85, 0.999))


@dataclass
class Recording(HumanLike):
    """``HumanLike`` that remembers the noise of each stroke it matched."""

    noise: dict = field(default_factory=dict)

    def matched(self, game, action):
        out = super().matched(game, action)
        if out.skill is not None:
            self.noise[tuple(out.stroke.as_array())] = out.skill
        return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=60)
    ap.add_argument("--executions", type=int, default=600)
    args = ap.parse_args()
    truth, backend, table = HumanModel(), LocalBackend(), Table.preset("8ft")
    rng = np.random.default_rng(5)
    n = args.executions
    pots = []  # (p*, Monte Carlo rate, the game's outcome)
    for i in range(args.games):
        player = Recording(truth, backend)
        for turn in play_game((player, player), SEED0 + i, table, breaker=i % 2).strokes:
            skill = None if turn.planned is None else player.noise.get(tuple(turn.planned))
            if turn.number == 0 or turn.ball is None or skill is None:
                continue
            state = turn.struck_from()
            cands = candidate_shots(table, state, [turn.ball])
            r = int(np.flatnonzero(cands.pocket == turn.pocket)[0])
            p = float(truth.pocket_probability(cands.d1[r], cands.d2[r], cands.cut_angle[r]))
            strokes = np.array([turn.planned, turn.executed], dtype=np.float64)
            executed = noisy_strokes(np.repeat(strokes[:1], n, axis=0), skill, rng.standard_normal((n, 4)))
            batch = simulate_batch(table, state, np.vstack([executed, strokes[1:]]))
            hit = pot_mask(batch, np.full(n + 1, turn.ball), np.full(n + 1, turn.pocket),
                           np.full(n + 1, int(cands.first_ball[r])))
            pots.append((p, float(hit[:n].mean()), float(hit[n])))
    a = np.array(pots)
    bands = []
    for lo, hi in BANDS:
        m = (a[:, 0] >= lo) & (a[:, 0] < hi)
        if m.any():
            bands.append({"p_star": [lo, hi], "pots": int(m.sum()), "mean_p_star": round(float(a[m, 0].mean()), 4),
                          "monte_carlo_minus_p_star": round(float((a[m, 1] - a[m, 0]).mean()), 4),
                          "outcome_minus_p_star": round(float((a[m, 2] - a[m, 0]).mean()), 4)})
    emit({"pots": len(a), "per_shot_sd": round(float((a[:, 1] - a[:, 0]).std()), 4),
          "monte_carlo_sd": round(float(np.sqrt(np.mean(a[:, 1] * (1 - a[:, 1])) / n)), 4), "bands": bands}, args)


if __name__ == "__main__":
    main()

"""How far one sample's fp fit scatters: the human-like opponent (ground truth fp given,
the online-learning tests' opponent) plays eight-ball against itself, games 0, 1, ...,
cut into consecutive disjoint samples of ``--pots`` pots each; fp is fitted by maximum
likelihood to each sample, with the lapse rate (``fit_capped_line_mle``) and without it
(``lapse_max=0``).  Prints one JSON line per sample, then the summary (``bench.report``): each fit's mean
and standard deviation over the samples, and the opponent's pot rate against its truth's.

Usage: python bench/fp_samples.py [--truth SLOPE INTERCEPT] [--samples N] [--pots N]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, not bench/ (bench/physics.py)

from bench.report import emit
from physics import Table
from planner.agents import HumanLike
from planner.game.agent import Watched
from planner.game.runner import play_game
from planner.game.state import RulesConfig
from planner.human.model import HumanModel
from planner.human.pocket_fit import fit_capped_line_mle
from planner.shots.difficulty import human_difficulty
from planner.shots.probability import PocketProbabilityMap
from services.observations import StrokeWatcher
from services.opponents import stroke_record
from workers import LocalBackend

STROKE_CAP = 60


def sample(human: HumanLike, truth: HumanModel, first_game: int, pots: int) -> tuple[np.ndarray, np.ndarray, int]:
    """(κh, potted) of the pots of games first_game, first_game + 1, ... until ``pots`` of
    them, and the next game's number."""
    records, game = [], first_game
    while len(records) < pots:
        watcher, seen = StrokeWatcher(f"g{game}"), []

        def settle(g, watcher=watcher, seen=seen) -> None:
            if (obs := watcher.settle(g)) is not None:
                seen.append(obs)

        record = play_game((Watched(human, before=settle, after=watcher.watch),) * 2, game, Table.preset("8ft"),
                           rules=RulesConfig(stroke_cap=STROKE_CAP))
        settle(record.final)
        records += [r for o in seen if (r := stroke_record("p", o, "8ft")) is not None]
        game += 1
    kappa = np.array([float(human_difficulty(r.d1, r.d2, r.theta_c, truth.coeffs)) for r in records])
    return kappa, np.array([r.pocketed for r in records]), game


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truth", nargs=2, type=float, default=(0.30, 0.20), metavar=("SLOPE", "INTERCEPT"))
    ap.add_argument("--samples", type=int, default=30)
    ap.add_argument("--pots", type=int, default=300)
    args = ap.parse_args()
    if args.samples < 2 or args.pots < 1:
        ap.error("--samples must be ≥ 2 (a spread needs two) and --pots ≥ 1")
    truth = HumanModel(fp=PocketProbabilityMap(*args.truth))
    human = HumanLike(truth, LocalBackend())
    fits: dict[str, list] = {"with_lapse": [], "without_lapse": []}
    rates, game = [], 0
    for _ in range(args.samples):
        first = game
        kappa, hit, game = sample(human, truth, first, args.pots)
        with_lapse = fit_capped_line_mle(kappa, hit, args.truth)
        without = fit_capped_line_mle(kappa, hit, args.truth, lapse_max=0.0)[:2]
        fits["with_lapse"].append(with_lapse)
        fits["without_lapse"].append(without)
        rates.append((hit.mean(), truth.fp(kappa).mean()))
        print(json.dumps({"games": [first, game - 1], "pots": len(kappa),
                          "with_lapse": dict(zip(("slope", "intercept", "lapse"), np.round(with_lapse, 4).tolist())),
                          "without_lapse": dict(zip(("slope", "intercept"), np.round(without, 4).tolist())),
                          "pot_rate": round(float(hit.mean()), 4)}), flush=True)
    summary = {name: {"mean": np.mean(v, axis=0).round(4).tolist(), "sd": np.std(v, axis=0, ddof=1).round(4).tolist()}
               for name, v in fits.items()}
    emit({"summary": {**summary, "pot_rate": round(float(np.mean(rates, axis=0)[0]), 4),
                      "truth_pot_rate": round(float(np.mean(rates, axis=0)[1]), 4)}}, args, indent=None)


if __name__ == "__main__":
    main()

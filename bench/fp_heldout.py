"""How well fp curves predict the human-like opponent's pots on games no fit saw: the
opponent (ground truth: the paper's player one) plays ``--pots`` pots from game
``--first-game`` on, and each model's log loss, mean absolute error over κh deciles and
error in the easiest decile are printed (``bench.report``).  The models: the truth's own
fp, the studies' fit of docs/results/human-like/fit/model.json, and the fit of the same
strokes with the lapse rate (docs/results/human-like/fit-lapse/model.json), with its
ceiling and without.

Usage: python bench/fp_heldout.py [--first-game 5000] [--pots 4000]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository, not bench/ (bench/physics.py)

from bench.fp_samples import sample
from bench.report import emit
from planner.agents import HumanLike
from planner.human.model import HumanModel
from workers import LocalBackend

FITS = {"studies' fit (no lapse)": "docs/results/human-like/fit/model.json",
        "fit with lapse": "docs/results/human-like/fit-lapse/model.json"}


def scores(fp, kappa: np.ndarray, hit: np.ndarray, edges: np.ndarray) -> dict:
    p = np.clip(fp(kappa), 1e-6, 1 - 1e-6)
    err = [abs(hit[m].mean() - p[m].mean()) for a, b in itertools.pairwise(edges)
           if (m := (kappa >= a) & (kappa <= b)).any()]
    return {"log_loss": round(float(-(hit * np.log(p) + (1 - hit) * np.log1p(-p)).mean()), 4),
            "decile_mae": round(float(np.mean(err)), 4), "easiest_decile_error": round(float(err[-1]), 4)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first-game", type=int, default=5000)
    ap.add_argument("--pots", type=int, default=4000)
    args = ap.parse_args()
    truth = HumanModel()
    kappa, hit, next_game = sample(HumanLike(truth, LocalBackend()), truth, args.first_game, args.pots)
    edges = np.quantile(kappa, np.linspace(0, 1, 11))
    fits = {name: HumanModel.from_dict(json.loads((ROOT / path).read_text())["model"]).fp for name, path in FITS.items()}
    models = {"truth": truth.fp, **fits, "fit with lapse, ceiling dropped": replace(fits["fit with lapse"], ceiling=1.0)}
    emit({"games": [args.first_game, next_game - 1], "pots": int(kappa.size), "pot_rate": round(float(hit.mean()), 4),
          "models": {name: {"fp": fp.to_dict(), **scores(fp, kappa, hit, edges)} for name, fp in models.items()}},
         args, files=FITS)


if __name__ == "__main__":
    main()

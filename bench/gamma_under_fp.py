"""Which γh do a player's recorded choices imply under each fp?  Eq. (18)'s fit of γh
(``planner.human.gamma_fit.fit_gamma``) on one stroke log, under several human models: the
truth (``HumanModel()``, the paper's player one) and the model.json files given.  Shows
how γh trades against the fp it is fitted under.  Prints JSON (``bench.report``).

Usage: python bench/gamma_under_fp.py [--strokes docs/results/human-like/strokes.jsonl]
       [--models docs/results/human-like/fit/model.json docs/results/human-like/fit-lapse/model.json]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from planner.human.data.strokes import load_strokes
from planner.human.fit import load_model
from planner.human.gamma_fit import fit_gamma
from planner.human.model import HumanModel
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strokes", type=Path, default=Path("docs/results/human-like/strokes.jsonl"))
    ap.add_argument("--models", nargs="*", type=Path, default=[Path("docs/results/human-like/fit/model.json"),
                                                               Path("docs/results/human-like/fit-lapse/model.json")])
    args = ap.parse_args()
    log, backend = load_strokes(args.strokes), LocalBackend()
    fits = {}
    for name, model in [("truth (HumanModel())", HumanModel())] + [(str(p), load_model(p)) for p in args.models]:
        g = fit_gamma(log, model, backend)
        fits[name] = {"fp": model.to_dict()["fp"], "gamma": g.gamma, "interval": list(g.interval),
                      "best_share": round(g.best_share, 4), "decisions": g.n_decisions}
    emit({"strokes": str(args.strokes), "fits": fits}, args)


if __name__ == "__main__":
    main()

"""Does the feature fit recover each persona's weakness?  From at most ``--strokes`` of a
persona's recorded pots in real games (the stroke logs ``bench/persona_calibration.py``
writes), ``planner.human.feature_fit.fit_features`` on the log and on ``--boot`` bootstrap
resamples of it (strokes drawn with replacement, seeded).

A persona is ``recovered`` when every planted weakness (``planner.human.personas``) is
selected in at least ``--select`` of the refits, no other candidate in more than
``--spurious`` of them, and each planted factor lies inside the 95 % interval of the fit
on the log itself; a persona without a planted execution weakness (``human-like``,
``never-safe``: a choice flaw) when the fit on the log selects nothing and no candidate is
selected in more than ``--spurious`` of the refits.

    nice -n 19 python bench/persona_fits.py --out docs/results/persona-fits.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np

from planner.human.data.strokes import StrokeLog, load_strokes
from planner.human.feature_fit import CANDIDATES, fit_features
from planner.human.personas import PERSONAS, persona_model

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit
from services.commands.experiment import provenance


def _key(w) -> tuple:
    return (w.feature, w.lo, w.hi)


def recovery(name: str, log: StrokeLog, boot: int, seed: int, select: float, spurious: float) -> dict:
    planted = persona_model(name).weaknesses
    labels = {_key(c): c.label for c in CANDIDATES}
    planted_labels = [labels[_key(w)] for w in planted]
    fit = fit_features(log)
    rng = np.random.default_rng(seed)
    counts = dict.fromkeys(labels.values(), 0)
    n = len(log.strokes)
    for _ in range(boot):
        rows = rng.integers(0, n, n)
        refit = fit_features(StrokeLog(tuple(log.strokes[i] for i in rows)), intervals=False)
        for label in refit.labels:
            counts[label] += 1
    share = {label: c / boot for label, c in counts.items()}
    inside = {}
    for w in planted:
        found = next((f for f in fit.found if _key(f.candidate) == _key(w)), None)
        inside[labels[_key(w)]] = found is not None and found.ci95[0] <= w.factor <= found.ci95[1]
    worst_spurious = max((s for label, s in share.items() if label not in planted_labels), default=0.0)
    if planted:
        recovered = (all(share[label] >= select for label in planted_labels) and worst_spurious <= spurious
                     and all(inside.values()))
    else:
        recovered = not fit.found and worst_spurious <= spurious
    return {
        "recovered": bool(recovered), "n_strokes": n, "planted": [w.to_dict() for w in planted],
        "fit": fit.to_dict(), "bootstrap": {"refits": boot, "selected_share": share},
        "planted_inside_ci95": inside, "worst_spurious_share": worst_spurious,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--personas", nargs="+", default=list(PERSONAS), choices=PERSONAS)
    ap.add_argument("--run", default="docs/results/persona-run", help="where the personas' stroke logs are")
    ap.add_argument("--strokes", type=int, default=1000, help="the first N pots of each log")
    ap.add_argument("--boot", type=int, default=100, help="bootstrap refits")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--select", type=float, default=0.8, help="a planted feature's least selection share")
    ap.add_argument("--spurious", type=float, default=0.2, help="any other feature's largest selection share")
    ap.add_argument("--out", default="docs/results/persona-fits.json")
    args = ap.parse_args()
    out = Path(args.out)
    result = json.loads(out.read_text()) if out.exists() else {"personas": {}}
    for name in args.personas:
        started = time.perf_counter()
        log = load_strokes(Path(args.run) / f"{name}-strokes.jsonl")
        log = StrokeLog(log.strokes[: args.strokes], log.source)
        row = recovery(name, log, args.boot, args.seed, args.select, args.spurious)
        row["seconds"] = time.perf_counter() - started
        row["provenance"] = provenance()
        result["personas"][name] = row
        result |= {"what": "the feature fit on each persona's recorded pots in real games and on bootstrap resamples: "
                           "which features it selects, how often, and the planted factors against the intervals; "
                           "each persona's provenance names the command and commit that made it"}
        out.write_text(json.dumps(result, indent=2) + "\n")
        emit({"persona": name, "recovered": row["recovered"], "summary": row["fit"]["summary"],
              "selected_share": {k: v for k, v in row["bootstrap"]["selected_share"].items() if v},
              "seconds": row["seconds"]}, args)


if __name__ == "__main__":
    main()

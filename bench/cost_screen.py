"""What would a cheaper root cost in strength?  The screen for issue 26's speed levers.

On mid-game tables (``bench/weakness_screen.tables``: robot to move, groups assigned) the
robot plans at depth 1 with the control action set, once with the defaults and once with
each cheaper variant (fewer halving samples, fewer rows kept, fewer root safeties, fewer
samples); a reference plan values every row of the root with ``--truth-samples`` noisy
executions and no halving (the same rows: action generation does not depend on the
samples).  Per variant: the median simulations and process time per plan, the share of
decisions that differ from the default's, and the mean regret of its stroke under the
reference (the reference's best Q minus its Q of that stroke, ball per decision;
"absent" where the reference has no such row) and its paired difference from the
default's (with its standard error).  The default's own regret is the floor the variants
are compared with: the reference's own noise puts it above zero.  A row's samples are
max(samples, node_budget // rows): fewer rows alone buy more samples, not fewer
simulations.

    python bench/cost_screen.py [--states 100] [--seed 1] [--truth-samples 44]

The screen's figures of 2026-12-25 (bench/RESULTS.md) were taken against the defaults of
that day (halving 3 plays, keep 27, node budget 300); its cheapest harmless variant, tried
in 2400 games, became the default at ``1b561fd``, and the variants are now relative to it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
sys.path.insert(0, str(ROOT))

from bench.weakness_screen import tables
from planner.search import PlanConfig, plan
from workers import LocalBackend

VARIANTS = {  # relative to the defaults of 1b561fd (halving 2 plays, keep 18, node budget 198)
    "default": {},
    "halving_samples=3,halving_keep=27,node_budget=300": {"halving_samples": 3, "halving_keep": 27,
                                                          "node_budget": 300},  # the defaults before 1b561fd
    "halving_samples=1": {"halving_samples": 1},
    "halving_keep=12,node_budget=132": {"halving_keep": 12, "node_budget": 132},
    "root_safeties=24": {"root_safeties": 24},
    "root_safeties=18": {"root_safeties": 18},
    "samples=8,node_budget=144": {"samples": 8, "node_budget": 144},
}


def screen(games, mode: str, truth_samples: int, backend, variants: dict[str, dict]) -> dict:
    base = PlanConfig(depth=1, kinematic_mode=mode, actions="control", suggestions=1000)
    truth_cfg = replace(base, samples=truth_samples, halving_keep=10_000)
    rows = {name: {"sims": [], "seconds": [], "regret": [], "absent": 0, "changed": 0} for name in variants}
    decisions = 0
    for i, game in enumerate(games):
        truth = plan(game, replace(truth_cfg, seed=i), backend)
        if truth.foul:
            continue
        decisions += 1
        q = {s.stroke: s.q for s in truth.suggestions}
        chosen = {}
        for name, change in variants.items():
            started = time.process_time()
            result = plan(game, replace(base, seed=i, **change), backend)
            r = rows[name]
            r["seconds"].append(time.process_time() - started)
            r["sims"].append(result.stats.simulations)
            chosen[name] = result.best.stroke
            if result.best.stroke in q:
                r["regret"].append(truth.best.q - q[result.best.stroke])
            else:
                r["regret"].append(None)
                r["absent"] += 1
        for name in variants:
            rows[name]["changed"] += chosen[name] != chosen["default"]
    out = {}
    for name, r in rows.items():
        both = [(a, b) for a, b in zip(r["regret"], rows["default"]["regret"], strict=True)
                if a is not None and b is not None]
        diffs = [a - b for a, b in both]
        r["regret"] = [x for x in r["regret"] if x is not None]
        out[name] = {
            "simulations_median": statistics.median(r["sims"]) if r["sims"] else None,
            "cpu_ms_median": round(1000 * statistics.median(r["seconds"]), 1) if r["seconds"] else None,
            "changed_share": round(r["changed"] / max(decisions, 1), 4),
            "regret_mean": round(statistics.fmean(r["regret"]), 5) if r["regret"] else None,
            "regret_se": round(statistics.stdev(r["regret"]) / len(r["regret"]) ** 0.5, 5) if len(r["regret"]) > 1
            else None,
            "absent": r["absent"],
            "regret_minus_default": round(statistics.fmean(diffs), 5) if diffs else None,
            "regret_minus_default_se": round(statistics.stdev(diffs) / len(diffs) ** 0.5, 5) if len(diffs) > 1
            else None,
        }
    return {"decisions": decisions, "variants": out}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mode", default="with-repositioning")
    ap.add_argument("--truth-samples", type=int, default=44)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = ap.parse_args(argv)
    began = time.perf_counter()
    games = tables(args.states, args.seed)
    variants = {name: VARIANTS[name] for name in dict.fromkeys(["default", *args.variants])}
    out = {"command": "python bench/cost_screen.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT,
                                    capture_output=True, text=True).stdout.strip(),
           "mode": args.mode, "states": len(games), "truth_samples": args.truth_samples,
           **screen(games, args.mode, args.truth_samples, LocalBackend(threads=1), variants)}
    out["seconds"] = round(time.perf_counter() - began, 1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

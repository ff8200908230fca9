"""Does the time budget hold?  ``plan`` with ``time_budget_s`` B over post-break states: the
wall time of each plan against B + 10 % + 50 ms, the depth it completed, on the in-process
backend (2 numba threads) and, with ``--ray``, on a private local Ray cluster.

    python bench/deadline.py --states 20 --budgets 1,3 [--ray]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from planner.search import PlanConfig, plan
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.planner import states as post_break  # the planner bench's post-break racks
from bench.report import emit


def measure(backend, games: list, budget: float, depth: int, kinematics: str) -> dict:
    rows = []
    for i, game in enumerate(games):
        cfg = PlanConfig(depth=depth, seed=i, kinematic_mode=kinematics, time_budget=budget)
        began = time.perf_counter()
        result = plan(game, cfg, backend)
        rows.append((time.perf_counter() - began, result.stats.depth))
    walls = sorted(w for w, _ in rows)
    limit = budget * 1.1 + 0.05
    return {"budget_s": budget, "plans": len(rows), "limit_s": limit,
            "median_s": statistics.median(walls), "p95_s": walls[max(0, round(0.95 * len(walls)) - 1)],
            "max_s": walls[-1], "within_limit": sum(w <= limit for w in walls),
            "depths": {str(d): sum(dd == d for _, dd in rows) for d in sorted({d for _, d in rows})}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--budgets", default="1,3", help="seconds, comma-separated")
    ap.add_argument("--depth", type=int, default=3, help="the depth asked for (the budget decides what completes)")
    ap.add_argument("--kinematics", default="without-constraints")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ray", action="store_true", help="also on a private local Ray cluster (2 CPUs)")
    args = ap.parse_args()
    games = post_break(args.states)
    budgets = [float(b) for b in args.budgets.split(",")]
    local = LocalBackend(threads=args.threads)
    plan(games[0], PlanConfig(depth=1), local)  # compile
    out = {"local": [measure(local, games, b, args.depth, args.kinematics) for b in budgets]}
    if args.ray:
        from workers import RayBackend

        with RayBackend(num_cpus=2, auth_mode="disabled") as ray_backend:
            # warm the workers: the last level of a depth-2 plan runs there (planner kernels)
            plan(games[0], PlanConfig(depth=2, kinematic_mode=args.kinematics), ray_backend)
            out["ray"] = [measure(ray_backend, games, b, args.depth, args.kinematics) for b in budgets]
    emit(out, args)


if __name__ == "__main__":
    main()

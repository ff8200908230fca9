"""Planner speed (issue 4): plan seconds at depth 1 and 2, simulations per second of the
whole planner against the raw rate of the simulator on the very same batches.

The raw rate is measured by timing the backend's calls inside the plan (the same strokes
from the same states); the bookkeeping share is 1 − (time in the simulator / plan time).
Every kernel a measured plan uses is loaded beforehand (one depth-1 plan and, with
``--depth2``, one depth-2 plan on a rack outside the measured set): the first depth-2 plan
of a process also loads the parallel kernels from numba's cache (~0.4 s), which a running
service pays once.  Prints JSON.  ``--digest`` prints instead the digest of six depth-2
plans (the first three broken racks × without-repositioning and without-constraints, seeds
0–2): equal digests, identical plans (a speed change must keep it; a behaviour change says
so).
``--actions control paper`` times both action sets on the same racks (``PlanConfig.actions``);
``--human-models default docs/results/fig7p-run/rail-shy/fit.json`` times the planner under
each belief (a feature model's weaknesses are evaluated per shot at every leaf).
Usage: python bench/planner.py [--states 4] [--threads 2] [--depth2 [--d2-states N]] [--actions …] | --digest
"""

from __future__ import annotations

import argparse
import hashlib
import math
import platform
import statistics
import sys
import time
from pathlib import Path

# this file is named like the package it measures: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game, place_cue_ball
from planner.human.fit import load_model
from planner.human.model import HumanModel
from planner.search import PlanConfig, plan
from workers import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


class TimedBackend:
    """Wraps a backend and adds up the seconds spent in ``run``."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.name = inner.name
        self.threads = inner.threads  # the planner runs its leaf kernels on as many threads
        self.seconds = 0.0
        self.simulations = 0

    def run(self, table, params, starts, start_index, strokes, check=None):
        t0 = time.perf_counter()
        out = self.inner.run(table, params, starts, start_index, strokes, check)
        self.seconds += time.perf_counter() - t0
        self.simulations += len(strokes)
        return out

    def ready(self) -> bool:
        return True

    def close(self) -> None:
        self.inner.close()


def states(n: int):
    table = Table.preset("8ft")
    out = []
    seed = 0
    while len(out) < n:
        seed += 1
        game = new_game(table, seed)
        game, _ = apply_shot(game, simulate(table, game.balls, break_stroke(table, game.balls)))
        if game.over:
            continue
        if game.ball_in_hand:
            game = place_cue_ball(game, (table.length / 4, table.width / 2))
        out.append(game)
    return out


def scattered(n: int):
    """Mid-game tables: cue ball, 8 and five balls of each group scattered uniformly
    (non-overlapping, off the cushions), solids to move — many pots, ~300 strokes a node."""
    from physics import DEFAULT_PARAMS, TableState, validate_state
    from planner.game.state import GameState, Group

    table = Table.preset("8ft")
    rng = np.random.default_rng(11)
    R = DEFAULT_PARAMS.radius
    out = []
    while len(out) < n:
        balls = {}
        for b in (0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13):
            while True:
                xy = (float(rng.uniform(3 * R, table.length - 3 * R)), float(rng.uniform(3 * R, table.width - 3 * R)))
                if all(math.dist(xy, o) > 2.2 * R for o in balls.values()):
                    balls[b] = xy
                    break
        state = TableState.from_positions(balls)
        validate_state(table, state)
        out.append(GameState(balls=state, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False,
                             strokes=6, is_break=False, winner=None, draw=False, table=table))
    return out


def measure(games, depth: int, threads: int, kinematics: str, actions: str = "control",
            human: tuple[str, HumanModel] = ("default", HumanModel())) -> dict:
    rows = []
    for i, game in enumerate(games):
        backend = TimedBackend(LocalBackend(threads=threads))
        t0 = time.perf_counter()
        cfg = PlanConfig(depth=depth, seed=i, kinematic_mode=kinematics, actions=actions, human=human[1])
        result = plan(game, cfg, backend)
        seconds = time.perf_counter() - t0
        rows.append({
            "seconds": seconds, "simulations": result.stats.simulations,
            "sim_seconds": backend.seconds, "nodes": result.stats.nodes,
        })
    sims = [r["simulations"] for r in rows]
    secs = [r["seconds"] for r in rows]
    rate = [r["simulations"] / r["seconds"] for r in rows]
    raw = [r["simulations"] / r["sim_seconds"] for r in rows if r["sim_seconds"] > 0]
    return {
        "depth": depth, "threads": threads, "kinematics": kinematics, "actions": actions, "human": human[0],
        "states": len(rows),
        "plan_seconds_median": statistics.median(secs), "plan_seconds_max": max(secs),
        "plan_seconds": [round(x, 4) for x in secs],
        "simulations_median": statistics.median(sims),
        "planner_sims_per_s_median": statistics.median(rate),
        "raw_sims_per_s_median": statistics.median(raw) if raw else None,
        "raw_over_planner_ratio_median": statistics.median(
            [r["seconds"] / r["sim_seconds"] for r in rows if r["sim_seconds"] > 0]) if raw else None,
        "us_per_sim_raw_median": 1e6 / statistics.median(raw) if raw else None,
    }


def plan_digest(threads: int) -> dict:
    """sha1 (16 hex digits) of the suggestions of the six depth-2 plans (module docstring)."""
    backend = LocalBackend(threads=threads)
    games = states(3)
    h = hashlib.sha1()
    for i, game in enumerate(games):
        for kinematics in ("without-repositioning", "without-constraints"):
            result = plan(game, PlanConfig(depth=2, seed=i, kinematic_mode=kinematics), backend)
            h.update(repr(result.suggestions).encode())
    return {"plans": 2 * len(games), "digest": h.hexdigest()[:16]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--depth2", action="store_true", help="also time depth-2 plans (slow)")
    ap.add_argument("--d2-states", type=int, default=None,
                    help="racks timed at depth 2 (default: half of --states, at least one)")
    ap.add_argument("--kinematics", default="without-constraints")
    ap.add_argument("--scattered", action="store_true", help="mid-game tables instead of broken racks")
    ap.add_argument("--digest", action="store_true", help="only the digest of six depth-2 plans")
    ap.add_argument("--actions", nargs="+", default=["control"], choices=["control", "paper"],
                    help="action sets timed, alternated state by state set (PlanConfig.actions)")
    ap.add_argument("--human-models", nargs="+", default=["default"], metavar="MODEL",
                    help="the planner's human models timed: 'default' or a model.json (robopool fit), e.g. a "
                         "feature model whose weaknesses every leaf evaluates per shot")
    args = ap.parse_args()
    humans = [(m, HumanModel() if m == "default" else load_model(m)) for m in args.human_models]
    if args.digest:
        emit(plan_digest(args.threads), args)
        return
    n2 = max(1, args.states // 2) if args.d2_states is None else args.d2_states
    if n2 < 1:
        raise SystemExit("--d2-states must be at least 1")
    make = scattered if args.scattered else states
    games = make(max(args.states, n2) + 1)
    warm, games = games[-1], games[:-1]  # a rack no figure uses
    for actions in args.actions:  # load the kernels
        plan(warm, PlanConfig(depth=1, actions=actions), LocalBackend(threads=args.threads))
        if args.depth2:
            plan(warm, PlanConfig(depth=2, kinematic_mode=args.kinematics, actions=actions),
                 LocalBackend(threads=args.threads))
    out = {"machine": f"{platform.machine()} {platform.python_version()}, 2 shared cores",
           "date": time.strftime("%Y-%m-%d"), "positions": "scattered" if args.scattered else "broken racks",
           "results": []}
    for threads in sorted({1, args.threads}):
        for actions in args.actions:
            for human in humans:
                out["results"].append(measure(games[: args.states], 1, threads, args.kinematics, actions, human))
    if args.depth2:
        for actions in args.actions:
            for human in humans:
                out["results"].append(measure(games[:n2], 2, args.threads, args.kinematics, actions, human))
    emit(out, args)


if __name__ == "__main__":
    main()

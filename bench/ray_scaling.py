"""Benchmark: Ray scaling (SPEC §11) — the inputs of the scaling model in docs/scaling.md.

Measured here, on private local Ray clusters (``RayBackend(num_cpus=n)``, token auth):

    batch               a large batch of mid-game strokes (post-break tables, random angles,
                        planner-like impulses): simulations per second in-process (one numba
                        thread) and on Ray with 1 and 2 CPUs; efficiency per CPU = Ray rate /
                        (CPUs × in-process rate).  Each Ray run is paired with an in-process
                        run just before it, so both see the same machine load; the figures
                        are medians of the per-pair ratios.  worker_busy_fraction: the share
                        of the wall time the workers spent inside the kernel (1 − orchestration
                        overhead, whatever the machine load); worker_stroke_time_vs_in_process:
                        a stroke's kernel time in a worker over its time in-process (> 1 when
                        the processes compete for the cores).
    overhead            on one worker: a batch of K strokes cut into chunks of 10 … 3000
                        strokes; the least-squares line T = a + chunks · t_task gives the
                        per-task overhead; the per-call fixed overhead t_call is the median
                        time of a one-stroke call (minus one stroke's simulation).
    plan                a depth-2 plan (``PlanConfig(depth=2)``, the robot reaching everywhere)
                        in-process and on Ray with 1 and 2 CPUs: seconds, simulations, the
                        time spent inside ``backend.run`` and the rest (the planner's own
                        serial work in the driver); identical plans are checked.

    last_level          the plan's last level settled node by node in-process (one thread):
                        each node's subtree CPU (prepare, simulate, judge, leaf values) and a
                        worker's per-group set-up — what ``RayBackend.map`` spreads.

Projected (not measured): ``projected.workers`` evaluates the model of docs/scaling.md for
W = 1 … 160 workers, a dedicated core each: the driver's own CPU in the Ray plan, its run
calls (root AAD and level 1) with the measured t_sim, t_task, t_call, and the last level's
groups list-scheduled on W workers from the measured per-node costs.  CPU seconds are not
inflated by the other processes on a shared machine; t_task and t_call are wall seconds
measured under that load (an upper bound).  ``workers_planner_free``: the plan's strokes
alone, as one level through ``run``.

Prints one JSON object.  Run: ``.venv/bin/python -m bench.ray_scaling [--strokes 40000]
[--repeats 3] [--skip-plan]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import numpy as np

from physics import DEFAULT_PARAMS, Table, break_stroke, rack, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game
from planner.search import PlanConfig, plan
from planner.search.expand import expand, prepare
from planner.search.finish import NodeGroup, Shared, cuts, settle_group
from planner.search.tree import Node, SearchContext
from workers import LocalBackend, RayBackend
from workers.ray_backend import DEFAULT_BATCH_SIZE, DEFAULT_MIN_BATCH, chunk_bounds

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit

TABLE = Table.preset("8ft")
TEMP_DIR = "/tmp/rp-bench"


def mid_game_batch(K: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Post-break tables (cue ball on) and K strokes: any angle, 0.1–0.6 N·s, no spin."""
    starts, s = [], 100
    while len(starts) < 8:
        state = rack(TABLE, seed=s)
        final = simulate(TABLE, state, break_stroke(TABLE, state)).final
        if final.has(0):
            starts.append(final.positions)
        s += 1
    rng = np.random.default_rng(seed)
    strokes = np.column_stack([rng.uniform(-np.pi, np.pi, K), rng.uniform(0.1, 0.6, K), np.zeros(K), np.zeros(K)])
    return np.stack(starts), rng.integers(0, len(starts), K), strokes


def timed(backend, batch) -> float:
    t = time.perf_counter()
    backend.run(TABLE, DEFAULT_PARAMS, *batch)
    return time.perf_counter() - t


def timed_cpu(backend, batch) -> tuple[float, float]:
    """(wall, CPU) seconds of one call; CPU of this process only."""
    t, c = time.perf_counter(), time.process_time()
    backend.run(TABLE, DEFAULT_PARAMS, *batch)
    return time.perf_counter() - t, time.process_time() - c


class TimedBackend:
    """Wraps a backend and adds up the time its ``run`` calls take (and, for a backend that
    maps planner work, its ``map`` calls: the planner then hands it the last level)."""

    def __init__(self, inner) -> None:
        self.inner, self.name, self.seconds, self.cpu, self.sizes = inner, inner.name, 0.0, 0.0, []
        self.map_seconds, self.map_cpu, self.map_parts = 0.0, 0.0, []
        if hasattr(inner, "map"):
            self.map, self.width = self._map, inner.width

    def _map(self, fn, shared, parts, check=None):
        t, c = time.perf_counter(), time.process_time()
        try:
            return self.inner.map(fn, shared, parts, check)
        finally:
            self.map_seconds += time.perf_counter() - t
            self.map_cpu += time.process_time() - c
            self.map_parts.append(len(parts))

    def run(self, table, params, starts, start_index, strokes, check=None):
        t, c = time.perf_counter(), time.process_time()
        try:
            return self.inner.run(table, params, starts, start_index, strokes, check)
        finally:
            self.seconds += time.perf_counter() - t
            self.cpu += time.process_time() - c
            self.sizes.append(len(strokes))

    def ready(self) -> bool:
        return self.inner.ready()

    def close(self) -> None:
        self.inner.close()


def plan_game():
    """A post-break table whose depth-2 tree (robot reaching everywhere) is paper-sized."""
    game = new_game(TABLE, 3)
    return apply_shot(game, simulate(TABLE, game.balls, break_stroke(TABLE, game.balls)))[0]


def measure_plan(backend, game, cfg) -> tuple[dict, object]:
    probe = TimedBackend(backend)
    t, c = time.perf_counter(), time.process_time()
    result = plan(game, cfg, probe)
    seconds, cpu = time.perf_counter() - t, time.process_time() - c
    sims = result.stats.simulations
    return {"seconds": seconds, "simulations": sims, "sims_per_s": sims / seconds, "backend_seconds": probe.seconds,
            "map_seconds": probe.map_seconds, "map_parts": probe.map_parts,
            "planner_seconds": seconds - probe.seconds - probe.map_seconds,
            "planner_cpu_seconds": cpu - probe.cpu - probe.map_cpu, "driver_cpu_in_map_seconds": probe.map_cpu,
            "backend_calls": probe.sizes}, result


def node_costs(game, cfg) -> dict:
    """The plan's last level settled node by node in this process (one thread): CPU seconds of
    each node's subtree, and of a worker's per-group set-up (an empty group)."""
    ctx = SearchContext(game, cfg, LocalBackend(), None)
    root = Node(game, (), True)
    prepare(ctx, root, root=True)
    level = [kid for kid in expand(ctx, [root], last=False) if not kid.game.over]
    shared = Shared(game, cfg)
    settle_group(shared, NodeGroup(((level[0].game, level[0].path, level[0].robot_turn),)), LocalBackend())  # warm
    c = time.process_time()
    for _ in range(5):
        settle_group(shared, NodeGroup(()), LocalBackend())
    setup = (time.process_time() - c) / 5
    costs = []
    for n in level:
        c = time.process_time()
        settle_group(shared, NodeGroup(((n.game, n.path, n.robot_turn),)), LocalBackend())
        costs.append(max(0.0, time.process_time() - c - setup))
    return {"nodes": len(level), "group_setup_s": setup, "node_cpu_s": costs, "total_cpu_s": sum(costs)}


def map_time(costs: list[float], setup: float, t_task: float, t_call: float, W: int) -> float:
    """The last level on W workers as ``planner.search.finish`` cuts it (``cuts``), each group
    going to the worker that is free first (list scheduling): the makespan, plus the call's
    fixed overhead."""
    free = [0.0] * W
    for a, b in pairwise(cuts(len(costs), W)):
        k = free.index(min(free))
        free[k] += setup + sum(costs[a:b]) + t_task
    return t_call + max(free)


def overhead_fit(backend, batch_size_list, K: int) -> dict:
    """T(b) for chunks of b strokes on one worker; per-task overhead from the fit."""
    batch = mid_game_batch(K, seed=7)
    backend.min_batch = 1
    rows = []
    for b in batch_size_list:
        backend.batch_size = b
        times = [timed(backend, batch) for _ in range(3)]
        rows.append((len(chunk_bounds(K, b, 1)), statistics.median(times)))
    chunks = np.array([r[0] for r in rows], float)
    secs = np.array([r[1] for r in rows])
    slope, intercept = np.polyfit(chunks, secs, 1)
    one = mid_game_batch(1, seed=8)
    call = statistics.median(timed(backend, one) for _ in range(30))
    backend.batch_size, backend.min_batch = DEFAULT_BATCH_SIZE, DEFAULT_MIN_BATCH
    return {"K": K, "by_batch_size": {str(b): {"chunks": int(c), "seconds": s} for b, (c, s) in
                                      zip(batch_size_list, rows, strict=True)},
            "per_task_s": float(slope), "fit_intercept_s": float(intercept), "one_stroke_call_s": call}


def project(t_sim: float, t_task: float, t_call: float, levels: list[int], planner_s: float,
            batch_size: int = DEFAULT_BATCH_SIZE, min_batch: int = DEFAULT_MIN_BATCH,
            workers=(1, 2, 4, 8, 16, 40, 80, 160)) -> dict:
    """docs/scaling.md: T_batch(K, W) = t_call + max(rounds · (chunk · t_sim + t_task),
    chunks · t_task) — the workers' rounds, or the driver handling every task (its bound, taking
    all of t_task as the driver's) — chunks from ``chunk_bounds``; T_plan = planner time + Σ
    over the tree's backend calls of T_batch."""
    out = {}
    for W in workers:
        batch_times = []
        for K in levels:
            bounds = chunk_bounds(K, batch_size, W, min_batch)
            rounds = -(-len(bounds) // W)
            chunk = max(e - s for s, e in bounds)
            batch_times.append(t_call + max(rounds * (chunk * t_sim + t_task), len(bounds) * t_task))
        sim_seconds = sum(levels) * t_sim
        t_batches = sum(batch_times)
        out[str(W)] = {"plan_s": planner_s + t_batches, "simulation_efficiency": sim_seconds / (W * t_batches),
                       "plan_speedup": (planner_s + sim_seconds) / (planner_s + t_batches)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strokes", type=int, default=40_000, help="strokes in the large batch")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-plan", action="store_true")
    args = ap.parse_args()
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    load_start = os.getloadavg()
    local = LocalBackend()
    batch = mid_game_batch(args.strokes)
    timed(local, mid_game_batch(10))  # compile / load the kernels
    game, cfg = plan_game(), PlanConfig(depth=2, seed=1, kinematic_mode="without-constraints")
    out = {"machine": {"cores": os.cpu_count(), "python": platform.python_version()},
           "batch": {"strokes": args.strokes, "batch_size": DEFAULT_BATCH_SIZE, "min_batch": DEFAULT_MIN_BATCH}}
    first = [timed_cpu(local, batch) for _ in range(args.repeats)]
    local_cpu = [c for _, c in first]
    out["batch"]["in_process_1_thread"] = {"sims_per_s": args.strokes / statistics.median(t for t, _ in first)}
    plans = {}
    if not args.skip_plan:
        plan(game, replace(cfg, depth=1), local)  # compile / load the planner's kernels
        plans["in_process"], reference = measure_plan(local, game, cfg)
    for n in (1, 2):
        start = time.perf_counter()
        backend = RayBackend(num_cpus=n, temp_dir=TEMP_DIR, auth_mode="token")
        startup = time.perf_counter() - start
        try:
            timed(backend, mid_game_batch(4 * n, seed=3))  # first call: object store, pool warm
            ratios, rates, busy, per_stroke, cpu_ratio = [], [], [], [], []
            for _ in range(args.repeats):
                t_local, c_local = timed_cpu(local, batch)
                local_cpu.append(c_local)
                before = backend.workers()
                t_ray = timed(backend, batch)
                after = backend.workers()
                worked = sum(w["busy_s"] for w in after) - sum(w["busy_s"] for w in before)
                cpu = sum(w["cpu_s"] for w in after) - sum(w["cpu_s"] for w in before)
                rates.append(args.strokes / t_ray)
                ratios.append(t_local / (n * t_ray))
                busy.append(worked / (n * t_ray))
                per_stroke.append(worked / t_local)
                cpu_ratio.append(cpu / c_local)
            out["batch"][f"ray_{n}_cpu"] = {
                "sims_per_s": statistics.median(rates), "efficiency_per_cpu": statistics.median(ratios),
                "worker_busy_fraction": statistics.median(busy),
                "worker_stroke_time_vs_in_process": statistics.median(per_stroke),
                "worker_stroke_cpu_vs_in_process": statistics.median(cpu_ratio), "cluster_start_s": startup,
            }
            if n == 1:
                out["overhead"] = overhead_fit(backend, [10, 30, 100, 300, 1000, 3000], 3000)
            if not args.skip_plan:
                plans[f"ray_{n}_cpu"], result = measure_plan(backend, game, cfg)
                plans[f"ray_{n}_cpu"]["identical"] = result.suggestions == reference.suggestions
        finally:
            backend.close()
    if plans:
        out["plan"] = {"depth": 2, "kinematics": "without-constraints", **plans}
        ref = plans["in_process"]
        for n in (1, 2):
            plans[f"ray_{n}_cpu"]["efficiency_per_cpu"] = ref["seconds"] / (n * plans[f"ray_{n}_cpu"]["seconds"])
    # Projections assume a dedicated core per worker and for the driver: the CPU times.
    t_sim = statistics.median(local_cpu) / args.strokes
    out["batch"]["in_process_1_thread"]["cpu_sims_per_s"] = 1.0 / t_sim
    ov = out["overhead"]
    t_call = max(0.0, ov["one_stroke_call_s"] - t_sim)
    # the measured plan's backend calls (its tree levels); without it, a paper-sized tree
    levels = [sum(plans["in_process"]["backend_calls"])] if plans else [110_000]
    out["projected"] = {
        "model_inputs": {"t_sim_s": t_sim, "t_task_s": ov["per_task_s"], "t_call_s": t_call, "levels": levels},
        "workers_planner_free": project(t_sim, ov["per_task_s"], t_call, levels, 0.0),
        "chunk_for_90pct_per_task": 9 * ov["per_task_s"] / t_sim,
        "chunk_for_90pct_one_round": 9 * (ov["per_task_s"] + t_call) / t_sim,
    }
    if plans:
        # The plan as the search runs it on Ray: the driver's own work and its run calls
        # (the root's AAD and level 1), then the last level mapped onto the workers.
        costs = node_costs(game, cfg)
        on_ray = plans["ray_2_cpu"]
        driver_s = on_ray["planner_cpu_seconds"] + on_ray["driver_cpu_in_map_seconds"]
        runs = project(t_sim, ov["per_task_s"], t_call, on_ray["backend_calls"], driver_s)
        out["last_level"] = dict(costs)
        out["last_level"]["node_cpu_s_quantiles"] = [float(np.quantile(costs["node_cpu_s"], q))
                                                     for q in (0.0, 0.5, 0.9, 0.99, 1.0)]
        out["projected"]["model_inputs"].update(driver_s=driver_s, run_calls=on_ray["backend_calls"],
                                                last_level_nodes=costs["nodes"],
                                                last_level_cpu_s=costs["total_cpu_s"],
                                                group_setup_s=costs["group_setup_s"])
        out["projected"]["workers"] = {
            W: {"plan_s": row["plan_s"] + map_time(costs["node_cpu_s"], costs["group_setup_s"], ov["per_task_s"],
                                                   t_call, int(W))}
            for W, row in runs.items()}
    out["machine"]["load_average"] = {"start": load_start[0], "end": os.getloadavg()[0]}
    emit(out, args)


if __name__ == "__main__":
    main()

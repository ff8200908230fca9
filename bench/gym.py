"""Benchmark the Gymnasium environment (planner/gym): environment steps per second of the
single ``EightBallEnv`` and of ``EightBallVectorEnv`` with K sub-environments (the agent's
K strokes in one ``simulate_batch`` call), with uniformly random actions.  A step is the
agent's stroke plus the opponent's turns that follow, so the opponent's decisions count.
Prints one JSON object:

    steps_per_s       {opponent: {"single": s⁻¹, "vector_K": s⁻¹}}  env steps (agent strokes)
                      per wall second, median of --repeats runs of --steps steps each
    strokes_per_step  {opponent: mean strokes (agent + opponent) per env step}
    config            the arguments, the reach, the machine's load before and after

Run: ``python -m bench.gym [--steps 300] [--vector 8] [--repeats 3] [--opponents random greedy model-human]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from planner.gym import EightBallEnv, EightBallVectorEnv


def single_rate(opponent: str, reach: str, steps: int, seed: int) -> tuple[float, float]:
    env = EightBallEnv(opponent=opponent, reach=reach)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    strokes = 0
    started = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, info = env.step(env.action_space.sample())
        strokes += 1 + info["opponent_strokes"]
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - started), strokes / steps


def vector_rate(opponent: str, reach: str, steps: int, k: int, seed: int) -> float:
    envs = EightBallVectorEnv(k, opponent=opponent, reach=reach)
    envs.action_space.seed(seed)
    envs.reset(seed=seed)
    rounds = max(1, steps // k)
    started = time.perf_counter()
    for _ in range(rounds):
        envs.step(envs.action_space.sample())
    return rounds * k / (time.perf_counter() - started)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300, help="env steps per run")
    ap.add_argument("--vector", type=int, default=8, help="K of the vectorised form")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--reach", default="without-repositioning")
    ap.add_argument("--opponents", nargs="+", default=["random", "greedy", "model-human"])
    args = ap.parse_args()
    load_before = os.getloadavg()
    single_rate("greedy", args.reach, 20, 0)  # compile and warm caches
    vector_rate("greedy", args.reach, 2 * args.vector, args.vector, 0)
    rates: dict[str, dict[str, float]] = {}
    per_step: dict[str, float] = {}
    for opp in args.opponents:
        singles, vectors, spr = [], [], []
        for r in range(args.repeats):
            rate, strokes = single_rate(opp, args.reach, args.steps, 100 + r)
            singles.append(rate)
            spr.append(strokes)
            vectors.append(vector_rate(opp, args.reach, args.steps, args.vector, 200 + r))
        rates[opp] = {"single": round(statistics.median(singles), 1),
                      f"vector_{args.vector}": round(statistics.median(vectors), 1)}
        per_step[opp] = round(float(np.mean(spr)), 2)
    print(json.dumps({
        "steps_per_s": rates, "strokes_per_step": per_step,
        "config": {**vars(args), "machine": platform.machine(), "cpus": os.cpu_count(),
                   "python": platform.python_version(), "load_before": [round(x, 2) for x in load_before],
                   "load_after": [round(x, 2) for x in os.getloadavg()]},
    }, indent=2))


if __name__ == "__main__":
    main()

"""Benchmark: the search tree's leaf evaluator (planner.shots.grid.best_shot, SPEC (24)/(25)).

A depth-2 tree has ~90 000 leaves, each valued by its best pot probability over every
target × pocket.  Positions: racks after a simulated break, then one random stroke
(``--states`` of them with the cue ball on the table), tiled to ``--leaves`` states; the
targets are the solids (a typical group).  Prints one JSON object:

    leaves                      states evaluated per call
    robot_s, human_s            median seconds per call: eq. (11) with the robot's σθ; fp(κh)
    robot_us_per_leaf, human_us_per_leaf
    ok_shots_per_leaf           feasible target × pocket shots per leaf (shot_grid)
    mean_best_robot             mean best Ps (a check figure: it changes only when the
                                geometry rules change)
    digest                      sha1 of both judges' values of every leaf (and the grid): a
                                pure speed change of the kernel leaves it unchanged

``--targets open`` plays every object ball but the 8 (the open table after a break, where
a leaf has 14 × 6 candidate shots; the planner's post-break trees), ``solids`` (default)
the seven solids.

Run: ``.venv/bin/python bench/leaves.py [--leaves 90000] [--repeat 7] [--targets open]``.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

import numpy as np

# bench/physics.py is named like the package: keep bench/ off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import CUE, SOLIDS, Stroke, Table, break_stroke, rack, simulate
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.human.model import HumanModel
from planner.shots.actions import best_probability
from planner.shots.grid import GridGeometry, shot_grid
from planner.shots.judge import Judge, JudgeKind

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


def positions(table: Table, n_states: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = []
    rack_seed = 0
    while len(out) < n_states:
        rack_seed += 1
        s = rack(table, rack_seed)
        broken = simulate(table, s, break_stroke(table, s)).final
        if not broken.has(CUE):
            continue
        shot = simulate(table, broken, Stroke(float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(0.1, 0.5)))).final
        if shot.has(CUE):
            out.append(shot.positions)
    return np.stack(out)


def timed(fn, repeat: int) -> float:
    fn()  # compile / warm
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--leaves", type=int, default=90_000)
    ap.add_argument("--states", type=int, default=200, help="distinct positions (tiled to --leaves)")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--targets", choices=("solids", "open"), default="solids")
    args = ap.parse_args()
    table = Table.preset("8ft")
    base = positions(table, args.states, args.seed)
    pos = np.ascontiguousarray(np.tile(base, (-(-args.leaves // len(base)), 1, 1))[: args.leaves])
    targets = SOLIDS if args.targets == "solids" else [b for b in range(1, 16) if b != 8]
    masks = np.full(len(pos), sum(1 << b for b in targets), np.int64)
    geom = GridGeometry.build(table)
    robot = Judge(JudgeKind.ROBOT, ROBOT_DEFAULT)
    human = Judge(JudgeKind.HUMAN, HUMAN_DEFAULT, HumanModel())
    robot_s = timed(lambda: best_probability(robot, geom, pos, masks), args.repeat)
    human_s = timed(lambda: best_probability(human, geom, pos, masks), args.repeat)
    grid = shot_grid(geom, base, masks[: len(base)])
    h = hashlib.sha1()
    for judge in (robot, human):
        h.update(best_probability(judge, geom, pos, masks).tobytes())
    for field in (grid.ok, grid.aim, grid.lo, grid.hi, grid.cut, grid.d1, grid.d2):
        h.update(np.ascontiguousarray(field).tobytes())
    emit({
        "leaves": len(pos),
        "robot_s": round(robot_s, 4),
        "human_s": round(human_s, 4),
        "robot_us_per_leaf": round(robot_s / len(pos) * 1e6, 3),
        "human_us_per_leaf": round(human_s / len(pos) * 1e6, 3),
        "ok_shots_per_leaf": round(float(grid.ok.sum()) / len(base), 2),
        "mean_best_robot": round(float(best_probability(robot, geom, base, masks[: len(base)]).mean()), 6),
        "digest": h.hexdigest(),
    }, args)


if __name__ == "__main__":
    main()

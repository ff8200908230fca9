"""``robopool demo``: a break and a few shots, printed."""

from __future__ import annotations

import argparse
import math

import numpy as np

from physics import CUE, Stroke, Table, break_stroke, rack, simulate
from services.commands.simulate import describe


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="simulate a break and a few shots and print what happened")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--shots", type=int, default=4)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    table = Table.preset("8ft")
    state = rack(table, seed=args.seed)
    rng = np.random.default_rng(args.seed)
    print(f"== break (rack seed {args.seed}) ==")
    result = simulate(table, state, break_stroke(table, state))
    print(describe(result, break_stroke(table, state)))
    state = result.final
    for n in range(args.shots):
        if not state.has(CUE):
            state = state.with_ball(CUE, (table.head_string_x / 2, table.width / 2))
        others = [b for b in state.on_table if b != CUE]
        if not others:
            break
        target = int(rng.choice(others))
        d = state.positions[target] - state.positions[CUE]
        stroke = Stroke(angle=math.atan2(d[1], d[0]), impulse=float(rng.uniform(0.1, 0.5)))
        print(f"\n== shot {n + 1}: straight at ball {target} ==")
        result = simulate(table, state, stroke)
        print(describe(result, stroke))
        state = result.final
    return 0

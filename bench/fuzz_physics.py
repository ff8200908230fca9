"""Fuzz the simulator: N random shots (random legal states, random strokes with spin) and
breaks, every invariant checked after every event inside the compiled loop.

    python bench/fuzz_physics.py --shots 1000000 --breaks 10000

Prints one JSON object with the count of each kind of failure (all must be 0).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from physics import Params, Table, TableState, break_stroke, rack, simulate_batch, validate_state  # noqa: E402
from physics.engine import V_ENERGY, V_NONFINITE, V_OUTSIDE, V_OVERLAP  # noqa: E402

TABLE = Table.preset("8ft")
R = Params().radius


def random_starts(rng: np.random.Generator, n_states: int) -> np.ndarray:
    """Random legal positions with 2–16 balls (rejection sampling, checked)."""
    starts = np.full((n_states, 16, 2), np.nan)
    for s in range(n_states):
        n = int(rng.integers(2, 17))
        ids = [0, *rng.choice(np.arange(1, 16), size=n - 1, replace=False)]
        pos = np.full((16, 2), np.nan)
        for ball in ids:
            for _ in range(200):
                pos[ball] = (rng.uniform(R, TABLE.length - R), rng.uniform(R, TABLE.width - R))
                try:
                    validate_state(TABLE, TableState(pos))
                    break
                except ValueError:
                    pos[ball] = np.nan
        starts[s] = pos
    return starts


def random_strokes(rng: np.random.Generator, k: int) -> np.ndarray:
    radius = 0.6 * np.sqrt(rng.uniform(0, 1, k))
    phase = rng.uniform(0, 2 * np.pi, k)
    return np.column_stack(
        [rng.uniform(-np.pi, np.pi, k), 0.002 + 1.99 * rng.uniform(0.0, 1.0, k) ** 1.5, radius * np.cos(phase), radius * np.sin(phase)]
    )


def tally(batch, counts: dict) -> None:
    v = batch.violations
    counts["overlap"] += int((v[:, V_OVERLAP] > 1e-9).sum())
    counts["outside"] += int((v[:, V_OUTSIDE] > 1e-9).sum())
    counts["energy_rise"] += int((v[:, V_ENERGY] > 1e-12).sum())
    counts["nonfinite"] += int((v[:, V_NONFINITE] > 0).sum())
    counts["event_cap"] += int(batch.capped.sum())
    counts["max_overlap_m"] = max(counts["max_overlap_m"], float(v[:, V_OVERLAP].max(initial=0)))
    counts["max_outside_m"] = max(counts["max_outside_m"], float(v[:, V_OUTSIDE].max(initial=0)))
    counts["max_events"] = max(counts["max_events"], int(batch.n_events.max(initial=0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--shots", type=int, default=100_000)
    ap.add_argument("--breaks", type=int, default=1_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    counts = dict(overlap=0, outside=0, energy_rise=0, nonfinite=0, event_cap=0, max_overlap_m=0.0, max_outside_m=0.0, max_events=0)
    t0 = time.perf_counter()
    chunk, per_state = 50_000, 50
    done = 0
    while done < args.shots:
        k = min(chunk, args.shots - done)
        starts = random_starts(rng, math.ceil(k / per_state))
        idx = rng.integers(0, starts.shape[0], k)
        tally(simulate_batch(TABLE, starts, random_strokes(rng, k), start_index=idx, check=True, threads=args.threads, validate=False), counts)
        done += k
    for b in range(args.breaks):
        state = rack(TABLE, seed=args.seed * 1_000_003 + b)
        base = break_stroke(TABLE, state).as_array()
        s = np.tile(base, (1, 1))
        s[0, 0] += rng.normal(0, 0.01)
        s[0, 1] *= rng.uniform(0.6, 1.4)
        s[0, 2:] = rng.uniform(-0.3, 0.3, 2)
        tally(simulate_batch(TABLE, state, s, check=True), counts)
    out = {
        "shots": args.shots,
        "breaks": args.breaks,
        "seed": args.seed,
        "failures": {k: counts[k] for k in ("overlap", "outside", "energy_rise", "nonfinite", "event_cap")},
        "max_overlap_m": counts["max_overlap_m"],
        "max_outside_m": counts["max_outside_m"],
        "max_events_in_a_shot": counts["max_events"],
        "seconds": round(time.perf_counter() - t0, 1),
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_version()}",
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

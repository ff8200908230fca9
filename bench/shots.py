"""Benchmark: candidate shots, their AAD and Ps on random table positions (SPEC §4, §5).

Positions: racks after a simulated break (``physics.rack`` + ``break_stroke``; a scratched
cue ball is put back at a random free spot), then for the mid-game set a random number
(0–9) of object balls taken off (the 8 stays).  Targets: every solid and stripe on the
table (an open table).  Per position, the median of ``--repeat`` timed runs; the figures
are medians over positions.  Prints one JSON object:

    states, balls_median            positions, object balls on the table
    candidates_per_state            target × pocket rows; searched: playable ones; open:
                                    non-empty simulated AAD
    candidates_us                   candidate_shots, µs per state
    geometric_aad_us                geometric_aad with throw, µs per state
    simulated_aad_ms                simulated_aad of every playable candidate, ms per state
    simulated_aad_sims, _calls      simulate_batch strokes / calls per state
    one_candidate_ms, _sims         simulated_aad of one open candidate alone, full table
    agreement_full                  share of searched candidates whose reduced-table AAD
                                    (the default) equals the full-table search (same
                                    empty flag, bounds within 2·tol)
    pot_set_ms, pot_set_sims_per_candidate
                                    pot_set_probability (robot noise) of the open candidates
    full_rack                       the same AAD figures on the positions right after the
                                    break (13–15 object balls)

With ``--calibration N`` also, for every open candidate of the first ``--calibration-states``
positions, the share of pots in N noisy executions (robot noise) against Ps (11) from the
AAD and Ps (10) over the pot set: the share of candidates off by more than 4 binomial
standard errors, the median and largest absolute error.

Run: ``.venv/bin/python -m bench.shots [--states 50] [--threads 1] [--calibration 1000]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from physics import (
    CUE,
    DEFAULT_PARAMS,
    SOLIDS,
    STRIPES,
    Table,
    TableState,
    break_stroke,
    rack,
    simulate,
    simulate_batch,
    validate_state,
)
from planner.game.skill import ROBOT_DEFAULT, noisy_strokes
from planner.shots.candidates import candidate_shots
from planner.shots.geometric_aad import AAD_TOL, geometric_aad
from planner.shots.pot_set import pot_set_probability
from planner.shots.simulated_aad import pot_mask, simulated_aad

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit


def after_break(table: Table, seed: int) -> TableState:
    """The table after a simulated break of rack ``seed``; the cue ball back on if it dropped."""
    start = rack(table, seed)
    state = simulate(table, start, break_stroke(table, start)).final
    rng = np.random.default_rng(seed)
    while not state.has(CUE):
        xy = (rng.uniform(0.1, table.length - 0.1), rng.uniform(0.1, table.width - 0.1))
        trial = state.with_ball(CUE, xy)
        try:
            validate_state(table, trial)
        except ValueError:
            continue
        state = trial
    return state


def mid_game(table: Table, seed: int) -> TableState:
    """``after_break`` with 0–9 random object balls (never the 8) taken off."""
    state = after_break(table, seed)
    rng = np.random.default_rng(10_000 + seed)
    balls = [b for b in (*SOLIDS, *STRIPES) if state.has(b)]
    for b in rng.permutation(balls)[: rng.integers(0, 10)]:
        state = state.with_ball(int(b), None)
    return state


def targets_of(state: TableState) -> list[int]:
    return [b for b in (*SOLIDS, *STRIPES) if state.has(b)]


def timed(repeat: int, fn, *args, **kwargs):
    """(median seconds over ``repeat`` runs of fn(*args, **kwargs), its result)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def aad_figures(table: Table, states: list[TableState], repeat: int, threads: int, detail: bool) -> dict:
    params = DEFAULT_PARAMS
    fig = {k: [] for k in ("cand_us", "geo_us", "aad_ms", "sims", "calls", "n", "searched", "open", "one_ms", "one_sims",
                           "set_ms", "set_sims")}
    agree = total = 0
    for state in states:
        targets = targets_of(state)
        dt, cands = timed(repeat, candidate_shots, table, state, targets, params)
        fig["cand_us"].append(1e6 * dt)
        dt, res = timed(repeat, simulated_aad, table, state, cands, params, threads=threads)
        fig["aad_ms"].append(1e3 * dt)
        dt, _ = timed(repeat, geometric_aad, table, cands, params, res.impulse)
        fig["geo_us"].append(1e6 * dt)
        fig["sims"].append(res.n_simulations)
        fig["calls"].append(res.n_calls)
        fig["n"].append(len(cands))
        fig["searched"].append(int(res.searched.sum()))
        fig["open"].append(int((~res.empty).sum()))
        if not detail:
            continue
        ref = simulated_aad(table, state, cands, params, reduce=False, threads=threads)
        s = res.searched
        same = (res.empty[s] == ref.empty[s]) & (
            res.empty[s]
            | ((np.abs(res.theta_l[s] - ref.theta_l[s]) <= 2 * AAD_TOL) & (np.abs(res.theta_u[s] - ref.theta_u[s]) <= 2 * AAD_TOL))
        )
        agree += int(same.sum())
        total += int(s.sum())
        open_rows = np.flatnonzero(~res.empty)
        if len(open_rows):
            k = np.array([open_rows[0]])
            dt, one = timed(repeat, simulated_aad, table, state, cands, params, rows=k, reduce=False, threads=threads)
            fig["one_ms"].append(1e3 * dt)
            fig["one_sims"].append(one.n_simulations)
            dt, pset = timed(1, pot_set_probability, table, state, cands, res, ROBOT_DEFAULT, params, threads=threads)
            fig["set_ms"].append(1e3 * dt)
            fig["set_sims"].append(pset.n_simulations / len(pset.rows))

    def med(key: str, digits: int = 3):
        return round(float(np.median(fig[key])), digits) if fig[key] else None

    out = {
        "candidates_per_state": med("n", 1),
        "searched_per_state": med("searched", 1),
        "open_per_state": med("open", 1),
        "candidates_us": med("cand_us", 1),
        "geometric_aad_us": med("geo_us", 1),
        "simulated_aad_ms": med("aad_ms"),
        "simulated_aad_ms_p90": round(float(np.percentile(fig["aad_ms"], 90)), 3),
        "simulated_aad_sims": med("sims", 1),
        "simulated_aad_calls": med("calls", 1),
    }
    if detail:
        out.update(
            {
                "one_candidate_ms": med("one_ms"),
                "one_candidate_sims": med("one_sims", 1),
                "agreement_full": round(agree / max(total, 1), 4),
                "pot_set_ms": med("set_ms", 1),
                "pot_set_sims_per_candidate": med("set_sims", 1),
            }
        )
    return out


def calibration(table: Table, states: list[TableState], n: int, threads: int) -> dict:
    """Ps (11) and Ps (10, pot set) against the share of pots in ``n`` noisy executions."""
    skill = ROBOT_DEFAULT
    rows = []
    for i, state in enumerate(states):
        cands = candidate_shots(table, state, targets_of(state))
        res = simulated_aad(table, state, cands, skill=skill, threads=threads)
        if not (~res.empty).any():
            continue
        pset = pot_set_probability(table, state, cands, res, skill, threads=threads)
        ps10 = dict(zip(pset.rows.tolist(), pset.probability(), strict=True))
        ps11 = res.pocket_probability(skill)
        rng = np.random.default_rng(i)
        for k in pset.rows:
            planned = np.tile([res.theta_m[k], res.impulse[k], 0.0, 0.0], (n, 1))
            executed = noisy_strokes(planned, skill, rng.standard_normal((n, 4)))
            batch = simulate_batch(table, state, executed, threads=threads)
            pots = pot_mask(batch, np.full(n, cands.ball[k]), np.full(n, cands.pocket[k]), np.full(n, cands.first_ball[k]))
            rows.append((ps11[k], ps10[int(k)], pots.mean()))
    arr = np.array(rows)
    out = {"candidates": len(arr), "strokes_each": n}
    for name, col in (("eq11", 0), ("pot_set", 1)):
        p, obs = arr[:, col], arr[:, 2]
        se = np.sqrt(np.maximum(p * (1 - p), 1.0 / n) / n)
        err = np.abs(obs - p)
        out[name] = {
            "share_off_4se": round(float(np.mean(err > 4 * se)), 4),
            "median_abs_error": round(float(np.median(err)), 4),
            "max_abs_error": round(float(err.max()), 4),
        }
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=50)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per state (the median counts)")
    ap.add_argument("--calibration", type=int, default=0, help="noisy executions per candidate (0: skip)")
    ap.add_argument("--calibration-states", type=int, default=20)
    args = ap.parse_args(argv)
    if args.states < 1 or args.repeat < 1:
        raise SystemExit("--states and --repeat must be ≥ 1")
    table = Table.preset("8ft")
    racks = [after_break(table, seed) for seed in range(args.states)]
    states = [mid_game(table, seed) for seed in range(args.states)]
    warm = states[0]  # compile and fill caches outside the timing
    warm_c = candidate_shots(table, warm, targets_of(warm))
    pot_set_probability(table, warm, warm_c, simulated_aad(table, warm, warm_c), ROBOT_DEFAULT)
    out = {
        "states": len(states),
        "threads": args.threads,
        "balls_median": float(np.median([sum(s.has(b) for b in range(1, 16)) for s in states])),
        **aad_figures(table, states, args.repeat, args.threads, detail=True),
        "full_rack": {
            "balls_median": float(np.median([sum(s.has(b) for b in range(1, 16)) for s in racks])),
            **aad_figures(table, racks, args.repeat, args.threads, detail=False),
        },
    }
    if args.calibration:
        out["calibration"] = calibration(table, states[: args.calibration_states], args.calibration, args.threads)
    emit(out, args)


if __name__ == "__main__":
    main()

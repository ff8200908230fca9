"""The planted-weakness screen (issues 26, 27): can a model of the human change the robot's
choice?  On mid-game tables the robot plans twice at depth 1 — believing the default
(geometric) human model, and believing a persona's ground truth (``planner.human.personas``;
default ``rail-shy``: pot chance halved with the cue ball within two ball diameters of a
cushion) — once per action set.  Printed per persona and action set: the share of
decisions that change, and the regret of the default belief's stroke under the persona's
truth (the persona tree's best Q minus its Q of that stroke; "absent" where the persona
tree's root, after halving, no longer holds the stroke).  With one persona the result has
the single-persona shape ({"actions": …}); with several, {"personas": {name: {"actions": …}}}.
With ``--fitted RUN`` it screens fig7p's arms instead (``screen_fitted``): the feature and the
geometric models fitted to each persona's strokes, against its truth ({…: {"fitted": …}}).

    python bench/weakness_screen.py [--states 200] [--mode with-repositioning] [--seed 1]
                                    [--personas rail-shy …] [--actions paper control]
                                    [--fitted docs/results/fig7p-run]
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from physics import CUE, Stroke, Table, break_stroke, rack, simulate
from planner.game.state import GameState, Group
from planner.human.fit import load_model
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS, persona_model
from planner.search import PlanConfig, plan
from workers import LocalBackend

TABLE = Table.preset("8ft")


def tables(n: int, seed: int) -> list[GameState]:
    """Broken racks after 1–3 random strokes, cue ball on the table, groups assigned, the
    robot (player 0) to move."""
    rng = np.random.default_rng(seed)
    out, k = [], 0
    while len(out) < n:
        start = rack(TABLE, seed * 100_000 + k)
        k += 1
        state = simulate(TABLE, start, break_stroke(TABLE, start)).final
        for _ in range(int(rng.integers(1, 4))):
            if not state.has(CUE):
                break
            state = simulate(TABLE, state, Stroke(float(rng.uniform(-np.pi, np.pi)),
                                                  float(rng.uniform(0.1, 0.5)))).final
        if state.has(CUE) and sum(state.has(b) for b in range(1, 8)) and sum(state.has(b) for b in range(9, 16)):
            out.append(GameState(balls=state, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False,
                                 strokes=5, is_break=False, winner=None, draw=False, table=TABLE))
    return out


def screen(games: list[GameState], mode: str, actions: str, backend, persona: str = "rail-shy") -> dict:
    plain = PlanConfig(depth=1, kinematic_mode=mode, actions=actions, suggestions=500)
    shy = replace(plain, human=persona_model(persona))
    changed, regrets, absent = 0, [], 0
    for i, game in enumerate(games):
        a = plan(game, replace(plain, seed=i), backend)
        b = plan(game, replace(shy, seed=i), backend)
        if a.foul or b.foul:
            continue
        changed += a.best.stroke != b.best.stroke
        q = [s.q for s in b.suggestions if s.stroke == a.best.stroke]
        if q:
            regrets.append(b.best.q - q[0])
        else:
            absent += 1
    n = len(regrets) + absent
    return {"decisions": n, "changed_share": round(changed / max(n, 1), 4),
            "regret_mean": round(statistics.fmean(regrets), 5) if regrets else None,
            "regret_max": round(max(regrets), 5) if regrets else None, "absent": absent}


def screen_fitted(games: list[GameState], mode: str, backend, persona: str, feature: HumanModel,
                  geometric: HumanModel) -> dict:
    """Fig. 7p's screen (issue 27, item 6): the robot (control, depth 1) believing the
    feature model fitted to the persona's strokes, the geometric model fitted to the same
    strokes, and the truth; the share of decisions the two fits decide differently, and
    each fit's regret under the truth (the truth tree's best Q minus its Q of the fit's
    stroke; "absent" where the truth tree's root no longer holds it)."""
    base = PlanConfig(depth=1, kinematic_mode=mode, actions="control", suggestions=500)
    beliefs = {"feature": feature, "geometric": geometric, "truth": persona_model(persona)}
    changed, regrets, absent = 0, {"feature": [], "geometric": []}, {"feature": 0, "geometric": 0}
    decisions = 0
    for i, game in enumerate(games):
        plans = {k: plan(game, replace(base, seed=i, human=h), backend) for k, h in beliefs.items()}
        if any(pl.foul for pl in plans.values()):
            continue
        decisions += 1
        changed += plans["feature"].best.stroke != plans["geometric"].best.stroke
        truth = plans["truth"]
        for k, mine in regrets.items():
            q = [s.q for s in truth.suggestions if s.stroke == plans[k].best.stroke]
            if q:
                mine.append(truth.best.q - q[0])
            else:
                absent[k] += 1
    return {"decisions": decisions, "changed_share": round(changed / max(decisions, 1), 4),
            **{f"regret_{k}": round(statistics.fmean(v), 5) if v else None for k, v in regrets.items()},
            **{f"absent_{k}": a for k, a in absent.items()}}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--mode", default="with-repositioning")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--personas", nargs="+", default=["rail-shy"], choices=PERSONAS)
    ap.add_argument("--actions", nargs="+", default=["paper", "control"], choices=["paper", "control"])
    ap.add_argument("--fitted", metavar="RUN", help="screen fig7p's arms instead: the fits RUN/<persona>/fit.json "
                                                     "and fit-geometric.json (bench/run-fig7-personas.sh)")
    args = ap.parse_args(argv)
    began = time.perf_counter()
    games = tables(args.states, args.seed)
    backend = LocalBackend(threads=2)
    out = {"command": "python bench/weakness_screen.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT,
                                    capture_output=True, text=True).stdout.strip(),
           "mode": args.mode, "states": len(games)}
    if args.fitted:
        run = Path(args.fitted)
        per = {name: {"fitted": screen_fitted(games, args.mode, backend, name, load_model(run / name / "fit.json"),
                                              load_model(run / name / "fit-geometric.json"))}
               for name in args.personas}
    else:
        per = {name: {"actions": {a: screen(games, args.mode, a, backend, name) for a in args.actions}}
               for name in args.personas}
    out.update(per[args.personas[0]] if len(per) == 1 else {"personas": per})
    out["seconds"] = round(time.perf_counter() - began, 1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

"""``robopool plan STATE.json``: the robot's stroke for a table state, and the suggestions."""

from __future__ import annotations

import argparse
import json
import math

from planner.human_model import HumanModel
from planner.search import OPPONENT_MODES, PlanConfig, PlanResult, plan
from services.io import game_from, load_json

KINEMATIC_MODES = ("without-repositioning", "with-repositioning", "without-constraints", "deceived")


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", default="local", choices=("local", "ray", "auto"),
                   help="where simulations run (auto: Ray when RAY_ADDRESS is set)")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the in-process backend")


def add_plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--depth", type=int, default=1, help="simulated levels (0, 1, 2, ...)")
    p.add_argument("--mode", default="minimax", choices=OPPONENT_MODES, help="opponent model")
    p.add_argument("--kinematics", default="without-repositioning", choices=KINEMATIC_MODES)
    p.add_argument("--budget", type=float, default=None, help="time budget, seconds (anytime)")
    p.add_argument("--samples", type=int, default=PlanConfig.samples, help="noisy samples per candidate")
    p.add_argument("--candidates", type=int, default=PlanConfig.candidates, help="pots kept per node")
    p.add_argument("--w", type=float, default=PlanConfig.w, help="weight of the game against balls")
    add_human_model_argument(p)


def add_human_model_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--human-model", metavar="MODEL",
                   help="the planner's model of the human: a model.json (or its folder) from `robopool fit`")


def human_model_arg(args: argparse.Namespace) -> HumanModel | None:
    """The HumanModel of --human-model, or None (the default model)."""
    if not args.human_model:
        return None
    from planner.human_fit import load_model  # lazily: it pulls in scipy

    return load_model(args.human_model)


def config_from(args: argparse.Namespace, seed: int, human: HumanModel | None = None) -> PlanConfig:
    """The PlanConfig of the plan arguments; ``human``: the planner's model of the human
    (None: the default; the commands read --human-model once, with ``human_model_arg``)."""
    return PlanConfig(depth=args.depth, opponent_mode=args.mode, kinematic_mode=args.kinematics, seed=seed,
                      time_budget=args.budget, samples=args.samples, candidates=args.candidates, w=args.w,
                      **({} if human is None else {"human": human}))


def backend_from(args: argparse.Namespace):
    from workers.select import make_backend

    return make_backend(args.backend, threads=args.threads)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan the robot's stroke for a table state")
    p.add_argument("state", help="JSON state file (see services/io.py)")
    p.add_argument("--seed", type=int, default=0, help="plan seed (same seed, same plan)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_plan_arguments(p)
    add_backend_arguments(p)
    p.set_defaults(func=run)


def describe(result: PlanResult) -> str:
    lines = []
    for i, s in enumerate(result.suggestions):
        what = f"ball {s.ball} → pocket {s.pocket}" if s.kind == "pot" else s.kind
        where = "" if s.placement is None else f"  from ({s.placement[0]:.3f}, {s.placement[1]:.3f})"
        lines.append(
            f"{'*' if i == 0 else ' '} {what:<22} angle {math.degrees(s.stroke.angle):8.3f}°  "
            f"impulse {s.stroke.impulse:.3f} N·s  Q {s.q:+.3f}  Ps {s.ps:.3f}{where}"
        )
    st = result.stats
    lines.append(f"depth {st.depth}: {st.nodes} nodes, {st.simulations} simulations, {st.seconds:.2f} s")
    if result.foul:
        lines.insert(0, "the robot cannot reach the cue ball: no stroke (foul)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    game = game_from(load_json(args.state))
    human = human_model_arg(args)
    backend = backend_from(args)
    try:
        result = plan(game, config_from(args, args.seed, human), backend)
    finally:
        backend.close()
    print(json.dumps(result.to_dict(), indent=2) if args.json else describe(result))
    return 0

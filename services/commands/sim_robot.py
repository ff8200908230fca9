"""``robopool sim-robot``: a simulated table, camera and robot that play one game against
the model human through the Zenoh bridge (services/sim_robot.py); prints the result."""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys

from physics import PRESETS
from planner.game.state import RulesConfig
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS
from services.commands.bridge import add_zenoh_arguments, zenoh_settings_from
from services.commands.plan import add_kinematic_mode_argument
from services.sim_robot import SimRobotConfig, run_game, summary


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sim-robot", help="a simulated robot and table playing one game through the bridge")
    p.add_argument("--table-id", default="default", help="the table whose bridge plans the robot's strokes")
    p.add_argument("--seed", type=int, default=1, help="rack and execution-noise seed")
    p.add_argument("--robot-player", type=int, default=0, choices=(0, 1), help="which player the robot is")
    p.add_argument("--breaker", type=int, default=0, choices=(0, 1), help="which player breaks")
    p.add_argument("--table", default="8ft", choices=sorted(PRESETS), help="table preset")
    p.add_argument("--stroke-cap", type=int, default=RulesConfig.stroke_cap, help="strokes before a draw")
    add_kinematic_mode_argument(p, "without-repositioning", help="how the robot's reach is enforced when it executes")
    p.add_argument("--gamma-h", type=float, help="the model human's γh")
    p.add_argument("--opponent", default="model-human", choices=("model-human", *PERSONAS),
                   help="who plays the human's turns: the model human, or a persona (human-like, rail-shy, ...)")
    p.add_argument("--stroke-timeout", type=float, default=120.0, help="s to wait for each of the bridge's strokes")
    p.add_argument("--connect-timeout", type=float, default=30.0, help="s to wait for the bridge to subscribe")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the model human's simulations")
    p.add_argument("--through-images", action="store_true",
                   help="the camera renders each table and publishes what perception/ reads in the frame")
    p.add_argument("--json", action="store_true", help="machine-readable result")
    add_zenoh_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from workers import LocalBackend

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    config = SimRobotConfig(
        table_id=args.table_id, seed=args.seed, robot_player=args.robot_player, breaker=args.breaker,
        preset=args.table, stroke_cap=args.stroke_cap, kinematic_mode=args.kinematic_mode,
        human=HumanModel() if args.gamma_h is None else HumanModel(gamma=args.gamma_h), opponent=args.opponent,
        stroke_timeout_s=args.stroke_timeout, connect_timeout_s=args.connect_timeout,
        through_images=args.through_images,
    )
    RulesConfig(stroke_cap=config.stroke_cap)  # a bad cap fails before the session opens
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # unwinds, so the session closes
    session = zenoh_settings_from(args).open()
    backend = LocalBackend(threads=args.threads)
    try:
        record = run_game(session, config, backend)
    except TimeoutError as err:
        print(f"robopool sim-robot: error: {err}", file=sys.stderr)
        return 1
    finally:
        session.close()
        backend.close()
    result = summary(record, config.robot_player)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        outcome = "a draw" if record.draw else f"player {record.winner} ({'robot' if result['robot_won'] else 'human'}) won"
        ok, n = result["robot_successful"]
        print(f"game {record.seed}: {outcome} after {len(record.strokes)} strokes; robot pots without foul {ok}/{n}")
    return 0

"""``robopool bridge``: the Zenoh bridge between the robot's perception and actuation and the
planner (services/bridge/).  Settings come from ROBOPOOL_BRIDGE_*, ROBOPOOL_ZENOH_* and
ROBOPOOL_API_TOKEN; the flags override them.  Runs until SIGTERM or SIGINT, then closes the
Zenoh session."""

from __future__ import annotations

import argparse
import logging
import signal
import threading

from services.bridge import Keys, make_planner, serve_bridge
from services.commands.plan import (
    add_kinematic_mode_argument,
    add_opponent_mode_argument,
    add_time_budget_argument,
)
from services.schemas import PlanOptions
from services.settings import IN_PROCESS, BridgeSettings, ZenohSettings
from workers import BACKENDS

OPTION_FLAGS = {"depth": "depth", "opponent_mode": "opponent_mode", "kinematic_mode": "kinematic_mode",
                "time_budget": "time_budget_s", "seed": "seed", "opponent_id": "opponent_id"}
TUNING_FLAGS = ("samples", "candidates", "intensities", "safeties", "placements", "w")


def add_zenoh_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("zenoh (default: ROBOPOOL_ZENOH_*)")
    g.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    g.add_argument("--listen", action="append", metavar="ENDPOINT", help="endpoint to listen on (repeatable)")
    g.add_argument("--zenoh-mode", choices=("peer", "client"), help="Zenoh session mode (default peer)")
    g.add_argument("--no-multicast", action="store_true", help="no multicast scouting: explicit endpoints only")


def zenoh_settings_from(args: argparse.Namespace) -> ZenohSettings:
    overrides: dict = {}
    if args.connect:
        overrides["connect"] = ",".join(args.connect)
    if args.listen:
        overrides["listen"] = ",".join(args.listen)
    if args.zenoh_mode:
        overrides["mode"] = args.zenoh_mode
    if args.no_multicast:
        overrides["multicast_scouting"] = False
    return ZenohSettings(**overrides)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bridge", help="the Zenoh bridge between the robot and the planner")
    p.add_argument("--table-id", help="the physical table: robopool/{table}/... (default 'default')")
    p.add_argument("--planner", help=f"'{IN_PROCESS}' (default) or the REST service's URL, e.g. http://127.0.0.1:8000")
    p.add_argument("--robot-player", type=int, choices=(0, 1), help="which player the robot is (default 0)")
    p.add_argument("--preset", help="table preset of states that name none (default 8ft)")
    g = p.add_argument_group("plan options of the robot's turns (default: ROBOPOOL_BRIDGE_OPTIONS)")
    g.add_argument("--depth", type=int)
    add_opponent_mode_argument(g, None)
    add_kinematic_mode_argument(g, None)
    add_time_budget_argument(g)
    g.add_argument("--seed", type=int, help="plan seed")
    g.add_argument("--opponent-id", help="whose fitted human model the REST service uses")
    t = p.add_argument_group("in-process planner tuning (default: the planner's)")
    t.add_argument("--samples", type=int)
    t.add_argument("--candidates", type=int)
    t.add_argument("--intensities", type=lambda v: tuple(float(x) for x in v.split(",")),
                   help="comma-separated factors of the default impulse")
    t.add_argument("--safeties", type=int)
    t.add_argument("--placements", type=int)
    t.add_argument("--w", type=float)
    p.add_argument("--backend", choices=BACKENDS, help="where in-process plans simulate")
    p.add_argument("--threads", type=int, help="numba threads of the in-process backend")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    add_zenoh_arguments(p)
    p.set_defaults(func=run)


def settings_from(args: argparse.Namespace) -> BridgeSettings:
    """The environment's settings with the command line's overrides."""
    env = BridgeSettings()
    overrides: dict = {k: getattr(args, a) for k, a in (
        ("table_id", "table_id"), ("planner", "planner"), ("robot_player", "robot_player"), ("preset", "preset"),
        ("backend", "backend"), ("threads", "threads")) if getattr(args, a) is not None}
    options = {field: getattr(args, flag) for flag, field in OPTION_FLAGS.items() if getattr(args, flag) is not None}
    overrides["options"] = PlanOptions.model_validate({**env.options.model_dump(), **options})
    tuning = {f: getattr(args, f) for f in TUNING_FLAGS if getattr(args, f) is not None}
    overrides["tuning"] = {**env.tuning.model_dump(exclude_none=True), **tuning}
    return BridgeSettings(**overrides)


def run(args: argparse.Namespace) -> int:
    from workers import make_backend

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    settings = settings_from(args)
    zenoh_settings = zenoh_settings_from(args)
    keys = Keys.of(settings.table_id)
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    backend = make_backend(settings.backend, threads=settings.threads) if settings.planner == IN_PROCESS else None
    try:
        planner = make_planner(settings, backend)
        session = zenoh_settings.open()
        try:
            print(f"robopool bridge: table {settings.table_id!r}, robot is player {settings.robot_player}, "
                  f"planner {settings.planner}; subscribed to {keys.state}, commands on {keys.stroke}, "
                  f"plans on {keys.plan}, events on {keys.events}", flush=True)
            serve_bridge(settings, session, planner, stop)
        finally:
            session.close()
    finally:
        if backend is not None:
            backend.close()
    print("robopool bridge: stopped", flush=True)
    return 0

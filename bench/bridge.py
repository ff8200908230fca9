"""Plan latency over Zenoh (issue 6): a bridge and a client, each on its own peer session
on loopback TCP in this process.

For post-break states: the plan seconds in-process (``planner.search.plan``), the round trip
of a plan query on ``robopool/{table}/planner/plan``, and the time from publishing a
perception state (robot to move) to receiving its StrokeCommand; the difference is what
the bridge and Zenoh add (JSON, validation, transport).  Also the round trip of a query that
is refused at once (malformed payload): transport and the error path alone.  The robot
reaches everywhere here (``without-constraints``), so every state gets a real search.
Prints JSON.  Usage: python bench/bridge.py [--states 5] [--repeats 3] [--default-config]
"""

from __future__ import annotations

import argparse
import logging
import platform
import socket
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game
from planner.search import PlanConfig, plan
from services import schemas as s
from services.bridge import (
    Bridge,
    InProcessPlanner,
    Keys,
    PerceptionState,
    StrokeCommand,
    ZenohSettings,
    decode,
    encode,
)
from services.convert import game_to_wire
from workers import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit

TINY = {"samples": 2, "candidates": 2, "intensities": (1.0,), "safeties": 1, "placements": 1}


def post_break_states(n: int):
    table = Table.preset("8ft")
    out, seed = [], 0
    while len(out) < n:
        seed += 1
        game = new_game(table, seed)
        game, _ = apply_shot(game, simulate(table, game.balls, break_stroke(table, game.balls)))
        if not game.over and not game.ball_in_hand:
            out.append(game.replace(to_move=0))
    return out


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--default-config", action="store_true", help="the planner's default knobs, not the tiny ones")
    args = ap.parse_args()
    logging.getLogger("robopool.bridge").setLevel(logging.ERROR)  # the refused queries are on purpose
    tuning = {} if args.default_config else TINY
    options = s.PlanOptions(depth=1, seed=0, time_budget_s=120.0, kinematic_mode="without-constraints")
    backend = LocalBackend()
    games = post_break_states(args.states)
    config = PlanConfig(depth=1, seed=0, time_budget=120.0, kinematic_mode="without-constraints", **tuning)
    plan(games[0], config, backend)  # compile / load the kernels

    port = free_port()
    keys = Keys.of("bench")
    server = ZenohSettings(listen=f"tcp/127.0.0.1:{port}", multicast_scouting=False).open()
    client = ZenohSettings(connect=f"tcp/127.0.0.1:{port}", listen="tcp/127.0.0.1:0", multicast_scouting=False).open()
    bridge = Bridge(server, keys, InProcessPlanner(backend, tuning=tuning), options).start()
    got: dict[int, float] = {}
    cond = threading.Condition()

    def on_command(sample) -> None:
        command = decode(StrokeCommand, sample.payload.to_bytes())
        with cond:
            got[command.state_seq] = time.perf_counter()
            cond.notify_all()

    sub = client.declare_subscriber(keys.stroke, on_command)
    camera = client.declare_publisher(keys.state)
    while not camera.matching_status.matching:
        time.sleep(0.01)
    direct, query, query_plan, stroke, refused = [], [], [], [], []
    seq = 0
    try:
        for game in games:
            wire = game_to_wire(game)
            payload = s.PlanRequest(table_id="bench", state=wire, options=options).model_dump_json().encode()
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                plan(game, config, backend)
                direct.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                reply = next(iter(client.get(keys.plan, payload=payload, timeout=300)))
                query.append(time.perf_counter() - t0)
                query_plan.append(s.PlanOut.model_validate_json(reply.ok.payload.to_bytes()).stats.seconds)
                t0 = time.perf_counter()
                camera.put(encode(PerceptionState(seq=seq, stamp=time.time(), state=wire.model_copy(
                    update={"strokes": seq + 1}))))  # a new state each time: no cached answer
                with cond:
                    cond.wait_for(lambda n=seq: n in got, timeout=300)
                stroke.append(got[seq] - t0)
                seq += 1
                t0 = time.perf_counter()
                next(iter(client.get(keys.plan, payload=b"{", timeout=30)))
                refused.append(time.perf_counter() - t0)
    finally:
        sub.undeclare()
        camera.undeclare()
        bridge.close()
        client.close()
        server.close()

    def ms(xs: list[float]) -> float:
        return round(1000 * statistics.median(xs), 2)

    emit({
        "machine": {"python": platform.python_version(), "cpus": __import__("os").cpu_count()},
        "config": "default" if args.default_config else "tiny (depth 1, 2 candidates, 2 samples)",
        "states": args.states, "repeats": args.repeats,
        "median_ms": {
            "plan_in_process": ms(direct),
            "plan_query_round_trip": ms(query),
            "plan_query_planner_seconds": ms(query_plan),
            "state_to_stroke_command": ms(stroke),
            "refused_query_round_trip": ms(refused),
        },
        "median_overhead_ms": {
            "query_minus_its_plan": ms([q - p for q, p in zip(query, query_plan, strict=True)]),
        },
    }, args)


if __name__ == "__main__":
    main()

"""The service under load: /healthz latency of a real ``robopool serve`` while two depth-2
plans run, with plans in worker processes (the default) and in threads of the API process.

Prints JSON: per mode, the probes' p50 / p99 / max in ms, how many plans were still running
at the end (both, or the figure is not "under load"), and the configuration.

    .venv/bin/python bench/service.py [--probes 300] [--modes processes threads]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game

TOKEN = "bench-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def open_table() -> dict:
    table = Table.preset("8ft")
    game = new_game(table, seed=4, breaker=0)
    game, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
    return {"table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in game.balls.to_dict().items()],
            "groups": [g.name.lower() for g in game.groups], "to_move": game.to_move,
            "ball_in_hand": game.ball_in_hand}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def measure(mode: str, probes: int, interval_s: float) -> dict:
    port = free_port()
    data = tempfile.mkdtemp(prefix="rp-bench-")
    env = os.environ | {"ROBOPOOL_API_TOKEN": TOKEN, "ROBOPOOL_PLAN_WORKERS": mode}
    proc = subprocess.Popen([sys.executable, "-m", "services.cli", "serve", "--port", str(port), "--data-dir", data,
                             "--log-level", "warning"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        with httpx.Client(base_url=url, timeout=120) as client:
            for _ in range(600):
                try:
                    if client.get("/readyz").status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.2)
            body = {"table_id": "bench", "state": open_table(),
                    "options": {"depth": 2, "time_budget_s": 300, "kinematic_mode": "without-constraints"}}
            warm = body | {"options": body["options"] | {"depth": 1, "time_budget_s": 10}}
            for _ in range(2):  # both workers up, kernels loaded
                client.post("/v1/plans", json=warm, headers=AUTH)
            ids = [client.post("/v1/plans", json=body | {"options": body["options"] | {"seed": s}},
                               headers=AUTH | {"Prefer": "respond-async"}).json()["plan_id"] for s in (1, 2)]
            while any(client.get(f"/v1/plans/{p}").json()["status"] != "running" for p in ids):
                time.sleep(0.05)
            time.sleep(0.5)  # into the search, past the set-up
            times = []
            for _ in range(probes):
                start = time.perf_counter()
                client.get("/healthz")
                times.append(time.perf_counter() - start)
                time.sleep(interval_s)
            running = sum(client.get(f"/v1/plans/{p}").json()["status"] == "running" for p in ids)
            for p in ids:
                client.delete(f"/v1/plans/{p}", headers=AUTH)
    finally:
        proc.terminate()
        proc.wait(60)
    ms = np.array(times) * 1000
    return {"mode": mode, "probes": probes, "p50_ms": round(float(np.percentile(ms, 50)), 2),
            "p99_ms": round(float(np.percentile(ms, 99)), 2), "max_ms": round(float(ms.max()), 2),
            "plans_running_at_end": running}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--probes", type=int, default=300)
    ap.add_argument("--interval", type=float, default=0.02, help="s between probes")
    ap.add_argument("--modes", nargs="+", default=["processes", "threads"], choices=["processes", "threads"])
    args = ap.parse_args()
    results = [measure(m, args.probes, args.interval) for m in args.modes]
    print(json.dumps({"config": {"probes": args.probes, "interval_s": args.interval, "plans": "2 × depth 2, "
                                 "without-constraints, max_concurrent_plans 2", "cpus": os.cpu_count(),
                                 "python": platform.python_version()},
                      "results": results}, indent=2))


if __name__ == "__main__":
    main()

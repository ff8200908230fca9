"""A real ``robopool serve`` stays responsive while it plans: two depth-2 plans run in the
worker processes, /healthz answers every probe of a bounded loop quickly (a generous bound
here; the measured p99 is bench/service.py's, in bench/RESULTS.md), the request id comes
back, the logs are JSON lines naming request and plan, and DELETE stops both plans."""

from __future__ import annotations

import json
import time
from pathlib import Path

import httpx
import pytest
from serve_helpers import AUTH, server

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game

PROBES = 100
GENEROUS_S = 2.0  # a probe far slower than this means the event loop waited for a plan
TABLE = Table.preset("8ft")


def open_table() -> dict:
    game = new_game(TABLE, seed=4, breaker=0)
    game, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
    return {"table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in game.balls.to_dict().items()],
            "groups": [g.name.lower() for g in game.groups], "to_move": game.to_move,
            "ball_in_hand": game.ball_in_hand}


@pytest.mark.slow
def test_healthz_answers_while_two_depth_2_plans_run_and_delete_cancels_them(tmp_path: Path) -> None:
    log = tmp_path / "server.log"
    body = {"table_id": "load", "state": open_table(),
            "options": {"depth": 2, "time_budget_s": 120, "kinematic_mode": "without-constraints"}}
    with server(tmp_path / "data", log, log_level="info") as (_, url), \
            httpx.Client(base_url=url, timeout=30) as client:
        warm = client.post("/v1/plans", json=body | {"options": body["options"] | {"depth": 0, "time_budget_s": 10}},
                           headers=AUTH)
        assert warm.status_code == 200, warm.text  # the workers are up, their kernels loaded
        plans = []
        for seed in (1, 2):
            resp = client.post("/v1/plans", headers=AUTH | {"Prefer": "respond-async"},
                               json=body | {"options": body["options"] | {"seed": seed}})
            assert resp.status_code == 202, resp.text
            plans.append(resp.json()["plan_id"])
        deadline = time.monotonic() + 60
        while any(client.get(f"/v1/plans/{p}").json()["status"] != "running" for p in plans):
            assert time.monotonic() < deadline, "the plans never started"
            time.sleep(0.05)

        times = []
        for k in range(PROBES):
            start = time.perf_counter()
            resp = client.get("/healthz", headers={"X-Request-ID": f"probe-{k}"})
            times.append(time.perf_counter() - start)
            assert resp.status_code == 200 and resp.headers["x-request-id"] == f"probe-{k}"
            time.sleep(0.01)
        assert [client.get(f"/v1/plans/{p}").status_code for p in plans] == [202, 202]  # still planning
        assert max(times) < GENEROUS_S, sorted(times)[-5:]

        for p in plans:
            resp = client.delete(f"/v1/plans/{p}", headers=AUTH)
            assert resp.status_code in (200, 202), resp.text
        deadline = time.monotonic() + 30
        while (states := [client.get(f"/v1/plans/{p}") for p in plans]) and any(r.status_code == 202 for r in states):
            assert time.monotonic() < deadline, "a cancelled plan kept running"
            time.sleep(0.05)
        assert [r.status_code for r in states] == [410, 410]
        assert all(r.json()["status"] == "cancelled" for r in states)
        assert client.delete(f"/v1/plans/{plans[0]}", headers=AUTH).status_code == 409  # finished already

    records = [json.loads(line) for line in log.read_text().splitlines() if line.startswith("{")]
    probe = next(r for r in records if r.get("request_id") == "probe-0")
    assert probe["logger"] == "robopool.access" and probe["status"] == 200 and probe["route"] == "/healthz"
    cancelled = [r for r in records if r["msg"] == "plan cancelled"]
    assert {r["plan_id"] for r in cancelled} == set(plans)
    created = [r for r in records if r.get("route") == "/v1/plans" and r.get("method") == "POST"]
    assert {r["plan_id"] for r in created} >= set(plans) and all(r["request_id"] for r in created)

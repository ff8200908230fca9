"""Plans over the REST API on the real app and the real planner: the answer is the planner's
own, deterministic and stored; quick plans answer 200, long ones 202 and a poll; bounded
concurrency answers 429 with Retry-After; the time budget bounds the depth; a plan left
running by a stopped process is reported failed."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from physics import Table, break_stroke, rack, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game
from planner.human.model import HumanModel
from planner.search import PlanConfig
from planner.search.breaks import break_for
from services import schemas as s
from services.app import create_app
from services.convert import game_from_wire
from services.plans import BACKEND_LOST, PlanRunner, compute_plan
from services.pool import ThreadExecutor
from services.settings import Settings
from workers import LocalBackend, RayBackendError

# A synchronous request waits this long past its budget: the first plans of a test run
# compile the planner's kernels (numba), slowly on a loaded machine.
COLD_START_S = 120.0
TOKEN = "plan-test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
TABLE = Table.preset("8ft")
FREE = {"kinematic_mode": "without-constraints"}  # the robot reaches everywhere: pots, not fouls
# A budget that never cuts the search, for tests that compare plans: the anytime planner
# returns a shallower plan when the clock runs out (a cold numba cache, a loaded machine).
UNHURRIED = {"time_budget_s": 300}


def after_break(seed: int = 4) -> dict:
    """The wire state after a real break (the next player to move)."""
    game = new_game(TABLE, seed=seed, breaker=0)
    game, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
    return {
        "table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in game.balls.to_dict().items()],
        "groups": [g.name.lower() for g in game.groups], "to_move": game.to_move, "ball_in_hand": game.ball_in_hand,
    }


STATE = after_break()


def plan_body(table_id: str = "t1", **options) -> dict:
    return {"table_id": table_id, "state": STATE, "options": FREE | options}


def make_client(tmp_path: Path, **overrides) -> TestClient:
    settings = {"data_dir": tmp_path / "data", "api_token": TOKEN, "plan_grace_s": COLD_START_S} | overrides
    return TestClient(create_app(Settings(**settings)))


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    with make_client(tmp_path_factory.mktemp("plans"), sync_plan_max_s=300) as c:
        yield c


class Gate:
    """Holds plans back until opened (the plan itself is the real one)."""

    def __init__(self, fail: bool = False, error: Exception | None = None) -> None:
        self.opened = threading.Event()
        self.entered = threading.Semaphore(0)
        self.fail = fail
        self.error = error

    def job(self, backend, stop, game, options, human):
        self.entered.release()
        assert self.opened.wait(60), "gate never opened"
        if self.error is not None:
            raise self.error
        if self.fail:
            raise RuntimeError("the planner broke")
        return compute_plan(game, options, human, backend, stop)


def gated(c: TestClient, gate: Gate, limit: int = 1, queue_limit: int = 0) -> None:
    """Plans in threads of this process, held by ``gate`` before they start."""
    app = c.app
    app.state.plans = PlanRunner(ThreadExecutor(LocalBackend(), limit), app.state.storage, app.state.metrics,
                                 app.state.events, queue_limit, job=gate.job)


def test_quick_plan_is_the_planners_own_answer(client: TestClient) -> None:
    resp = client.post("/v1/plans", json=plan_body(seed=3, **UNHURRIED), headers=AUTH)
    assert resp.status_code == 200, resp.text
    body = resp.json()
    request = s.PlanRequest.model_validate(plan_body(seed=3, **UNHURRIED), strict=False)
    direct = compute_plan(game_from_wire(request.state, "8ft"), request.options, HumanModel(), LocalBackend())
    assert body["status"] == "done" and body["table_id"] == "t1" and len(body["plan_id"]) == 32
    assert body["stroke"] == {"angle": direct.stroke.angle, "impulse": direct.stroke.impulse,
                              "side": direct.stroke.side, "top": direct.stroke.top}
    assert body["q"] == direct.q and body["ps"] == direct.ps
    assert body["target_ball"] == direct.ball and body["pocket"] == direct.pocket
    assert [sg["q"] for sg in body["suggestions"]] == [sg.q for sg in direct.suggestions]
    qs = [sg["q"] for sg in body["suggestions"]]
    assert qs == sorted(qs, reverse=True)
    chosen = {k: body[k] for k in ("stroke", "q", "ps", "kind", "target_ball", "pocket", "cue_ball")}
    assert body["suggestions"][0] == chosen
    assert body["stats"]["depth"] == direct.stats.depth == 1 and body["stats"]["simulations"] > 0
    assert body["state"]["table"] == "8ft" and body["options"]["seed"] == 3


def test_same_seed_same_plan_and_it_is_stored(client: TestClient) -> None:
    a = client.post("/v1/plans", json=plan_body("t2", seed=11, **UNHURRIED), headers=AUTH).json()
    b = client.post("/v1/plans", json=plan_body("t2", seed=11, **UNHURRIED), headers=AUTH).json()
    assert a["stats"]["depth"] == b["stats"]["depth"] == 1
    assert a["plan_id"] != b["plan_id"]
    assert (a["stroke"], a["q"], a["suggestions"]) == (b["stroke"], b["q"], b["suggestions"])
    assert client.get(f"/v1/plans/{a['plan_id']}").json() == a
    latest = client.get("/v1/tables/t2/suggestions").json()
    assert latest["plan_id"] == b["plan_id"] and latest["suggestions"] == b["suggestions"]
    assert latest["chosen"] == b["suggestions"][0]
    assert client.get("/v1/tables/nobody/suggestions").status_code == 404
    assert client.get("/v1/plans/" + "0" * 32).status_code == 404
    assert client.get("/v1/plans/not-an-id").status_code == 422


def test_the_break(client: TestClient) -> None:
    state = {"balls": [{"id": b, "x": x, "y": y} for b, (x, y) in rack(TABLE, seed=1).to_dict().items()],
             "is_break": True}
    body = client.post("/v1/plans", json={"state": state}, headers=AUTH).json()
    assert body["kind"] == "break" and body["table_id"] == "default"
    cfg = PlanConfig()  # the robot plays the break searched for its strength and reach, from its spot
    shot = break_for(TABLE, cfg.robot, cfg.profile)
    assert body["stroke"]["impulse"] == pytest.approx(shot.stroke.impulse)
    assert body["cue_ball"] == pytest.approx(list(shot.spot))


def test_the_break_with_the_cue_ball_in_hand(client: TestClient) -> None:
    """The breaker has ball in hand and the camera sees no cue ball: the plan says where to
    place it (behind the head string) and the break from there."""
    balls = {b: xy for b, xy in rack(TABLE, seed=1).to_dict().items() if b != 0}
    state = {"balls": [{"id": b, "x": x, "y": y} for b, (x, y) in balls.items()], "is_break": True,
             "ball_in_hand": True}
    resp = client.post("/v1/plans", json={"state": state}, headers=AUTH)
    assert resp.status_code == 200, resp.text
    body = resp.json()
    assert body["kind"] == "break" and body["cue_ball"][0] < TABLE.head_string_x


def test_time_budget_bounds_the_depth(client: TestClient) -> None:
    body = client.post("/v1/plans", json=plan_body(depth=3, time_budget_s=0.5), headers=AUTH).json()
    assert body["status"] == "done" and body["stats"]["depth"] < 3


@pytest.mark.parametrize(
    ("options", "loc"),
    [({"depth": 9}, ["body", "options", "depth"]), ({"opponent_mode": "psychic"}, ["body", "options", "opponent_mode"]),
     ({"time_budget_s": 0}, ["body", "options", "time_budget_s"]), ({"seed": -1}, ["body", "options", "seed"]),
     ({"kinematic_mode": "teleport"}, ["body", "options", "kinematic_mode"])],
)
def test_bad_options_are_422(client: TestClient, options: dict, loc: list) -> None:
    resp = client.post("/v1/plans", json=plan_body(**options), headers=AUTH)
    assert resp.status_code == 422 and resp.json()["detail"][0]["loc"] == loc


def test_bad_states_are_422_and_plans_need_the_token(client: TestClient) -> None:
    body = plan_body()
    body["state"] = STATE | {"groups": ["solids", "solids"]}
    assert client.post("/v1/plans", json=body, headers=AUTH).json()["detail"][0]["loc"] == ["body", "state", "groups"]
    body["state"] = STATE | {"balls": [*STATE["balls"], dict(STATE["balls"][1], id=STATE["balls"][1]["id"])]}
    assert client.post("/v1/plans", json=body, headers=AUTH).status_code == 422
    assert client.post("/v1/plans", json=plan_body()).status_code == 401


def test_long_plans_answer_202_and_are_polled(tmp_path: Path) -> None:
    with make_client(tmp_path, sync_plan_max_s=5) as c:
        gate = Gate()
        gated(c, gate, limit=2)
        resp = c.post("/v1/plans", json=plan_body(time_budget_s=20), headers=AUTH)
        assert resp.status_code == 202
        pending = resp.json()
        assert pending["status"] == "running" and resp.headers["location"] == f"/v1/plans/{pending['plan_id']}"
        assert int(resp.headers["retry-after"]) >= 1
        assert c.get(resp.headers["location"]).status_code == 202
        asked = c.post("/v1/plans", json=plan_body(time_budget_s=2), headers=AUTH | {"Prefer": "respond-async"})
        assert asked.status_code == 202  # a quick plan, but the client asked not to wait
        gate.opened.set()
        for location in (resp.headers["location"], asked.headers["location"]):
            deadline = time.monotonic() + 60
            while (poll := c.get(location)).status_code == 202 and time.monotonic() < deadline:
                time.sleep(0.05)
            assert poll.status_code == 200 and poll.json()["status"] == "done"


def test_a_quick_plan_that_overruns_answers_202(tmp_path: Path) -> None:
    with make_client(tmp_path, plan_grace_s=0.2) as c:
        gate = Gate()
        gated(c, gate)
        resp = c.post("/v1/plans", json=plan_body(time_budget_s=0.3), headers=AUTH)
        assert resp.status_code == 202 and resp.json()["status"] == "running"
        gate.opened.set()


def test_bounded_concurrency_429_with_retry_after(tmp_path: Path) -> None:
    with make_client(tmp_path) as c:
        gate = Gate()
        gated(c, gate, limit=2)
        answers: list = []
        workers = [threading.Thread(target=lambda: answers.append(c.post("/v1/plans", json=plan_body(), headers=AUTH)))
                   for _ in range(2)]
        for w in workers:
            w.start()
        for _ in workers:
            assert gate.entered.acquire(timeout=60)  # both slots taken
        busy = c.post("/v1/plans", json=plan_body(time_budget_s=4), headers=AUTH)
        assert busy.status_code == 429 and 1 <= int(busy.headers["retry-after"]) <= 10
        assert "2 plan slots and 0 queue places" in busy.json()["detail"]
        metrics = {f.name: f for f in text_string_to_metric_families(c.get("/metrics").text)}
        assert metrics["robopool_plans_in_flight"].samples[0].value == 2
        gate.opened.set()
        for w in workers:
            w.join(60)
        assert [a.status_code for a in answers] == [200, 200]
        assert c.post("/v1/plans", json=plan_body(), headers=AUTH).status_code == 200  # slots free again
        metrics = {f.name: f for f in text_string_to_metric_families(c.get("/metrics").text)}
        count = next(x.value for x in metrics["robopool_plan_duration_seconds"].samples if x.name.endswith("_count"))
        assert count == 3 and metrics["robopool_plans_in_flight"].samples[0].value == 0
        assert outcomes(c) == {"done": 3, "failed": 0, "cancelled": 0, "rejected": 1}
        depths = {x.labels["depth"] for x in metrics["robopool_plan_duration_seconds"].samples}
        assert depths == {str(s.PlanOptions().depth)}  # the requested depth labels the durations


def outcomes(c: TestClient) -> dict[str, float]:
    family = next(f for f in text_string_to_metric_families(c.get("/metrics").text) if f.name == "robopool_plans")
    return {x.labels["outcome"]: x.value for x in family.samples if x.name.endswith("_total")}


def test_a_failed_plan_is_stored_and_reported(tmp_path: Path) -> None:
    with make_client(tmp_path) as c:
        gate = Gate(fail=True)
        gate.opened.set()
        gated(c, gate)
        resp = c.post("/v1/plans", json=plan_body(), headers=AUTH)
        assert resp.status_code == 500 and resp.json()["status"] == "failed"
        assert "the planner broke" in resp.json()["error"]
        assert c.get(f"/v1/plans/{resp.json()['plan_id']}").status_code == 500
        assert outcomes(c)["failed"] == 1


def test_a_plan_whose_backend_is_lost_answers_503_with_retry_after(tmp_path: Path) -> None:
    """The error a Ray backend raises when its cluster goes (workers.RayBackendError, as in a
    plan worker's ThreadExecutor): the plan fails as lost to the backend — a retry is worth
    it, so 503 and Retry-After, on the POST and on every GET — never a 500."""
    with make_client(tmp_path) as c:
        gate = Gate(error=RayBackendError("the Ray cluster at 127.0.0.2:6390 is unreachable"))
        gate.opened.set()
        gated(c, gate)
        resp = c.post("/v1/plans", json=plan_body(), headers=AUTH)
        assert resp.status_code == 503 and int(resp.headers["retry-after"]) >= 1
        assert resp.json()["status"] == "failed"
        assert resp.json()["error"].startswith(BACKEND_LOST) and "127.0.0.2:6390" in resp.json()["error"]
        again = c.get(f"/v1/plans/{resp.json()['plan_id']}")
        assert again.status_code == 503 and again.json() == resp.json()
        assert outcomes(c)["failed"] == 1


def test_a_plan_left_running_is_failed_at_restart_and_plans_persist(tmp_path: Path) -> None:
    with make_client(tmp_path, shutdown_grace_s=0) as c:
        done = c.post("/v1/plans", json=plan_body("t9"), headers=AUTH).json()
        gate = Gate()
        gated(c, gate)
        stuck = c.post("/v1/plans", json=plan_body("t9"), headers=AUTH | {"Prefer": "respond-async"}).json()
        assert stuck["status"] == "running"
        c.app.state.plans.close(0)  # the shutdown the lifespan runs, with the plan still held
    gate.opened.set()
    with make_client(tmp_path) as c:
        lost = c.get(f"/v1/plans/{stuck['plan_id']}")
        assert lost.status_code == 500 and "interrupted" in lost.json()["error"]
        assert c.get(f"/v1/plans/{done['plan_id']}").json() == done
        assert c.get("/v1/tables/t9/suggestions").json()["plan_id"] == done["plan_id"]


def test_an_idempotency_key_plans_once_and_refuses_another_body(client: TestClient) -> None:
    key = AUTH | {"Idempotency-Key": "robot-7-turn-12"}
    first = client.post("/v1/plans", json=plan_body("idem", seed=5), headers=key)
    again = client.post("/v1/plans", json=plan_body("idem", seed=5), headers=key)  # a retried POST
    assert first.status_code == again.status_code == 200
    assert again.json() == first.json()  # the same plan, not a second one
    assert len(client.get("/v1/tables/idem/plans").json()) == 1
    other = client.post("/v1/plans", json=plan_body("idem", seed=6), headers=key)
    assert other.status_code == 409 and first.json()["plan_id"] in other.json()["detail"]
    assert client.post("/v1/plans", json=plan_body("idem", seed=5), headers=AUTH).json()["plan_id"] != \
        first.json()["plan_id"]  # without the key: a new plan


def test_a_bounded_queue_then_429_with_the_expected_wait_and_delete_of_a_queued_plan(tmp_path: Path) -> None:
    with make_client(tmp_path) as c:
        gate = Gate()
        gated(c, gate, limit=1, queue_limit=1)
        running = c.post("/v1/plans", json=plan_body("q"), headers=AUTH | {"Prefer": "respond-async"})
        assert gate.entered.acquire(timeout=60)
        queued = c.post("/v1/plans", json=plan_body("q"), headers=AUTH | {"Prefer": "respond-async"})
        assert running.status_code == queued.status_code == 202
        assert c.get(queued.headers["location"]).json()["status"] == "queued"
        full = c.post("/v1/plans", json=plan_body("q", time_budget_s=4), headers=AUTH)
        assert full.status_code == 429 and "1 plan slots and 1 queue places" in full.json()["detail"]
        assert 1 <= int(full.headers["retry-after"]) <= 10  # the running plan's expected end, not its budget alone
        gone = c.delete(queued.headers["location"], headers=AUTH)
        assert gone.status_code == 200 and gone.json()["status"] == "cancelled"
        assert c.get(queued.headers["location"]).status_code == 410
        assert c.delete(queued.headers["location"], headers=AUTH).status_code == 409
        assert c.delete("/v1/plans/" + "0" * 32, headers=AUTH).status_code == 404
        assert c.delete(queued.headers["location"]).status_code == 401
        assert outcomes(c)["cancelled"] == 1 and outcomes(c)["rejected"] == 1
        gate.opened.set()
        deadline = time.monotonic() + 60
        while (poll := c.get(running.headers["location"])).status_code == 202 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert poll.status_code == 200
        history = c.get("/v1/tables/q/plans").json()
        assert [p["status"] for p in history] == ["cancelled", "done"] and history[1]["kind"] is not None
        assert c.get("/v1/tables").json()[0]["table_id"] == "q"


def start_running(c: TestClient, body: dict, wait_s: float = 60.0) -> str:
    """Post ``body`` as an async plan and wait until it runs; its Location."""
    location = c.post("/v1/plans", json=body, headers=AUTH | {"Prefer": "respond-async"}).headers["location"]
    deadline = time.monotonic() + wait_s
    while c.get(location).json()["status"] != "running" and time.monotonic() < deadline:
        time.sleep(0.02)
    return location


def test_delete_stops_a_running_search(tmp_path: Path) -> None:
    with make_client(tmp_path, plan_workers="threads") as c:  # the real planner, in this process
        location = start_running(c, plan_body("stop", depth=3, time_budget_s=300))
        deadline = time.monotonic() + 60
        time.sleep(0.5)  # inside the search
        started = time.monotonic()
        stop = c.delete(location, headers=AUTH)
        while c.get(location).status_code == 202 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert stop.status_code in (200, 202) and c.get(location).json()["status"] == "cancelled"
        assert time.monotonic() - started < 30  # at its next chunk, not at the end of a depth-3 search


@pytest.mark.slow
def test_opponent_models_are_learnt_beside_the_plans_never_in_a_plan_slot(tmp_path: Path) -> None:
    """Worker processes, one plan slot, no queue, a long plan running: the opponent's model
    still updates at once (its own worker), and a plan naming the opponent is refused
    with 429 like any other, instead of waiting for the plan slot."""
    from api_client import observation

    with make_client(tmp_path, plan_workers="processes", max_concurrent_plans=1, max_queued_plans=0) as c:
        assert c.post("/v1/plans", json=plan_body("warm", depth=0), headers=AUTH).status_code == 200
        assert c.post("/v1/opponents/ann/observations", json=observation("o1"), headers=AUTH).status_code == 201
        assert c.get("/v1/opponents/ann").json()["source"] == "online"
        location = start_running(c, plan_body("long", depth=3, time_budget_s=120))
        deadline = time.monotonic() + 60
        assert c.post("/v1/opponents/ann/observations", json=observation("o2"), headers=AUTH).status_code == 201
        shown = c.get("/v1/opponents/ann").json()
        assert shown["source"] == "online" and shown["n_observations"] == 2
        assert c.get(location).json()["status"] == "running"  # the update did not wait for it
        named = c.post("/v1/plans", json=plan_body("named", depth=0, opponent_id="ann"), headers=AUTH)
        assert named.status_code == 429, named.text
        assert c.get(location).json()["status"] == "running"
        c.delete(location, headers=AUTH)
        while c.get(location).status_code == 202 and time.monotonic() < deadline + 60:
            time.sleep(0.05)
        assert c.get(location).json()["status"] == "cancelled"

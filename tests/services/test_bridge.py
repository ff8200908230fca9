"""The Zenoh bridge with real peer sessions on loopback (explicit tcp/127.0.0.1 endpoints,
multicast scouting off): plans over the queryable and strokes on the actuation key equal the
planner's own; malformed, invalid and stale messages are reported on the events key and the
bridge keeps working; the REST planner path plans on a real server.  (``robopool bridge`` as a
real process: test_sim_robot.py.)"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import uvicorn
from bridge_peers import (
    TINY_TUNING,
    WAIT_S,
    Collector,
    endpoint,
    free_port,
    loopback,
    session,
    wait_matching,
    warm_kernels,
)
from human_games import human_like_observations

from planner.human.model import HumanModel
from planner.search import PlanConfig, PlanResult, plan
from services import schemas as s
from services.app import create_app
from services.bridge import (
    Bridge,
    BridgeErrorsOut,
    BridgeEvent,
    BridgeSettings,
    InProcessPlanner,
    Keys,
    PlanFailed,
    RestPlanner,
    StrokeCommand,
)
from services.convert import human_model_out
from services.io import game_from_file
from services.online import update_job
from services.settings import Settings
from services.sim_robot import SimRobotConfig, run_game
from workers import LocalBackend

ROOT = Path(__file__).resolve().parents[2]
TABLE_ID = "t1"
BALLS = {0: (0.30, 0.56), 1: (1.40, 0.35), 9: (1.60, 0.80), 8: (1.90, 0.55)}
OPTIONS = s.PlanOptions(depth=1, seed=7, time_budget_s=120.0)  # depth 1 always completes: a cut level would change the plan
STATE_KINDS = ("state_accepted", "state_rejected", "game_over")
TOKEN = "bridge-test-token"


def state(to_move: int = 0, balls: dict = BALLS, **game: Any) -> dict:
    """A wire game state (the REST API's schema)."""
    return {"table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in balls.items()],
            "groups": ["open", "open"], "to_move": to_move, **game}


def perception(seq: int, stamp: float, **state_args: Any) -> bytes:
    return json.dumps({"seq": seq, "stamp": stamp, "state": state(**state_args)}).encode()


def expected(options: s.PlanOptions, to_move: int = 0, tuning: dict = TINY_TUNING) -> PlanResult:
    """The planner's own plan for ``state(to_move)``, built without the wire schemas."""
    game = game_from_file({"table": "8ft", "balls": {str(b): list(xy) for b, xy in BALLS.items()}, "to_move": to_move})
    config = PlanConfig(depth=options.depth, opponent_mode=options.opponent_mode, kinematic_mode=options.kinematic_mode,
                        seed=options.seed, time_budget=options.time_budget_s, **tuning)
    return plan(game, config, LocalBackend())


def assert_same_plan(got: s.PlanOut, want: PlanResult) -> None:
    assert not want.foul and len(want.suggestions) >= 3  # the robot reaches: a real choice to compare
    assert got.foul == want.foul
    assert len(got.suggestions) == len(want.suggestions)
    for g, w in zip(got.suggestions, want.suggestions, strict=True):
        assert (g.stroke.angle, g.stroke.impulse, g.stroke.side, g.stroke.top) == tuple(w.stroke.as_array())
        assert (g.q, g.ps, g.kind, g.target_ball, g.pocket) == (w.q, w.ps, w.kind, w.ball, w.pocket)
        assert g.cue_ball == (None if w.placement is None else list(w.placement))
    assert got.stroke == got.suggestions[0].stroke
    st = want.stats
    assert (got.stats.depth, got.stats.nodes, got.stats.simulations) == (st.depth, st.nodes, st.simulations)


@pytest.fixture(scope="module", autouse=True)
def _warm() -> None:
    warm_kernels()


@dataclass
class Rig:
    """A bridge on its own session and a client session connected to it."""

    bridge: Bridge
    client: Any
    keys: Keys
    events: Collector[BridgeEvent]
    strokes: Collector[StrokeCommand]
    camera: Any  # publisher on the perception key

    def query(self, payload: bytes) -> tuple[bytes | None, bytes | None]:
        """One plan query: (ok payload, error payload)."""
        replies = list(self.client.get(self.keys.plan, payload=payload, timeout=WAIT_S))
        assert len(replies) == 1, f"expected one reply, got {len(replies)}"
        r = replies[0]
        return (r.ok.payload.to_bytes(), None) if r.ok is not None else (None, r.err.payload.to_bytes())

    def send(self, payload: bytes) -> BridgeEvent:
        """Publish one perception message; its event (every message gets exactly one)."""
        n = len([e for e in self.events.snapshot() if e.kind in STATE_KINDS])
        self.camera.put(payload)
        return self.events.wait_for(lambda e: e.kind in STATE_KINDS, nth=n)


@contextmanager
def rig(planner: Any, options: s.PlanOptions = OPTIONS, **bridge_args: Any) -> Iterator[Rig]:
    port = free_port()
    keys = Keys.of(TABLE_ID)
    with session(loopback(endpoint(port))) as z:
        bridge = Bridge(z, keys, planner, options, **bridge_args).start()
        try:
            with session(loopback(connect=(endpoint(port),))) as client:
                events = Collector(client, keys.events, BridgeEvent)
                strokes = Collector(client, keys.stroke, StrokeCommand)
                camera = client.declare_publisher(keys.state)
                wait_matching(camera)
                yield Rig(bridge, client, keys, events, strokes, camera)
        finally:
            bridge.close()


@pytest.fixture
def local() -> Iterator[Rig]:
    with rig(InProcessPlanner(LocalBackend(), tuning=TINY_TUNING)) as r:
        yield r


def test_queryable_plan_equals_the_planners_plan(local: Rig) -> None:
    request = {"state": state(), "options": OPTIONS.model_dump()}
    ok, err = local.query(json.dumps(request).encode())
    assert err is None, err
    got = s.PlanOut.model_validate_json(ok)
    assert got.table_id == TABLE_ID  # the bridge's table when the request names none
    assert_same_plan(got, expected(OPTIONS))
    event = local.events.wait_for(lambda e: e.kind == "query_answered")
    assert event.plan_id == got.plan_id and event.seconds > 0


def test_robot_turn_publishes_the_planned_stroke_once_per_state(local: Rig) -> None:
    now = time.time()
    assert local.send(perception(0, now)).kind == "state_accepted"
    first = local.strokes.wait_for(lambda c: c.state_seq == 0)
    assert first.table_id == TABLE_ID and first.plan.state.to_move == 0
    assert_same_plan(first.plan, expected(OPTIONS))
    # the camera sees the same table again: the same plan, answering the new message
    local.send(perception(1, now + 1))
    again = local.strokes.wait_for(lambda c: c.state_seq == 1)
    assert again.plan == first.plan and again.seq == first.seq + 1
    # the human's turn and the end of the game: nothing to execute
    assert "nothing to plan" in local.send(perception(2, now + 2, to_move=1)).message
    over = json.dumps({"seq": 3, "stamp": now + 3, "over": {"winner": 1, "strokes": 9}}).encode()
    assert local.send(over).kind == "game_over"
    published = local.events.wait_for(lambda e: e.kind == "stroke_published", nth=1)
    assert "same state" in published.message
    assert [c.state_seq for c in local.strokes.snapshot()] == [0, 1]


def test_malformed_invalid_and_stale_messages_are_reported_and_the_bridge_keeps_running(local: Rig) -> None:
    now = time.time()
    overlapping = {**BALLS, 9: (BALLS[1][0] + 0.03, BALLS[1][1])}  # entry 2 of the list
    cases = [
        (b"{not json", "json_invalid", []),
        (b"[1, 2]", "model_type", []),
        (json.dumps({"seq": 1, "state": state(1)}).encode(), "missing", ["stamp"]),
        (json.dumps({"seq": 1, "stamp": now, "state": state(1), "over": {"draw": True, "strokes": 3}}).encode(),
         "state_or_over", []),
        (perception(1, now, to_move=1, balls=overlapping), "value_error", ["state", "balls", 2]),
        (perception(1, now, to_move=2), "literal_error", ["state", "to_move"]),
        (json.dumps({"seq": 1, "stamp": now, "state": state(1), "extra": 1}).encode(), "extra_forbidden", ["extra"]),
    ]
    for payload, error_type, loc in cases:
        event = local.send(payload)
        assert event.kind == "state_rejected", (payload, event)
        assert event.errors[0].type == error_type and event.errors[0].loc == loc, (payload, event.errors)

    assert local.send(perception(5, now, to_move=1)).kind == "state_accepted"
    for payload, loc in [
        (perception(3, now + 1, to_move=1), ["seq"]),  # an older number
        (perception(5, now + 1, to_move=1), ["seq"]),  # the same number again
        (perception(6, now - 1, to_move=1), ["stamp"]),  # seen before the last accepted
    ]:
        event = local.send(payload)
        assert event.kind == "state_rejected" and event.errors[0].type == "stale" and event.errors[0].loc == loc
    assert local.send(perception(0, now + 2, to_move=1)).kind == "state_accepted"  # a restarted camera
    assert local.send(perception(0, now + 2, to_move=1)).kind == "state_rejected"  # ... only once

    # still planning: a robot turn gets its stroke, a query its plan
    assert local.send(perception(1, now + 3)).kind == "state_accepted"
    assert local.strokes.wait_for(lambda c: c.state_seq == 1).plan.stroke is not None
    ok, err = local.query(json.dumps({"state": state(), "options": OPTIONS.model_dump()}).encode())
    assert err is None and s.PlanOut.model_validate_json(ok).stats.depth == 1


def test_bad_plan_queries_get_error_replies_naming_the_field(local: Rig) -> None:
    off_table = {**BALLS, 9: (-0.2, 0.5)}
    cases = [
        (b"", "json_invalid", []),
        (json.dumps({"state": state(), "options": {"depth": 9}}).encode(), "less_than_equal", ["options", "depth"]),
        (json.dumps({"table_id": "other", "state": state()}).encode(), "value_error", ["table_id"]),
        (json.dumps({"state": state(balls=off_table)}).encode(), "value_error", ["state", "balls", 2]),
    ]
    for payload, error_type, loc in cases:
        ok, err = local.query(payload)
        assert ok is None
        detail = BridgeErrorsOut.model_validate_json(err).detail
        assert (detail[0].type, detail[0].loc) == (error_type, loc), (payload, detail)
    rejected = local.events.wait_for(lambda e: e.kind == "query_rejected", nth=len(cases) - 1)
    assert rejected.errors[0].loc == ["state", "balls", 2]
    ok, err = local.query(json.dumps({"table_id": TABLE_ID, "state": state()}).encode())
    assert err is None and s.PlanOut.model_validate_json(ok).plan_id


@pytest.fixture(scope="module")
def rest_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """The real REST service under uvicorn on a free loopback port, in a thread."""
    settings = Settings(data_dir=tmp_path_factory.mktemp("bridge-rest"), api_token=TOKEN)
    srv = uvicorn.Server(uvicorn.Config(create_app(settings), host="127.0.0.1", port=0, log_level="warning"))
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + WAIT_S
    while not srv.started and time.monotonic() < deadline:
        thread.join(0.05)
    assert srv.started, "uvicorn did not start"
    yield f"http://127.0.0.1:{srv.servers[0].sockets[0].getsockname()[1]}"
    srv.should_exit = True
    thread.join(30)


def test_rest_planner_plans_on_the_service_and_the_service_stores_the_plan(rest_server: str) -> None:
    import httpx

    options = s.PlanOptions(depth=0, seed=3, time_budget_s=10.0)
    with rig(RestPlanner(rest_server, TOKEN), options=options) as r:
        r.send(perception(0, time.time()))
        command = r.strokes.wait_for(lambda c: c.state_seq == 0)
    assert_same_plan(command.plan, expected(options, tuning={}))  # the service plans with the defaults
    latest = httpx.get(f"{rest_server}/v1/tables/{TABLE_ID}/suggestions", timeout=10).json()
    assert latest["plan_id"] == command.plan.plan_id

    request = s.PlanRequest(table_id=TABLE_ID, state=s.GameStateIn.model_validate(state()), options=options)
    with pytest.raises(PlanFailed) as denied:
        RestPlanner(rest_server, "not-the-token")(request)
    assert denied.value.reason == "failed" and "401" in denied.value.errors[0].msg
    overlapping = s.GameStateIn.model_validate(state(balls={**BALLS, 9: (0.31, 0.56)}))
    with pytest.raises(PlanFailed) as invalid:
        RestPlanner(rest_server, TOKEN)(request.model_copy(update={"state": overlapping}))
    assert invalid.value.reason == "invalid" and invalid.value.errors[0].loc == ["state", "balls", 2]


def test_settings_come_from_the_environment_and_name_bad_fields(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROBOPOOL_BRIDGE_PLANNER", "http://api:8000/")
    monkeypatch.setenv("ROBOPOOL_BRIDGE_TABLE", "robot-2")
    monkeypatch.setenv("ROBOPOOL_BRIDGE_OPTIONS", '{"depth": 2, "opponent_mode": "predictive"}')
    monkeypatch.setenv("ROBOPOOL_API_TOKEN", "secret")
    settings = BridgeSettings()
    assert (settings.planner, settings.table_id, settings.options.depth) == ("http://api:8000", "robot-2", 2)
    monkeypatch.setenv("ROBOPOOL_BRIDGE_TABLE_ID", "robot-3")  # the name of the REST API's field wins
    assert BridgeSettings().table_id == "robot-3"
    assert settings.api_token.get_secret_value() == "secret"
    for field, value in [("planner", "ftp://x"), ("table_id", "a/b"), ("robot_player", 2), ("preset", "6ft")]:
        with pytest.raises(ValueError, match=field):
            BridgeSettings(**{field: value})
    with pytest.raises(ValueError, match="table id"):
        Keys.of("robopool/*")


# ---------------------------------------------------------------- the human's strokes


@pytest.fixture(scope="module")
def seen_strokes() -> list[s.ObservationIn]:
    """A few strokes of a human-like player, as a camera reports them."""
    return human_like_observations(HumanModel(), 3, LocalBackend(), prefix="bridge")


def observe(r: Rig, payload: bytes) -> BridgeEvent:
    """Publish one observation; its event (every observation gets exactly one)."""
    kinds = ("observation_recorded", "observation_rejected", "observation_ignored")
    n = len([e for e in r.events.snapshot() if e.kind in kinds])
    r.client.put(r.keys.observation, payload)
    return r.events.wait_for(lambda e: e.kind in kinds, nth=n)


def test_an_in_process_bridge_learns_its_opponent_from_the_strokes_the_camera_reports(
        seen_strokes: list[s.ObservationIn]) -> None:
    pot = next(o for o in seen_strokes if o.target_ball is not None)
    options = OPTIONS.model_copy(update={"opponent_id": "person"})
    planner = InProcessPlanner(LocalBackend(), tuning=TINY_TUNING)
    with rig(planner, options=options) as r:
        before, _ = r.query(json.dumps({"state": state(), "options": options.model_dump()}).encode())
        assert s.PlanOut.model_validate_json(before).opponent_model.source == "default"
        for _ in range(2):  # the camera repeats itself: recorded once
            assert observe(r, pot.model_dump_json().encode()).kind == "observation_recorded"
        bad = json.loads(pot.model_dump_json()) | {"pocket": 9}
        rejected = observe(r, json.dumps(bad).encode())
        assert rejected.kind == "observation_rejected" and rejected.errors[0].loc == ["pocket"]
        after, _ = r.query(json.dumps({"state": state(), "options": options.model_dump()}).encode())
    used = s.PlanOut.model_validate_json(after).opponent_model
    assert (used.opponent_id, used.source, used.n_observations, used.n_pots) == ("person", "online", 1, 1)
    direct = update_job(LocalBackend(), None, None, [pot.model_dump(mode="json")], "8ft").model()
    assert used.model == human_model_out(direct)


def test_a_bridge_without_an_opponent_ignores_the_strokes(local: Rig, seen_strokes: list[s.ObservationIn]) -> None:
    assert observe(local, seen_strokes[0].model_dump_json().encode()).kind == "observation_ignored"


def test_a_bridge_game_leaves_observations_and_the_next_plan_uses_the_online_model(rest_server: str) -> None:
    import httpx

    options = s.PlanOptions(depth=0, seed=3, time_budget_s=10.0, opponent_id="sim-person")
    config = SimRobotConfig(table_id=TABLE_ID, seed=5, stroke_cap=16, kinematic_mode="without-constraints")
    with rig(RestPlanner(rest_server, TOKEN), options=options) as r:
        record = run_game(r.client, config, LocalBackend())
        human = [t for t in record.strokes if t.player != config.robot_player and t.number > 0 and t.planned]
        assert human, "the human never played"
        recorded = r.events.wait_for(lambda e: e.kind == "observation_recorded", nth=len(human) - 1)
        assert recorded.message.startswith(f"observation {TABLE_ID}-game5-")
        assert not [e for e in r.events.snapshot() if e.kind == "observation_rejected"]
    with httpx.Client(base_url=rest_server, timeout=120) as client:
        shown = client.get("/v1/opponents/sim-person").json()
        assert shown["source"] == "online" and shown["n_observations"] == len(human)
        assert shown["n_pots"] == sum(t.ball is not None for t in human)
        history = client.get(f"/v1/tables/{TABLE_ID}/plans", params={"limit": 200}).json()
        game_plans = [client.get(f"/v1/plans/{p['plan_id']}").json() for p in reversed(history)
                      if p["options"].get("opponent_id") == "sim-person"]
        seen = [p["opponent_model"]["n_observations"] for p in game_plans]
        assert seen == sorted(seen) and seen[-1] > 0  # the robot's plans learnt as the game went on
        assert {p["opponent_model"]["source"] for p in game_plans if p["opponent_model"]["n_observations"]} == {"online"}
        body = {"table_id": TABLE_ID, "state": state(), "options": options.model_dump()}
        nxt = client.post("/v1/plans", json=body, headers={"Authorization": f"Bearer {TOKEN}"}).json()
    assert nxt["opponent_model"] == {"opponent_id": "sim-person", "source": "online", "n_observations": len(human),
                                     "n_pots": shown["n_pots"], "model": shown["model"]}


def test_close_while_the_camera_still_publishes_never_raises():
    """A camera that keeps publishing while the bridge closes: each message's event is a
    put on the events publisher from Zenoh's callback thread, racing the undeclare (Zenoh
    answers "Already borrowed" to an undeclare under a put, "Undeclared publisher" to a put
    after it).  close() mutes the events first, and a second close does nothing."""
    for trial in range(5):
        with rig(InProcessPlanner(LocalBackend(), tuning=TINY_TUNING)) as r:
            stop = threading.Event()

            def flood(r=r, stop=stop, first=1000 * trial) -> None:
                seq = first
                while not stop.is_set():
                    r.camera.put(perception(seq, time.time(), to_move=1))  # the human to move: nothing planned
                    seq += 1

            flooder = threading.Thread(target=flood)
            flooder.start()
            r.events.wait_for(lambda e: e.kind == "state_accepted")
            try:
                r.bridge.close()  # (rig closes it again: a second close is a no-op)
            finally:
                stop.set()
                flooder.join()


def test_a_slow_record_holds_up_neither_perception_nor_the_order_of_observations(
        seen_strokes: list[s.ObservationIn]) -> None:
    """Recording a stroke (a REST round trip, an online update) is not done in Zenoh's
    callback: while the opponent's service is stuck on one observation the camera's states
    are still taken in; the observations are recorded later, in the order they came."""
    release, recorded = threading.Event(), []

    class StuckService(InProcessPlanner):
        def record(self, opponent_id: str, observation: s.ObservationIn) -> None:
            assert release.wait(WAIT_S)
            recorded.append(observation.observation_id)

    options = OPTIONS.model_copy(update={"opponent_id": "person"})
    with rig(StuckService(LocalBackend(), tuning=TINY_TUNING), options=options) as r:
        for obs in seen_strokes[:2]:
            r.client.put(r.keys.observation, obs.model_dump_json().encode())
        assert r.send(perception(0, time.time(), to_move=1)).kind == "state_accepted"
        assert recorded == []
        release.set()
        r.events.wait_for(lambda e: e.kind == "observation_recorded", nth=1)
    assert recorded == [o.observation_id for o in seen_strokes[:2]]

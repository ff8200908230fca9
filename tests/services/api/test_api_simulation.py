"""The simulation resources over the REST API: /v1/simulate against the simulator, /v1/rack,
/v1/geometry, and the 422 that names the field of a bad state or stroke."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from api_client import (
    AUTH,
    CUE_AND_ONE,
    TABLE,
    R,
    balls_of,
    errors,
    make_client,
    observation,
    sim_body,
)
from fastapi.testclient import TestClient

from physics import Stroke, Table, rack, simulate


def test_simulate_matches_the_simulator_and_its_trajectory_ends_at_rest(client: TestClient) -> None:
    state = rack(TABLE, seed=3)
    apex = state.positions[[b for b in state.on_table if b != 0]][:, 0].argmin()
    target = state.positions[[b for b in state.on_table if b != 0][apex]]
    cue = state.positions[0]
    stroke = {"angle": math.atan2(target[1] - cue[1], target[0] - cue[0]), "impulse": 0.6, "side": 0.1, "top": 0.2}
    resp = client.post("/v1/simulate", json={"state": {"balls": balls_of(state)}, "stroke": stroke, "trajectory_dt": 0.01})
    assert resp.status_code == 200, resp.text
    body = resp.json()
    direct = simulate(TABLE, state, Stroke(**stroke), record=True)

    assert body["table"] == "8ft"
    assert body["n_events"] == direct.n_events
    assert body["first_contact"] == direct.first_contact is not None
    assert [(p["ball"], p["pocket"]) for p in body["pocketed"]] == list(direct.pocketed)
    assert {b["id"]: (b["x"], b["y"]) for b in body["final"]} == direct.final.to_dict()
    assert body["cushion_after_contact"] == list(direct.cushion_hits.after)

    events = body["events"]
    assert events[0]["kind"] == "stroke" and events[0]["balls"] == [0]
    times = [e["t"] for e in events]
    assert times == sorted(times) and times[-1] <= body["duration_s"]
    assert any(e["kind"] == "ball" and e["balls"][0] == 0 for e in events)

    traj = body["trajectory"]
    assert np.all(np.diff(traj["times"]) > 0)
    assert traj["times"][-1] == pytest.approx(body["duration_s"], abs=traj["dt"])
    paths = {p["id"]: np.array(p["points"]) for p in traj["balls"]}
    assert set(paths) == {int(b) for b in state.on_table}
    pocketed = {p["ball"] for p in body["pocketed"]}
    for b, pts in paths.items():
        assert np.allclose(pts[0], state.positions[b], atol=1e-5)
        if b in pocketed:
            assert len(pts) < len(traj["times"])
        else:
            assert len(pts) == len(traj["times"])
            assert np.allclose(pts[-1], direct.final.positions[b], atol=1e-5)
    moved = np.linalg.norm(paths[0][-1] - paths[0][0]) if 0 not in pocketed else 1.0
    assert moved > 0.1


def test_simulate_is_deterministic(client: TestClient) -> None:
    body = {"state": {"balls": balls_of(rack(TABLE, seed=5))}, "stroke": {"angle": 0.01, "impulse": 0.9}}
    assert client.post("/v1/simulate", json=body).json() == client.post("/v1/simulate", json=body).json()


def test_rack_and_geometry(client: TestClient) -> None:
    a = client.get("/v1/rack", params={"seed": 7, "table": "9ft"}).json()
    assert a == client.get("/v1/rack", params={"seed": 7, "table": "9ft"}).json()
    assert a["table"] == "9ft" and a["is_break"] and len(a["balls"]) == 16
    assert a != client.get("/v1/rack", params={"seed": 8, "table": "9ft"}).json()
    geo = client.get("/v1/geometry", params={"table": "9ft"}).json()
    assert geo["length"] == Table.preset("9ft").length and len(geo["pockets"]) == 6
    assert errors(client.get("/v1/geometry", params={"table": "10ft"}))[0]["loc"] == ["query", "table"]


@pytest.mark.parametrize(
    ("balls", "stroke", "loc", "words"),
    [
        ([CUE_AND_ONE[0], {"id": 3, "x": 0.5 + 1.5 * R, "y": 0.5}], {}, ["body", "state", "balls", 1], "overlap"),
        ([CUE_AND_ONE[0], {"id": 3, "x": TABLE.length + 0.01, "y": 0.5}], {}, ["body", "state", "balls", 1], "outside"),
        ([CUE_AND_ONE[0], {"id": 3, "x": 0.0, "y": 0.0}], {}, ["body", "state", "balls", 1], "pocket"),
        ([CUE_AND_ONE[0], {"id": 16, "x": 1.5, "y": 0.5}], {}, ["body", "state", "balls", 1, "id"], "unknown ball id 16"),
        ([CUE_AND_ONE[0], {"id": 0, "x": 1.5, "y": 0.5}], {}, ["body", "state", "balls"], "appears twice"),
        ([CUE_AND_ONE[0], {"id": 3, "x": "1.5", "y": 0.5}], {}, ["body", "state", "balls", 1, "x"], "number"),
        ([CUE_AND_ONE[0], {"id": True, "x": 1.5, "y": 0.5}], {}, ["body", "state", "balls", 1, "id"], "integer"),
        ([CUE_AND_ONE[0], {"id": 3, "x": 1.5}], {}, ["body", "state", "balls", 1, "y"], "required"),
        ([CUE_AND_ONE[0], {"id": 3, "x": 1.5, "y": 0.5, "z": 0}], {}, ["body", "state", "balls", 1, "z"], "not permitted"),
        ([CUE_AND_ONE[1]], {}, ["body", "state", "balls"], "cue ball"),
        (CUE_AND_ONE, {"impulse": -0.1}, ["body", "stroke", "impulse"], "greater than 0"),
        (CUE_AND_ONE, {"side": 0.9}, ["body", "stroke"], "miscue"),
        (CUE_AND_ONE, {"angle": "east"}, ["body", "stroke", "angle"], "number"),
    ],
)
def test_simulate_422_names_the_field(client: TestClient, balls, stroke, loc, words) -> None:
    detail = errors(client.post("/v1/simulate", json=sim_body(balls, **stroke)))
    assert any(d["loc"] == loc and words in d["msg"] for d in detail), detail


def test_nan_and_infinity_are_refused(client: TestClient) -> None:
    for token in ("NaN", "Infinity"):
        raw = json.dumps(sim_body(CUE_AND_ONE)).replace('"x": 1.5', f'"x": {token}')
        resp = client.post("/v1/simulate", content=raw, headers={"content-type": "application/json"})
        detail = errors(resp)
        assert detail[0]["loc"] == ["body", "state", "balls", 1, "x"] and "finite" in detail[0]["msg"]


def test_malformed_json_is_a_422(client: TestClient) -> None:
    resp = client.post("/v1/simulate", content=b'{"state": ', headers={"content-type": "application/json"})
    assert resp.status_code == 422 and resp.json()["detail"][0]["type"] == "json_invalid"


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"groups": ["solids", "open"]}, ["body", "state", "groups"], "open"),
        ({"groups": ["stripes", "stripes"]}, ["body", "state", "groups"], "both players"),
        ({"groups": ["solids", "plaids"]}, ["body", "state", "groups", 1], "open"),
        ({"is_break": True, "groups": ["solids", "stripes"]}, ["body", "state"], "break"),
        ({"to_move": 2}, ["body", "state", "to_move"], "0 or 1"),
        ({"strokes": -1}, ["body", "state", "strokes"], "greater than or equal"),
        ({"table": "6ft"}, ["body", "state", "table"], "unknown table preset"),
    ],
)
def test_game_state_422_names_the_field(client: TestClient, change, loc, words) -> None:
    body = observation()
    body["state"] |= change
    detail = errors(client.post("/v1/opponents/ann/observations", json=body, headers=AUTH))
    assert any(d["loc"] == loc and words in d["msg"] for d in detail), detail


def test_templates_are_formatted_and_huge_numbers_are_bounded(client: TestClient) -> None:
    body = {"state": {"balls": CUE_AND_ONE, "groups": ["solids", "solids"]}, "stroke": {"angle": 0.0, "impulse": 0.3}}
    plan = client.post("/v1/plans", json={"state": body["state"] | {"balls": [*CUE_AND_ONE, {"id": 8, "x": 1.0, "y": 0.3}]}},
                       headers=AUTH)
    assert errors(plan)[0]["msg"] == "both players have 'solids'"
    preset = client.post("/v1/simulate", json={"state": {"table": "13ft", "balls": CUE_AND_ONE}, "stroke": body["stroke"]})
    msg = errors(preset)[0]["msg"]
    assert msg.startswith("unknown table preset '13ft'; choose one of ") and "{" not in msg and "8ft" in msg
    huge_angle = client.post("/v1/simulate", json=sim_body(CUE_AND_ONE, angle=1e300))
    assert errors(huge_angle)[0]["loc"] == ["body", "stroke", "angle"]
    far = client.post("/v1/simulate", json=sim_body([{"id": 0, "x": 1e308, "y": 0.5}]))
    assert errors(far)[0]["loc"] == ["body", "state", "balls", 0, "x"] and len(far.text) < 1000
    assert "0" * 20 not in far.text  # never the 309-digit echo


def test_simulate_rate_limit_and_request_ids(tmp_path) -> None:
    with make_client(tmp_path, simulate_per_minute=2) as c:
        ok = [c.post("/v1/simulate", json=sim_body(CUE_AND_ONE)) for _ in range(2)]
        assert [r.status_code for r in ok] == [200, 200]
        limited = c.post("/v1/simulate", json=sim_body(CUE_AND_ONE))
        assert limited.status_code == 429 and 1 <= int(limited.headers["retry-after"]) <= 60
        assert c.post("/v1/simulate", json=sim_body(CUE_AND_ONE), headers=AUTH).status_code == 200  # another client
        made_up = [c.post("/v1/simulate", json=sim_body(CUE_AND_ONE), headers={"Authorization": f"Bearer x{k}"})
                   for k in range(3)]
        assert [r.status_code for r in made_up] == [429] * 3  # a token that is not ours is the same address
        assert c.get("/healthz", headers={"X-Request-ID": "robot-1.42"}).headers["x-request-id"] == "robot-1.42"
        made = c.get("/healthz", headers={"X-Request-ID": "bad id with spaces"}).headers["x-request-id"]
        assert len(made) == 32 and " " not in made  # an unsafe id is replaced, never echoed


def test_an_undecodable_body_is_400_in_the_422_shape(client: TestClient) -> None:
    resp = client.post("/v1/simulate", content=b"\xff\xfe{", headers={"Content-Type": "application/json"})
    assert resp.status_code in (400, 422)
    assert resp.json()["detail"][0]["loc"][0] == "body" and isinstance(resp.json()["detail"][0]["msg"], str)

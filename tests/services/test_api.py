"""The REST API on the real app (``create_app`` with test settings in a temporary data dir):
probes, metrics, simulate, validation errors, payload limits, authentication, observations."""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from physics import DEFAULT_PARAMS, Stroke, Table, TableState, rack, simulate
from services.app import create_app
from services.auth import token_matches
from services.settings import Settings

TOKEN = "test-token-7f3a"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
R = DEFAULT_PARAMS.radius
TABLE = Table.preset("8ft")


def make_client(tmp_path: Path, **overrides) -> TestClient:
    settings = Settings(data_dir=tmp_path / "data", **({"api_token": TOKEN} | overrides))
    return TestClient(create_app(settings))


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    with make_client(tmp_path) as c:
        yield c


def balls_of(state: TableState) -> list[dict]:
    return [{"id": b, "x": x, "y": y} for b, (x, y) in state.to_dict().items()]


def game_state(seed: int = 1) -> dict:
    return {"table": "8ft", "balls": balls_of(rack(TABLE, seed=seed)), "groups": ["open", "open"], "to_move": 1}


def observation(oid: str = "obs-1", angle: float = 0.1) -> dict:
    return {
        "observation_id": oid,
        "state": game_state(),
        "target_ball": 8,
        "pocket": 3,
        "stroke": {"angle": angle, "impulse": 0.4},
        "outcome": {"pocketed": [], "foul": False},
    }


def errors(resp) -> list[dict]:
    assert resp.status_code == 422, resp.text
    return resp.json()["detail"]


# ---------------------------------------------------------------- probes and metrics


def test_probes(client: TestClient) -> None:
    assert client.get("/healthz").json() == {"status": "ok"}
    ready = client.get("/readyz")
    assert ready.status_code == 200
    assert ready.json() == {"ready": True, "checks": {"database": True, "backend": True}}


def test_readyz_reports_a_dead_database(tmp_path: Path) -> None:
    with make_client(tmp_path) as c:
        c.app.state.storage.close()  # a database that no longer answers
        resp = c.get("/readyz")
        assert resp.status_code == 503
        assert resp.json()["checks"] == {"database": False, "backend": True}
        c.app.state.storage = type(c.app.state.storage).open(c.app.state.settings.database_path)


def metric_samples(text: str) -> dict[str, list]:
    return {f.name: f.samples for f in text_string_to_metric_families(text)}


def test_metrics_are_prometheus_text_and_count_requests(client: TestClient) -> None:
    client.get("/healthz")
    client.get("/healthz")
    client.get("/v1/opponents/bob")
    client.get("/no/such/path")
    resp = client.get("/metrics")
    assert resp.headers["content-type"].startswith("text/plain")
    families = metric_samples(resp.text)
    requests = {
        (s.labels["method"], s.labels["route"], s.labels["status"]): s.value
        for s in families["robopool_http_requests"] if s.name.endswith("_total")
    }
    assert requests[("GET", "/healthz", "200")] == 2
    assert requests[("GET", "/v1/opponents/{opponent_id}", "200")] == 1  # the template, not the raw path
    assert requests[("GET", "unmatched", "404")] == 1
    for name in ("robopool_plan_duration_seconds", "robopool_plans_in_flight", "robopool_simulations",
                 "robopool_http_request_duration_seconds", "robopool_http_requests_in_flight"):
        assert name in families


# ---------------------------------------------------------------- simulate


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


# ---------------------------------------------------------------- validation: 422 names the field


def sim_body(balls: list[dict], **stroke) -> dict:
    return {"state": {"balls": balls}, "stroke": {"angle": 0.0, "impulse": 0.5} | stroke}


CUE_AND_ONE = [{"id": 0, "x": 0.5, "y": 0.5}, {"id": 3, "x": 1.5, "y": 0.5}]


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


def test_observation_domain_checks(client: TestClient) -> None:
    body = observation()
    body["state"]["balls"] = [b for b in body["state"]["balls"] if b["id"] != 8]
    assert "game is over" in errors(client.post("/v1/opponents/ann/observations", json=body, headers=AUTH))[0]["msg"]
    body = observation()
    body["state"]["balls"] = [b for b in body["state"]["balls"] if b["id"] != 5]
    body["target_ball"] = 5
    assert errors(client.post("/v1/opponents/ann/observations", json=body, headers=AUTH))[0]["loc"] == ["body", "target_ball"]
    body = observation()
    del body["pocket"]
    assert "together" in errors(client.post("/v1/opponents/ann/observations", json=body, headers=AUTH))[0]["msg"]
    assert errors(client.post("/v1/opponents/not a name/observations", json=observation(), headers=AUTH))[0]["loc"] == [
        "path", "opponent_id"]


# ---------------------------------------------------------------- payload size


def test_payload_limit(tmp_path: Path) -> None:
    with make_client(tmp_path, max_body_bytes=4096) as c:
        big = sim_body(CUE_AND_ONE) | {"padding": "x" * 5000}
        resp = c.post("/v1/simulate", json=big)
        assert resp.status_code == 413 and "4096" in resp.json()["detail"]
        raw = json.dumps(big).encode()

        def chunks() -> Iterator[bytes]:  # no Content-Length: the limit applies while reading
            for k in range(0, len(raw), 1000):
                yield raw[k:k + 1000]

        resp = c.post("/v1/simulate", content=chunks(), headers={"content-type": "application/json"})
        assert resp.status_code == 413
        assert c.post("/v1/simulate", json=sim_body(CUE_AND_ONE)).status_code == 200


# ---------------------------------------------------------------- authentication


def test_writes_need_the_bearer_token(client: TestClient) -> None:
    url = "/v1/opponents/ann/observations"
    missing = client.post(url, json=observation())
    assert missing.status_code == 401 and missing.headers["www-authenticate"] == "Bearer"
    assert "missing" in missing.json()["detail"]
    for header in (f"Bearer {TOKEN}x", f"Bearer {TOKEN[:-1]}", f"Basic {TOKEN}", TOKEN, "Bearer "):
        resp = client.post(url, json=observation(), headers={"Authorization": header})
        assert resp.status_code == 401, header
    for raw in ("Bearer é".encode("latin-1"), f"Bearer {TOKEN}".encode("utf-16")):  # bytes no token has
        resp = client.post(url, json=observation(), headers={"Authorization": raw})
        assert resp.status_code == 401, header
    assert client.post(url, json=observation(), headers={"Authorization": f"bearer {TOKEN}"}).status_code == 201
    assert client.get("/v1/opponents/ann").json()["n_observations"] == 1  # reads are open by default


def test_token_matches() -> None:
    assert token_matches(f"Bearer {TOKEN}", TOKEN)
    assert not token_matches(None, TOKEN) and not token_matches("", TOKEN)
    assert not token_matches(f"Bearer {TOKEN} extra", TOKEN)
    assert not token_matches("Bearer \u00e9t\u00e9", "ete")  # non-ASCII never raises


def test_no_token_configured_refuses_writes(tmp_path: Path) -> None:
    with make_client(tmp_path, api_token=None) as c:
        resp = c.post("/v1/opponents/ann/observations", json=observation(), headers=AUTH)
        assert resp.status_code == 503 and "ROBOPOOL_API_TOKEN" in resp.json()["detail"]


def test_dev_mode_allows_writes_without_token_but_a_configured_token_still_counts(tmp_path: Path) -> None:
    with make_client(tmp_path / "a", api_token=None, allow_unauthenticated_writes=True) as c:
        assert c.post("/v1/opponents/ann/observations", json=observation()).status_code == 201
    with make_client(tmp_path / "b", allow_unauthenticated_writes=True) as c:
        assert c.post("/v1/opponents/ann/observations", json=observation()).status_code == 401


def test_read_auth(tmp_path: Path) -> None:
    with make_client(tmp_path, read_auth=True) as c:
        assert c.get("/v1/rack").status_code == 401
        assert c.get("/v1/rack", headers=AUTH).status_code == 200
        assert c.get("/healthz").status_code == 200 and c.get("/metrics").status_code == 200


def test_production_settings_have_no_token(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("ROBOPOOL_API_TOKEN", "ROBOPOOL_ALLOW_UNAUTHENTICATED_WRITES"):
        monkeypatch.delenv(name, raising=False)
    settings = Settings()
    assert settings.api_token is None and not settings.allow_unauthenticated_writes
    monkeypatch.setenv("ROBOPOOL_API_TOKEN", "")
    assert Settings().api_token is None  # empty means unset, never "the empty token"
    monkeypatch.setenv("ROBOPOOL_API_TOKEN", "s3cret")
    assert Settings().api_token.get_secret_value() == "s3cret"
    assert "s3cret" not in repr(Settings())


# ---------------------------------------------------------------- observations


def test_observations_are_idempotent_by_id(client: TestClient) -> None:
    url = "/v1/opponents/ann/observations"
    first = client.post(url, json=observation("o-1"), headers=AUTH)
    assert first.status_code == 201
    again = client.post(url, json=observation("o-1"), headers=AUTH)
    assert again.status_code == 200 and again.json() == first.json()
    clash = client.post(url, json=observation("o-1", angle=0.2), headers=AUTH)
    assert clash.status_code == 409
    assert client.post(url, json=observation("o-2"), headers=AUTH).status_code == 201
    assert client.post("/v1/opponents/bob/observations", json=observation("o-1"), headers=AUTH).status_code == 201
    assert client.get("/v1/opponents/ann").json()["n_observations"] == 2
    stored = client.get("/v1/opponents/ann/observations/o-1").json()
    assert stored["observation"] == first.json()["observation"] and stored["observation"]["stroke"]["angle"] == 0.1
    assert client.get("/v1/opponents/ann/observations/o-9").status_code == 404


def test_observations_persist_in_sqlite_wal(tmp_path: Path) -> None:
    with make_client(tmp_path) as c:
        assert c.post("/v1/opponents/ann/observations", json=observation("o-1"), headers=AUTH).status_code == 201
        db = c.app.state.settings.database_path
        other = sqlite3.connect(db)  # another reader sees the acknowledged row before any close
        assert other.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert other.execute("SELECT observation_id FROM observations").fetchall() == [("o-1",)]
        other.close()
    with make_client(tmp_path) as c:  # a new app over the same data dir
        assert c.get("/v1/opponents/ann").json()["n_observations"] == 1
        assert c.post("/v1/opponents/ann/observations", json=observation("o-1"), headers=AUTH).status_code == 200


# ---------------------------------------------------------------- backend selection


def test_an_unreachable_ray_cluster_is_a_clear_start_up_error_or_a_local_fallback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from workers import LocalBackend
    from workers.ray_backend import RayBackendError

    dead = {"backend": "ray", "ray_address": f"127.0.0.1:{free_port()}"}  # nothing listens there
    with pytest.raises(RayBackendError, match="unreachable"), make_client(tmp_path / "a", **dead):
        pass
    with make_client(tmp_path / "b", **dead, backend_policy="fallback-local") as c:
        assert c.get("/readyz").json()["checks"]["backend"]
        assert not c.app.state.backend.connected and isinstance(c.app.state.backend.local, LocalBackend)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    with make_client(tmp_path / "c", backend="auto", ray_address=None) as c:
        assert isinstance(c.app.state.backend, LocalBackend)  # no address: in-process


def free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]

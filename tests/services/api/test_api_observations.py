"""Observations over the REST API: the domain checks of an observed stroke, idempotency by
id, and durability (acknowledged means committed to the SQLite WAL)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from api_client import AUTH, errors, make_client, observation
from fastapi.testclient import TestClient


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


def test_a_pot_is_stored_with_its_features_and_a_safety_without(client: TestClient) -> None:
    url = "/v1/opponents/ann/observations"
    body = observation("o-f")
    body["features"] = {"cue": [0.0, 0.0], "cue_back": 9.0, "cue_rail": 9.0, "d1": 9.0, "d2": 9.0, "cut": 1.0,
                        "object_rail": 9.0, "side_pocket": True, "approach": 1.0, "speed": 9.0}  # wrong: replaced
    stored = client.post(url, json=body, headers=AUTH).json()["observation"]
    plain = client.post("/v1/opponents/bob/observations", json=observation("o-f"), headers=AUTH).json()["observation"]
    assert stored["features"] == plain["features"]
    cue = next(b for b in body["state"]["balls"] if b["id"] == 0)
    f = stored["features"]
    assert f["cue"] == [cue["x"], cue["y"]] and 0 < f["cue_rail"] <= f["cue_back"] and f["speed"] > 0
    safety = observation("o-s")
    del safety["target_ball"], safety["pocket"]
    assert client.post(url, json=safety, headers=AUTH).json()["observation"]["features"] is None

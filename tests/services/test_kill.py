"""Nothing acknowledged is lost when the server process is killed: a real ``robopool serve``
on a free loopback port, observations posted from several threads, SIGKILL in the middle of
the stream, a restart on the same data dir, and every acknowledged observation is there."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import httpx
import pytest
from serve_helpers import AUTH, server

from physics import Table, rack


def observation(k: int, balls: list[dict]) -> dict:
    return {
        "observation_id": f"obs-{k:04d}",
        "state": {"balls": balls, "to_move": 1},
        "target_ball": 8,
        "pocket": 3,
        "stroke": {"angle": 0.001 * k, "impulse": 0.4},
        "outcome": {"pocketed": [], "foul": False},
    }


@pytest.mark.slow
def test_sigkill_loses_no_acknowledged_observation(tmp_path: Path) -> None:
    data_dir, log = tmp_path / "data", tmp_path / "server.log"
    balls = [{"id": b, "x": x, "y": y} for b, (x, y) in rack(Table.preset("8ft"), seed=2).to_dict().items()]
    acknowledged: dict[str, dict] = {}
    lock = threading.Lock()
    n_writers, per_writer, kill_after = 4, 200, 60

    with server(data_dir, log) as (proc, url):

        def write(w: int) -> None:
            with httpx.Client(base_url=url, headers=AUTH, timeout=10) as client:
                for k in range(w, n_writers * per_writer, n_writers):
                    body = observation(k, balls)
                    try:
                        resp = client.post("/v1/opponents/ann/observations", json=body)
                    except httpx.TransportError:
                        return  # the server is gone: this one was never acknowledged
                    assert resp.status_code == 201, resp.text
                    with lock:
                        acknowledged[body["observation_id"]] = body

        writers = [threading.Thread(target=write, args=(w,)) for w in range(n_writers)]
        for t in writers:
            t.start()
        deadline = time.monotonic() + 60
        while len(acknowledged) < kill_after and time.monotonic() < deadline:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)  # mid-stream: requests are in flight
        proc.wait(timeout=30)
        for t in writers:
            t.join(timeout=30)
        assert proc.returncode == -signal.SIGKILL

    assert kill_after <= len(acknowledged) < n_writers * per_writer  # killed mid-stream, not after
    with server(data_dir, log) as (_, url), httpx.Client(base_url=url, timeout=10) as client:
        for oid, body in acknowledged.items():
            resp = client.get(f"/v1/opponents/ann/observations/{oid}")
            assert resp.status_code == 200, oid
            assert resp.json()["observation"]["stroke"]["angle"] == body["stroke"]["angle"]
        n = client.get("/v1/opponents/ann").json()["n_observations"]
        assert len(acknowledged) <= n <= len(acknowledged) + n_writers  # at most the in-flight ones more

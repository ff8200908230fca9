"""A Ray head SIGKILLed under a driver in the middle of its batches (a real ``ray start``
head on 127.0.0.2, the driver a separate process through ``RAY_ADDRESS``): with the
``fail`` policy the batch raises ``RayBackendError`` naming the lost cluster — found by the
backend's own liveness check, not after Ray's half a minute of retries ("failed on 6
workers in a row") — and with ``fallback-local`` the batch under way finishes in-process,
identical to ``LocalBackend``'s.  Ray sometimes ends the driver itself first (``ATTEMPTS``)."""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import textwrap

import pytest
from ray_helpers import ROOT, free_port, kill_processes, ray_head

HOST = "127.0.0.2"
RAY_ENV = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_USAGE_STATS_ENABLED": "0"}

DRIVER = textwrap.dedent("""
    import json, os, sys
    import numpy as np
    from physics import DEFAULT_PARAMS, Table, rack
    from workers import LocalBackend, RayBackendError, make_backend
    table = Table.preset("8ft")
    starts = np.stack([rack(table, seed=s).positions for s in (1, 2)])
    backend = make_backend("auto", policy=sys.argv[1], batch_size=200, min_batch=200, max_restarts=4)
    local = LocalBackend()
    rng = np.random.default_rng(3)
    for n in range(10_000):
        K = 1200
        strokes = np.column_stack([rng.uniform(-np.pi, np.pi, K), rng.uniform(0.3, 1.2, K), np.zeros(K), np.zeros(K)])
        idx = rng.integers(0, 2, K)
        try:
            got = backend.run(table, DEFAULT_PARAMS, starts, idx, strokes)
        except RayBackendError as err:
            print(json.dumps({"error": str(err), "batches": n}), flush=True)
            os._exit(0)  # (not Ray's atexit hook on a dead cluster)
        want = local.run(table, DEFAULT_PARAMS, starts, idx, strokes)
        same = all(np.array_equal(getattr(got, f), getattr(want, f), equal_nan=True)
                   for f in ("final_positions", "pocket_of", "pocket_order", "first_contact", "n_events"))
        print(json.dumps({"batch": n, "same": bool(same), "local": backend.stats["chunks_local"]}), flush=True)
        if backend.stats["chunks_local"]:
            os._exit(0)
""")


#: Ray itself may end the driver when its raylet dies (exit status 1; at most its own
#: "Raylet is terminated" line relayed to the driver's output) before
#: the backend's own check sees the loss — a race inside Ray, seen in about a third of the
#: runs on the loaded 2-core machine (2026-12-25).  Such a run shows neither behaviour, so
#: the scenario is played again, up to this many times; it must show the behaviour once.
ATTEMPTS = 5


def _scenario(policy: str) -> tuple[int, list[dict], str]:
    """One head started, a driver's first batch on it, the whole cluster SIGKILLed mid-batch:
    (the driver's exit status, its lines, the head's address)."""
    temp = f"/tmp/rp-hl{os.getpid()}"
    port = free_port(HOST)
    env = os.environ | RAY_ENV | {"RAY_ADDRESS": f"{HOST}:{port}"}
    lines: list[dict] = []
    try:
        ray_head(HOST, port, temp, env)
        driver = subprocess.Popen([sys.executable, "-c", DRIVER, policy], cwd=ROOT, env=env, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        try:
            lines.append(json.loads(driver.stdout.readline()))  # a first batch done on the cluster
            assert lines[0] == {"batch": 0, "same": True, "local": 0}, lines
            kill_processes(temp)  # the whole cluster, mid-batch
            # the driver's JSON lines; Ray may relay its own ("(raylet) Raylet is terminated …")
            lines += [json.loads(line) for line in driver.stdout if line.startswith("{")]
            status = driver.wait(120)
        finally:
            if driver.poll() is None:
                driver.kill()
    finally:
        left = kill_processes(temp)
        shutil.rmtree(temp, ignore_errors=True)
    assert not left
    return status, lines, f"{HOST}:{port}"


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["fail", "fallback-local"])
def test_a_head_killed_mid_batch(policy: str) -> None:
    for _ in range(ATTEMPTS):
        status, lines, head = _scenario(policy)
        if not (status == 1 and len(lines) == 1):  # not ended by Ray before the backend saw the loss
            break
    else:
        pytest.fail(f"Ray ended the driver itself in all {ATTEMPTS} runs; the backend never saw the loss")
    assert status == 0, lines
    last = lines[-1]
    if policy == "fail":
        assert "unreachable (lost during the call)" in last["error"] and head in last["error"], lines
    else:
        assert all(line["same"] for line in lines) and last["local"] > 0, lines  # finished in-process, identical

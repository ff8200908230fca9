"""A real two-node Ray cluster on one host — head on 127.0.0.2, worker on 127.0.0.3, both
started with ``ray start`` by the test and stopped by it — driven through ``RAY_ADDRESS`` from
separate driver processes (``make_backend("auto")``, ``robopool plan --backend ray``), with
token auth on every node."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import textwrap

import pytest
from ray_helpers import OPEN_PLAY, processes_of, robopool, stop_processes, wait_gone

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEMP = f"/tmp/rp-2n{os.getpid()}"


def free_port(host: str) -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def ray_start(*args: str) -> None:
    cmd = [sys.executable, "-m", "ray.scripts.scripts", "start", "--disable-usage-stats", "--num-cpus=1",
           "--object-store-memory=100000000", *args]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.fixture(scope="module")
def two_nodes():
    """``host:port`` of a running two-node cluster; every process of it is gone afterwards."""
    port = free_port("127.0.0.2")
    head = f"127.0.0.2:{port}"
    try:
        ray_start("--head", "--node-ip-address=127.0.0.2", f"--port={port}", f"--temp-dir={TEMP}",
                  "--include-dashboard=false", f"--dashboard-port={free_port('127.0.0.2')}",
                  f"--dashboard-agent-listen-port={free_port('127.0.0.2')}")
        ray_start(f"--address={head}", "--node-ip-address=127.0.0.3",
                  f"--dashboard-agent-listen-port={free_port('127.0.0.3')}")
        yield head
    finally:
        stop_processes(processes_of(TEMP))
        left = wait_gone(TEMP, 5.0)
        shutil.rmtree(TEMP, ignore_errors=True)
        assert not left, f"processes of the two-node cluster left behind: {sorted(left)}"


DRIVER = textwrap.dedent("""
    import json
    import numpy as np
    from physics import DEFAULT_PARAMS, Table, break_stroke, rack, simulate
    from workers import LocalBackend, make_backend
    table = Table.preset("8ft")
    state = rack(table, seed=4)
    starts = np.stack([state.positions, simulate(table, state, break_stroke(table, state)).final.positions])
    rng = np.random.default_rng(5)
    K = 3000
    strokes = np.column_stack([rng.uniform(-np.pi, np.pi, K), rng.uniform(0.05, 1.0, K), np.zeros(K), np.zeros(K)])
    idx = np.zeros(K, np.int64)
    idx[1::2] = 1 if not np.isnan(starts[1, 0, 0]) else 0
    backend = make_backend("auto", batch_size=500)
    got = backend.run(table, DEFAULT_PARAMS, starts, idx, strokes)
    want = LocalBackend().run(table, DEFAULT_PARAMS, starts, idx, strokes)
    same = all(np.array_equal(getattr(got, f), getattr(want, f), equal_nan=True)
               for f in ("final_positions", "pocket_of", "pocket_order", "first_contact", "n_events"))
    out = {"kind": backend.name, "same": bool(same), "nodes": sorted({w["node_ip"] for w in backend.workers()}),
           "chunks": sum(w["chunks"] for w in backend.workers())}
    backend.close()
    print(json.dumps(out))
""")


@pytest.mark.slow
def test_two_node_cluster_runs_a_batch_identically(two_nodes):
    env = {**os.environ, "RAY_ADDRESS": two_nodes}
    done = subprocess.run([sys.executable, "-c", DRIVER], capture_output=True, text=True, timeout=240,
                          cwd=ROOT, env=env, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["kind"] == "ray" and out["same"]
    assert out["nodes"] == ["127.0.0.2", "127.0.0.3"]  # one worker actor per node (SPREAD)
    assert out["chunks"] == 6


@pytest.mark.slow
def test_cli_plan_through_ray_address_equals_local(two_nodes, tmp_path):
    state = tmp_path / "state.json"
    state.write_text(json.dumps(OPEN_PLAY.to_dict()))
    args = (str(state), "--depth", "2", "--seed", "8", "--kinematics", "without-constraints", "--json")
    on_cluster = robopool("plan", *args, "--backend", "ray", env={**os.environ, "RAY_ADDRESS": two_nodes})
    assert on_cluster == robopool("plan", *args, "--backend", "local")
    assert on_cluster["stats"]["simulations"] > 5000

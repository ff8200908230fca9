"""RayBackend on a real private Ray cluster: batches bit for bit equal to the in-process backend,
worker death mid-batch, application errors, a dead pool, deadlines, unreachable addresses."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time

import pytest
from ray_helpers import TABLE, assert_same_batch, random_batch

from physics import DEFAULT_PARAMS
from workers import LocalBackend, RayBackend, RayBackendError
from workers.ray_backend import chunk_bounds

LOCAL = LocalBackend()
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def both(backend, K: int, seed: int):
    starts, idx, strokes = random_batch(K, seed)
    got = backend.run(TABLE, DEFAULT_PARAMS, starts, idx, strokes)
    want = LOCAL.run(TABLE, DEFAULT_PARAMS, starts, idx, strokes)
    return got, want


@pytest.mark.parametrize(("K", "batch_size", "max_in_flight", "seed"), [
    (3000, 1000, None, 1),   # three chunks of 1000
    (2501, 1000, None, 2),   # unequal chunks
    (700, 1000, None, 3),    # one chunk
    (57, 4, 1, 4),           # many tiny chunks, one at a time: order must survive
])
def test_batches_are_bit_identical_to_local(ray_backend, K, batch_size, max_in_flight, seed):
    ray_backend.batch_size, ray_backend.max_in_flight = batch_size, max_in_flight
    got, want = both(ray_backend, K, seed)
    assert len(got) == K
    assert_same_batch(got, want)


@pytest.mark.parametrize(("K", "batch_size", "workers", "min_batch", "count"), [
    (0, 10, 2, 1, 0),
    (10, 10, 2, 1, 2),               # one chunk would idle a worker: two of 5
    (3000, 1000, 2, 1000, 3),        # four would be under the floor: three of 1000
    (3000, 1000, 2, 500, 4),         # four of 750: two full rounds
    (57, 4, 2, 4, 15),
    (100_000, 2000, 40, 1000, 80),   # two rounds of 1250 instead of 50 chunks (a half-idle round)
    (100_000, 2000, 200, 1000, 100), # spread down to the floor: 100 chunks of 1000
    (80_001, 2000, 40, 1000, 80),
    (7, 1, 3, 1, 7),
    (5000, 2000, 1, 1000, 3),        # one worker: chunks of batch_size
])
def test_chunks_cover_the_batch_in_order(K, batch_size, workers, min_batch, count):
    bounds = chunk_bounds(K, batch_size, workers, min_batch)
    assert len(bounds) == count
    edges = [0] + [e for _, e in bounds]
    assert [s for s, _ in bounds] == edges[:-1] and edges[-1] == K
    sizes = [e - s for s, e in bounds]
    assert all(0 < n <= batch_size for n in sizes) and (not sizes or max(sizes) - min(sizes) <= 1)
    assert count <= -(-K // batch_size) or min(sizes) >= min_batch  # splitting stops at the floor


def test_empty_batch(ray_backend):
    starts, idx, strokes = random_batch(0, 5)
    assert len(ray_backend.run(TABLE, DEFAULT_PARAMS, starts, idx, strokes)) == 0


def test_workers_are_long_lived_one_per_cpu(ray_backend):
    before = ray_backend.workers()
    both(ray_backend, 2000, 6)
    after = ray_backend.workers()
    assert len(after) == 2
    assert {w["pid"] for w in after} == {w["pid"] for w in before}
    assert ray_backend.ready()


def test_sigkill_of_a_worker_mid_batch_changes_nothing(ray_backend):
    ray_backend.batch_size = 500
    K = 12000  # 24 chunks
    victim = ray_backend.workers()[0]["pid"]
    start = ray_backend.stats["chunks"]
    seen = {}

    def kill_after_two_chunks():
        end = time.monotonic() + 120
        while ray_backend.stats["chunks"] < start + 2 and time.monotonic() < end:
            time.sleep(0.005)
        seen["done_at_kill"] = ray_backend.stats["chunks"] - start
        os.kill(victim, signal.SIGKILL)

    killer = threading.Thread(target=kill_after_two_chunks)
    killer.start()
    got, want = both(ray_backend, K, 7)
    killer.join()
    assert seen["done_at_kill"] < 24, "the kill came after the batch was done"
    assert_same_batch(got, want)
    pids = {w["pid"] for w in ray_backend.workers()}
    assert victim not in pids and len(pids) == 2  # Ray restarted the actor in a new process


def test_concurrent_runs_from_several_threads(ray_backend):
    """The service plans on several threads at once through one backend."""
    out = {}

    def one(seed):
        out[seed] = both(ray_backend, 2500, seed)

    threads = [threading.Thread(target=one, args=(seed,)) for seed in (21, 22, 23)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(out) == [21, 22, 23]
    for got, want in out.values():
        assert_same_batch(got, want)
    assert len(ray_backend.workers()) == 2


def test_application_errors_are_raised_not_retried(ray_backend):
    starts, idx, strokes = random_batch(10, 8)
    before = ray_backend.workers()
    with pytest.raises(AttributeError, match="to_array"):
        ray_backend.run(TABLE, None, starts, idx, strokes)  # params None: fails inside the worker
    after = ray_backend.workers()
    assert sum(w["chunks"] for w in after) == sum(w["chunks"] for w in before) + 1  # tried once
    assert [w["pid"] for w in after] == [w["pid"] for w in before]  # no worker died or restarted


def test_dead_pool_fails_or_falls_back_and_heals(ray_backend):
    import ray
    for actor in ray_backend.actors:
        ray.kill(actor, no_restart=True)
    with pytest.raises(RayBackendError, match="no live Ray worker"):
        both(ray_backend, 1500, 9)
    got, want = both(ray_backend, 1500, 9)  # the next call replaces the workers
    assert_same_batch(got, want)
    assert len(ray_backend.workers()) == 2

    ray_backend.policy = "fallback-local"
    for actor in ray_backend.actors:
        ray.kill(actor, no_restart=True)
    local_before = ray_backend.stats["chunks_local"]
    got, want = both(ray_backend, 2500, 10)
    assert_same_batch(got, want)
    assert ray_backend.stats["chunks_local"] == local_before + len(chunk_bounds(2500, 1000, 2, 1000))
    both(ray_backend, 10, 10)  # heals the pool again for the next tests
    assert len(ray_backend.workers()) == 2


def test_a_worker_lost_for_good_is_replaced_beside_the_batches(ray_backend):
    """One worker gone for good and its CPU taken: batches run on the worker left, never
    waiting for the replacement, which joins once a CPU is free again."""
    import ray

    @ray.remote(num_cpus=1)
    class Squatter:
        def ping(self) -> int:
            return 1

    ray_backend.timeout = 60.0  # a replacement waited for would hold each batch this long, then fail
    ray.kill(ray_backend.actors[1], no_restart=True)
    squatter = Squatter.remote()
    ray.get(squatter.ping.remote())
    for seed in (12, 13, 14):  # the first finds the dead worker; the others must not wait for its replacement
        got, want = both(ray_backend, 2500, seed)
        assert_same_batch(got, want)
    assert len(ray_backend.workers()) == 1
    ray.kill(squatter)
    deadline = time.monotonic() + 120
    while len(ray_backend.actors) < 2 and time.monotonic() < deadline:
        both(ray_backend, 10, 15)
        time.sleep(0.2)
    assert len(ray_backend.workers()) == 2


def test_a_batch_asks_its_caller_whether_to_go_on(ray_backend):
    """``run``'s ``check`` is called while the batch is out (the plan's deadline and stop
    event raise from it): what it raises comes through, and the next batch is whole."""

    class Stop(Exception):
        pass

    def stop() -> None:
        raise Stop

    starts, idx, strokes = random_batch(3000, 16)
    with pytest.raises(Stop):
        ray_backend.run(TABLE, DEFAULT_PARAMS, starts, idx, strokes, check=stop)
    got, want = both(ray_backend, 3000, 16)
    assert_same_batch(got, want)


def test_deadline_raises_or_falls_back(ray_backend):
    assert len(ray_backend.workers()) == 2  # the deadline below must hit the batch, not a pool start
    ray_backend.timeout = 1e-3  # no chunk of 1000 strokes comes back within a millisecond
    with pytest.raises(RayBackendError, match="deadline"):
        both(ray_backend, 3000, 11)
    ray_backend.policy = "fallback-local"
    got, want = both(ray_backend, 3000, 11)
    assert_same_batch(got, want)


def test_the_previous_sigterm_handler_is_restored(ray_backend, sigterm_handler):
    assert signal.getsignal(signal.SIGTERM) is sigterm_handler


def test_a_second_backend_on_a_full_cluster_fails_fast_or_falls_back(ray_backend):
    import ray

    assert len(ray_backend.workers()) == 2
    end = time.monotonic() + 30
    while ray.available_resources().get("CPU", 0) > 0 and time.monotonic() < end:
        time.sleep(0.1)  # the cluster's resource view catches up with the workers' leases
    with pytest.raises(RayBackendError, match="no free CPU"):
        RayBackend(auth_mode="token")
    second = RayBackend(auth_mode="token", policy="fallback-local")
    assert not second.connected and second.ready()
    got, want = both(second, 300, 12)
    assert_same_batch(got, want)
    second.close()
    assert ray_backend.ready()  # closing the second one touched nothing of the first


def test_an_address_other_than_the_connected_cluster_is_refused(ray_backend):
    with pytest.raises(RayBackendError, match="already connected"):
        RayBackend("10.1.2.3:6379", auth_mode="token")


@pytest.mark.parametrize("bad", [
    {"batch_size": 0}, {"min_batch": 0}, {"num_cpus": 0}, {"max_in_flight": 0}, {"policy": "retry"}, {"timeout": 0},
    {"auth_mode": "tls"}, {"temp_dir": "/tmp/" + "x" * 80}, {"temp_dir": "relative"}, {"max_restarts": -1},
])
def test_bad_settings_name_the_field(bad):
    field = next(iter(bad))
    with pytest.raises(ValueError, match=field):
        RayBackend(**bad)


def test_bad_address_is_named():
    with pytest.raises(ValueError, match="host:port"):
        RayBackend("no-port-here")


DRIVER = textwrap.dedent("""
    import json, sys, time
    import numpy as np
    from physics import DEFAULT_PARAMS, Table, rack
    from workers import LocalBackend, RayBackend, RayBackendError
    address, policy = sys.argv[1], sys.argv[2]
    out = {}
    t0 = time.monotonic()
    try:
        backend = RayBackend(address, policy=policy, connect_timeout=3.0, auth_mode="token")
    except RayBackendError as err:
        out["error"] = str(err)
    else:
        table = Table.preset("8ft")
        starts = rack(table, seed=1).positions[None]
        strokes = np.array([[0.1 * k, 0.3, 0.0, 0.0] for k in range(20)])
        idx = np.zeros(20, np.int64)
        got = backend.run(table, DEFAULT_PARAMS, starts, idx, strokes)
        want = LocalBackend().run(table, DEFAULT_PARAMS, starts, idx, strokes)
        out["connected"] = backend.connected
        out["ready"] = backend.ready()
        out["same"] = bool(np.array_equal(got.final_positions, want.final_positions, equal_nan=True))
        if not backend.connected:  # a plan on it settles its last level here, and stops when told
            import threading
            from planner.game.state import GameState, Group
            from planner.search import PlanCancelled, PlanConfig, plan
            from physics import TableState
            balls = {0: (0.55, 0.55), 1: (0.25, 0.25), 2: (0.95, 0.95), 3: (1.5, 0.8), 9: (1.9, 0.3),
                     10: (2.0, 0.9), 11: (1.2, 0.3), 8: (1.6, 0.55)}
            game = GameState(balls=TableState.from_positions(balls), groups=(Group.SOLIDS, Group.STRIPES),
                             to_move=0, ball_in_hand=False, strokes=10, is_break=False, winner=None, draw=False,
                             table=table)
            out["width"] = backend.width
            stop = threading.Event()
            threading.Timer(0.3, stop.set).start()
            try:
                plan(game, PlanConfig(depth=2, kinematic_mode="without-constraints"), backend, stop=stop)
                out["cancelled"] = False
            except PlanCancelled:
                out["cancelled"] = True
        backend.close()
    out["import_ray"] = "ray" in sys.modules
    out["seconds"] = time.monotonic() - t0
    print(json.dumps(out))
""")


def drive(address: str, policy: str) -> dict:
    """Run the driver in a fresh process (this one is attached to the session cluster); a
    hang fails the test at the subprocess timeout."""
    done = subprocess.run([sys.executable, "-c", DRIVER, address, policy], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_address_is_a_clear_error():
    out = drive(f"127.0.0.1:{free_port()}", "fail")
    assert "unreachable" in out["error"] and "127.0.0.1" in out["error"]


def test_silent_listener_is_not_taken_for_a_cluster():
    with socket.socket() as server:  # accepts connections (backlog), never answers
        server.bind(("127.0.0.1", 0))
        server.listen(8)
        out = drive(f"127.0.0.1:{server.getsockname()[1]}", "fail")
    assert "did not answer as a Ray cluster" in out["error"] or "health check" in out["error"]


def test_unreachable_address_with_fallback_runs_locally():
    """… batches and plans, the stop event honoured (no workers: the last level is settled
    in this process, with the plan's own context)."""
    out = drive(f"127.0.0.1:{free_port()}", "fallback-local")
    assert out == {**out, "connected": False, "ready": True, "same": True, "width": 0, "cancelled": True}


def test_importing_workers_does_not_import_ray():
    code = "import sys, workers, workers.select, workers.ray_backend; print('ray' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                          timeout=60, check=True)
    assert done.stdout.strip() == "False"

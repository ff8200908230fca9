"""The SQLite repository: WAL durability settings, idempotent observations, plans by table,
opponent models, concurrent use, and what a reopened file holds."""

from __future__ import annotations

import sqlite3
import threading
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from services.storage import IdempotencyConflict, ObservationConflict, Storage


@pytest.fixture
def db(tmp_path: Path) -> Path:
    return tmp_path / "robopool.sqlite3"


def test_wal_and_full_sync(db: Path) -> None:
    store = Storage.open(db)
    try:
        assert store._conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
        store.put_observation("ann", "o", {"a": 1})
        assert (db.parent / (db.name + "-wal")).exists()
        assert store.ping()
    finally:
        store.close()
    assert not store.ping()


def test_observation_idempotency(db: Path) -> None:
    store = Storage.open(db)
    first, created = store.put_observation("ann", "o-1", {"b": [1, 2], "a": 0.5})
    assert created
    again, created = store.put_observation("ann", "o-1", {"a": 0.5, "b": [1, 2]})  # key order is not content
    assert not created and again == first
    with pytest.raises(ObservationConflict) as err:
        store.put_observation("ann", "o-1", {"a": 0.6, "b": [1, 2]})
    assert err.value.existing == first
    store.put_observation("bob", "o-1", {"a": 1})  # ids are per opponent
    store.put_observation("ann", "o-0", {"a": 2})
    assert [o.observation_id for o in store.list_observations("ann")] == ["o-1", "o-0"]  # order received
    assert [o.observation_id for o in store.list_observations("ann", start=1)] == ["o-0"]  # the ones after a count
    assert store.list_observations("ann", start=2) == []
    assert store.count_observations("ann") == 2 and store.count_observations("carl") == 0
    assert store.get_observation("ann", "o-9") is None
    with pytest.raises(ValueError):
        store.put_observation("ann", "o-nan", {"a": float("nan")})  # JSON has no NaN
    store.close()


def save(store: Storage, plan_id: str, table_id: str, response: dict, created_at: datetime | None = None) -> None:
    store.start_plan(plan_id, table_id, {"plan": plan_id}, created_at=created_at)
    store.finish_plan(plan_id, response=response)


def test_plans_and_latest_by_table(db: Path) -> None:
    store = Storage.open(db)
    t0 = datetime(2026, 12, 13, 12, 0, tzinfo=UTC)
    save(store, "p1", "t1", {"q": 1.0}, created_at=t0)
    save(store, "p2", "t1", {"q": 2.0}, created_at=t0 + timedelta(seconds=1))
    save(store, "p3", "t2", {"q": 3.0}, created_at=t0 + timedelta(seconds=2))
    save(store, "p4", "t1", {"q": 4.0}, created_at=t0 + timedelta(seconds=1))  # same instant: later row wins
    store.start_plan("p5", "t1", {"plan": "p5"}, created_at=t0 + timedelta(seconds=9))  # queued: not "latest"
    store.start_plan("p6", "t1", {"plan": "p6"}, created_at=t0 + timedelta(seconds=9))
    store.finish_plan("p6", error="planner failed")  # failed: not "latest" either
    assert store.latest_plan("t1").plan_id == "p4"
    assert store.latest_plan("t2").response == {"q": 3.0}
    assert store.latest_plan("t3") is None
    p2 = store.get_plan("p2")
    assert p2.request == {"plan": "p2"} and p2.created_at == t0 + timedelta(seconds=1) and p2.status == "done"
    assert p2.finished_at >= p2.created_at
    assert store.get_plan("p5").status == "queued" and store.get_plan("p5").response is None
    assert store.run_plan("p5") and not store.run_plan("p5")  # queued → running, once
    assert store.get_plan("p5").status == "running"
    assert store.get_plan("p6").status == "failed" and store.get_plan("p6").error == "planner failed"
    with pytest.raises(sqlite3.IntegrityError):
        store.start_plan("p1", "t1", {})
    with pytest.raises(KeyError):
        store.finish_plan("p1", response={"q": 0.0})  # finished once, never again
    with pytest.raises(ValueError):
        store.finish_plan("p5")
    store.close()


def test_plans_left_running_fail_at_restart(db: Path) -> None:
    store = Storage.open(db)
    store.start_plan("p1", "t1", {})
    save(store, "p2", "t1", {"q": 1.0})
    store.close()
    store = Storage.open(db)
    assert store.fail_unfinished_plans() == 1
    assert store.get_plan("p1").status == "failed" and "interrupted" in store.get_plan("p1").error
    assert store.get_plan("p2").status == "done"
    store.close()


def test_idempotency_keys_history_and_tables(db: Path) -> None:
    store = Storage.open(db)
    _, fresh = store.start_plan("k1", "t1", {"a": 1}, idempotency_key="key-1")
    again, fresh_again = store.start_plan("k2", "t1", {"a": 1}, idempotency_key="key-1")
    assert fresh and not fresh_again and again.plan_id == "k1"  # the same key and request: the same plan
    assert store.plan_by_key("key-1", {"a": 1}).plan_id == "k1" and store.plan_by_key("key-2", {}) is None
    with pytest.raises(IdempotencyConflict):
        store.start_plan("k3", "t1", {"a": 2}, idempotency_key="key-1")
    with pytest.raises(IdempotencyConflict):
        store.plan_by_key("key-1", {"a": 2})
    store.start_plan("k4", "t2", {})
    store.start_plan("k5", "t2", {})  # no key: never a replay
    store.finish_plan("k5", error="cancelled", status="cancelled")
    assert [p.plan_id for p in store.list_plans("t2", 10)] == ["k5", "k4"]
    assert [p.plan_id for p in store.list_plans("t2", 1)] == ["k5"]
    assert [(t, n) for t, n, _ in store.list_tables()] == [("t2", 2), ("t1", 1)]
    assert store.get_plan("k5").status == "cancelled"
    store.close()


def test_a_version_0_database_is_migrated(db: Path) -> None:
    old = sqlite3.connect(db)
    old.executescript("""
        CREATE TABLE plans (id TEXT PRIMARY KEY, table_id TEXT NOT NULL,
            status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed')), request TEXT NOT NULL,
            response TEXT, error TEXT, created_at TEXT NOT NULL, finished_at TEXT);
        INSERT INTO plans VALUES ('old', 't1', 'done', '{}', '{"q":1}', NULL, '2026-12-01T00:00:00+00:00',
                                  '2026-12-01T00:00:01+00:00');
    """)
    old.close()
    store = Storage.open(db)
    assert store.get_plan("old").response == {"q": 1}
    store.start_plan("new", "t1", {}, idempotency_key="k")
    store.finish_plan("new", error="stopped", status="cancelled")  # a status version 0 refused
    store.close()
    assert Storage.open(db).get_plan("new").status == "cancelled"


def test_opponent_model_replace(db: Path) -> None:
    store = Storage.open(db)
    assert store.get_opponent_model("ann") is None
    store.save_opponent_model("ann", {"gamma": 0.5})
    store.save_opponent_model("ann", {"gamma": 0.3})
    assert store.get_opponent_model("ann").model == {"gamma": 0.3}
    store.close()


def test_everything_survives_reopening(db: Path) -> None:
    store = Storage.open(db)
    store.put_observation("ann", "o-1", {"a": 1})
    save(store, "p1", "t1", {"q": 1.0})
    store.save_opponent_model("ann", {"gamma": 0.5})
    # no close: a second connection (another process) sees every committed write at once
    reader = Storage.open(db)
    assert reader.get_observation("ann", "o-1").body == {"a": 1}
    assert reader.get_plan("p1").response == {"q": 1.0}
    assert reader.get_opponent_model("ann").model == {"gamma": 0.5}
    reader.close()
    store.close()


def test_concurrent_writers_lose_nothing(db: Path) -> None:
    store = Storage.open(db)
    other = Storage.open(db)  # a second connection contends for the write lock

    def write(s: Storage, tag: str) -> None:
        for k in range(50):
            s.put_observation("ann", f"{tag}-{k}", {"k": k})

    threads = [threading.Thread(target=write, args=(s, f"{tag}{i}")) for i in range(3) for s, tag in ((store, "a"), (other, "b"))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert store.count_observations("ann") == 300
    other.close()
    store.close()


def test_refuses_a_database_without_wal(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="WAL"):
        Storage.open(Path(":memory:"))  # SQLite keeps an in-memory journal: no durability
    with pytest.raises(sqlite3.OperationalError):
        Storage.open(tmp_path / "missing-folder" / "db.sqlite3")

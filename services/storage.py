"""Persistence: plans, observations of human strokes and fitted opponent models, in one
SQLite file (the only module that speaks SQL).

Durability: WAL journal with ``synchronous=FULL``; every write is its own committed
transaction before the method returns, so whatever the API acknowledged survives a kill of
the process (and, with FULL, a power cut).

Threads: FastAPI runs the endpoints in a thread pool.  ``Storage`` holds one connection
and serialises every use of it with a lock: the writes are tiny (one row), so one
connection is simpler than a pool and never sees ``database is locked`` from itself.
Other processes (a CLI reading the file) are fine thanks to WAL and the busy timeout.

Plans are recorded when accepted (``running``) and updated once when they finish (``done``
with the response, or ``failed`` with the error); a plan left running by a killed process is
marked failed at the next start (``fail_unfinished_plans``), so a poller never waits forever.

Bodies are stored as canonical JSON (sorted keys, no spaces), so two bodies are the same
observation exactly when their stored texts are equal.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

SCHEMA = """
CREATE TABLE IF NOT EXISTS plans (
    id          TEXT PRIMARY KEY,
    table_id    TEXT NOT NULL,
    status      TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed')),
    request     TEXT NOT NULL,
    response    TEXT,
    error       TEXT,
    created_at  TEXT NOT NULL,
    finished_at TEXT
);
CREATE INDEX IF NOT EXISTS plans_by_table ON plans (table_id, status, created_at);
CREATE TABLE IF NOT EXISTS observations (
    opponent_id     TEXT NOT NULL,
    observation_id  TEXT NOT NULL,
    body            TEXT NOT NULL,
    received_at     TEXT NOT NULL,
    PRIMARY KEY (opponent_id, observation_id)
);
CREATE TABLE IF NOT EXISTS opponent_models (
    opponent_id  TEXT PRIMARY KEY,
    model        TEXT NOT NULL,
    fitted_at    TEXT NOT NULL
);
"""
BUSY_TIMEOUT_MS = 5000


def canonical_json(obj: Any) -> str:
    """The stored text of a JSON body: sorted keys, no spaces, no NaN."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def utc_now() -> datetime:
    return datetime.now(UTC)


class ObservationConflict(Exception):
    """An observation id already holds a different body."""

    def __init__(self, existing: StoredObservation) -> None:
        super().__init__(f"observation {existing.observation_id!r} already exists with a different body")
        self.existing = existing


@dataclass(frozen=True)
class StoredObservation:
    opponent_id: str
    observation_id: str
    body: dict[str, Any]
    received_at: datetime


PLAN_RUNNING, PLAN_DONE, PLAN_FAILED = "running", "done", "failed"
INTERRUPTED = "interrupted: the service stopped before the plan finished"


@dataclass(frozen=True)
class StoredPlan:
    """A plan request and, once finished, its response (done) or error (failed)."""

    plan_id: str
    table_id: str
    status: str
    request: dict[str, Any]
    response: dict[str, Any] | None
    error: str | None
    created_at: datetime
    finished_at: datetime | None


@dataclass(frozen=True)
class StoredModel:
    opponent_id: str
    model: dict[str, Any]
    fitted_at: datetime


class Storage:
    """The repository over one SQLite file; open with ``Storage.open(path)``, close once."""

    def __init__(self, conn: sqlite3.Connection) -> None:
        self._conn = conn
        self._lock = threading.Lock()

    @classmethod
    def open(cls, path: Path) -> Storage:
        """Open (creating if needed) the database at ``path``; its folder must exist."""
        conn = sqlite3.connect(path, isolation_level=None, check_same_thread=False, timeout=BUSY_TIMEOUT_MS / 1000)
        mode = conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode.lower() != "wal":
            conn.close()
            raise ValueError(f"{path}: SQLite refused WAL mode (got {mode!r}); put data_dir on a local disk")
        conn.execute("PRAGMA synchronous=FULL")
        conn.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
        conn.executescript(SCHEMA)
        return cls(conn)

    def close(self) -> None:
        with self._lock:
            self._conn.close()

    def ping(self) -> bool:
        """True when the database answers a query (readiness probe)."""
        try:
            with self._lock:
                self._conn.execute("SELECT count(*) FROM sqlite_master").fetchone()
        except sqlite3.Error:
            return False
        return True

    # ------------------------------------------------------------ observations

    def put_observation(self, opponent_id: str, observation_id: str, body: dict[str, Any]) -> tuple[StoredObservation, bool]:
        """Store an observation once.  Returns (the stored record, True if new); the same id
        with the same body returns the first record and False; a different body raises
        ObservationConflict.  Committed before it returns."""
        text = canonical_json(body)
        now = utc_now()
        with self._lock:
            cur = self._conn.execute(
                "INSERT INTO observations (opponent_id, observation_id, body, received_at) VALUES (?, ?, ?, ?) "
                "ON CONFLICT (opponent_id, observation_id) DO NOTHING",
                (opponent_id, observation_id, text, now.isoformat()),
            )
            if cur.rowcount == 1:
                return StoredObservation(opponent_id, observation_id, json.loads(text), now), True
            row = self._conn.execute(
                "SELECT body, received_at FROM observations WHERE opponent_id = ? AND observation_id = ?",
                (opponent_id, observation_id),
            ).fetchone()
        existing = StoredObservation(opponent_id, observation_id, json.loads(row[0]), datetime.fromisoformat(row[1]))
        if row[0] != text:
            raise ObservationConflict(existing)
        return existing, False

    def get_observation(self, opponent_id: str, observation_id: str) -> StoredObservation | None:
        with self._lock:
            row = self._conn.execute(
                "SELECT body, received_at FROM observations WHERE opponent_id = ? AND observation_id = ?",
                (opponent_id, observation_id),
            ).fetchone()
        if row is None:
            return None
        return StoredObservation(opponent_id, observation_id, json.loads(row[0]), datetime.fromisoformat(row[1]))

    def list_observations(self, opponent_id: str) -> list[StoredObservation]:
        """All observations of one opponent in the order they were received (fitting data)."""
        with self._lock:
            rows = self._conn.execute(
                "SELECT observation_id, body, received_at FROM observations WHERE opponent_id = ? ORDER BY rowid",
                (opponent_id,),
            ).fetchall()
        return [StoredObservation(opponent_id, oid, json.loads(b), datetime.fromisoformat(t)) for oid, b, t in rows]

    def count_observations(self, opponent_id: str) -> int:
        with self._lock:
            return self._conn.execute("SELECT count(*) FROM observations WHERE opponent_id = ?", (opponent_id,)).fetchone()[0]

    # ------------------------------------------------------------ opponent models

    def save_opponent_model(self, opponent_id: str, model: dict[str, Any], fitted_at: datetime | None = None) -> StoredModel:
        """Store (replace) an opponent's fitted model."""
        fitted_at = fitted_at or utc_now()
        text = canonical_json(model)
        with self._lock:
            self._conn.execute(
                "INSERT INTO opponent_models (opponent_id, model, fitted_at) VALUES (?, ?, ?) "
                "ON CONFLICT (opponent_id) DO UPDATE SET model = excluded.model, fitted_at = excluded.fitted_at",
                (opponent_id, text, fitted_at.isoformat()),
            )
        return StoredModel(opponent_id, json.loads(text), fitted_at)

    def get_opponent_model(self, opponent_id: str) -> StoredModel | None:
        with self._lock:
            row = self._conn.execute(
                "SELECT model, fitted_at FROM opponent_models WHERE opponent_id = ?", (opponent_id,)
            ).fetchone()
        return None if row is None else StoredModel(opponent_id, json.loads(row[0]), datetime.fromisoformat(row[1]))

    # ------------------------------------------------------------ plans

    def start_plan(self, plan_id: str, table_id: str, request: dict[str, Any], created_at: datetime | None = None) -> StoredPlan:
        """Record an accepted plan request as running (ids are unique: reuse is an error)."""
        created_at = created_at or utc_now()
        req = canonical_json(request)
        with self._lock:
            self._conn.execute(
                "INSERT INTO plans (id, table_id, status, request, created_at) VALUES (?, ?, ?, ?, ?)",
                (plan_id, table_id, PLAN_RUNNING, req, created_at.isoformat()),
            )
        return StoredPlan(plan_id, table_id, PLAN_RUNNING, json.loads(req), None, None, created_at, None)

    def finish_plan(self, plan_id: str, response: dict[str, Any] | None = None, error: str | None = None) -> StoredPlan:
        """Store a running plan's response (done) or, with ``error``, its failure."""
        if (response is None) == (error is None):
            raise ValueError("finish_plan needs exactly one of response and error")
        status = PLAN_DONE if error is None else PLAN_FAILED
        text = None if response is None else canonical_json(response)
        with self._lock:
            cur = self._conn.execute(
                "UPDATE plans SET status = ?, response = ?, error = ?, finished_at = ? WHERE id = ? AND status = ?",
                (status, text, error, utc_now().isoformat(), plan_id, PLAN_RUNNING),
            )
        if cur.rowcount != 1:
            raise KeyError(f"no running plan {plan_id!r}")
        return self.get_plan(plan_id)

    def fail_unfinished_plans(self) -> int:
        """Mark plans left running by a stopped process as failed; returns how many.  Call
        once at start-up, before accepting plans (one service process per database)."""
        with self._lock:
            cur = self._conn.execute(
                "UPDATE plans SET status = ?, error = ?, finished_at = ? WHERE status = ?",
                (PLAN_FAILED, INTERRUPTED, utc_now().isoformat(), PLAN_RUNNING),
            )
        return cur.rowcount

    def get_plan(self, plan_id: str) -> StoredPlan | None:
        with self._lock:
            row = self._conn.execute(f"SELECT {_PLAN_COLUMNS} FROM plans WHERE id = ?", (plan_id,)).fetchone()
        return None if row is None else _plan(row)

    def latest_plan(self, table_id: str) -> StoredPlan | None:
        """The most recent finished (done) plan for a table (operators' suggestions view)."""
        with self._lock:
            row = self._conn.execute(
                f"SELECT {_PLAN_COLUMNS} FROM plans WHERE table_id = ? AND status = ? "
                "ORDER BY created_at DESC, rowid DESC LIMIT 1",
                (table_id, PLAN_DONE),
            ).fetchone()
        return None if row is None else _plan(row)


_PLAN_COLUMNS = "id, table_id, status, request, response, error, created_at, finished_at"


def _plan(row: tuple) -> StoredPlan:
    plan_id, table_id, status, req, resp, error, created, finished = row
    return StoredPlan(
        plan_id, table_id, status, json.loads(req), None if resp is None else json.loads(resp), error,
        datetime.fromisoformat(created), None if finished is None else datetime.fromisoformat(finished),
    )

"""Plan events for live followers (the dashboard's table view over SSE): published from the
plan runner's threads, delivered on each subscriber's event loop.

An event is ``{"event": "queued" | "started" | "finished", "plan_id", "table_id", "status"}``.
A subscriber's queue is bounded: a follower too slow to read loses the oldest events, never
the service's memory (the dashboard reloads the table's history at each event anyway).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

QUEUE_SIZE = 100


class PlanEvents:
    """A fan-out of plan events to subscribers, filtered by table (None: every table)."""

    def __init__(self) -> None:
        self._subscribers: set[tuple[asyncio.AbstractEventLoop, asyncio.Queue, str | None]] = set()
        self._lock = threading.Lock()

    def publish(self, event: dict[str, Any]) -> None:
        """Deliver ``event`` to every subscriber of its table; callable from any thread."""
        with self._lock:
            targets = [(loop, q) for loop, q, table in self._subscribers if table in (None, event["table_id"])]
        for loop, q in targets:
            try:
                loop.call_soon_threadsafe(_put, q, event)
            except RuntimeError:
                pass  # that subscriber's loop has closed

    @contextmanager
    def subscribe(self, table_id: str | None) -> Iterator[asyncio.Queue]:
        """A queue of the events of ``table_id``; call from the subscriber's event loop."""
        entry = (asyncio.get_running_loop(), asyncio.Queue(QUEUE_SIZE), table_id)
        with self._lock:
            self._subscribers.add(entry)
        try:
            yield entry[1]
        finally:
            with self._lock:
                self._subscribers.discard(entry)

    @property
    def subscribers(self) -> int:
        with self._lock:
            return len(self._subscribers)


def _put(q: asyncio.Queue, event: dict[str, Any]) -> None:
    if q.full():
        q.get_nowait()
    q.put_nowait(event)

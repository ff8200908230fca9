"""The bridge's two small pieces of state: the perception stream's ``Freshness`` (which
messages are stale) and the one-place ``Latest`` mailbox of the turn worker."""

from __future__ import annotations

import threading
from dataclasses import dataclass

from services.bridge.wire import BridgeError, PerceptionState


@dataclass
class Freshness:
    """The last accepted (seq, stamp) of the perception stream; see services.bridge.wire."""

    seq: int | None = None
    stamp: float | None = None

    def stale(self, seq: int, stamp: float) -> BridgeError | None:
        """Why (seq, stamp) is stale, or None."""
        if self.seq is None:
            return None
        if stamp < self.stamp:
            return BridgeError(type="stale", loc=["stamp"], msg=f"stamp {stamp!r} is older than the last accepted {self.stamp!r}")
        if seq == 0 and stamp == self.stamp:
            return BridgeError(type="stale", loc=["stamp"], msg=f"a new stream (seq 0) needs a stamp newer than {self.stamp!r}")
        if seq != 0 and seq <= self.seq:
            return BridgeError(type="stale", loc=["seq"], msg=f"seq {seq} is not above the last accepted {self.seq}")
        return None

    def accept(self, seq: int, stamp: float) -> None:
        self.seq, self.stamp = seq, stamp


class Latest:
    """A one-place mailbox: ``put`` replaces what waits; ``take`` blocks until something
    arrives or the box is closed (then None)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._item: PerceptionState | None = None
        self._closed = False

    def put(self, item: PerceptionState | None) -> None:
        with self._cond:
            self._item = item
            self._cond.notify()

    def take(self) -> PerceptionState | None:
        with self._cond:
            while self._item is None and not self._closed:
                self._cond.wait()
            item, self._item = self._item, None
            return None if self._closed else item

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

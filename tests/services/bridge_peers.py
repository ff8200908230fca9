"""Helpers of the Zenoh tests (test_bridge.py, test_sim_robot.py): real peer sessions on
loopback with explicit tcp/127.0.0.1 endpoints and multicast scouting off, and a collector
of the messages seen on a key."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Generic, TypeVar

from pydantic import BaseModel

from services.bridge import MessageError, ZenohSettings, decode

M = TypeVar("M", bound=BaseModel)

# A small, fast planner: depth 1, few candidates and samples (bridge --samples 2 ...).
TINY_TUNING = {"samples": 2, "candidates": 2, "intensities": (1.0,), "safeties": 1, "placements": 1}
TINY_FLAGS = ["--samples", "2", "--candidates", "2", "--intensities", "1.0", "--safeties", "1", "--placements", "1"]
WAIT_S = 60.0  # longest wait for one expected message


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def endpoint(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def loopback(listen: str = "tcp/127.0.0.1:0", connect: tuple[str, ...] = ()) -> ZenohSettings:
    """A peer that listens on loopback (so gossip can mesh every peer with every other)
    and connects to ``connect``; no multicast scouting."""
    return ZenohSettings(mode="peer", listen=listen, connect=",".join(connect), multicast_scouting=False)


@contextmanager
def session(settings: ZenohSettings) -> Iterator[Any]:
    """An open Zenoh session, closed explicitly on exit."""
    z = settings.open()
    try:
        yield z
    finally:
        z.close()


class Collector(Generic[M]):
    """Every message of type ``model`` published on ``key`` (undecodable ones in ``bad``)."""

    def __init__(self, z: Any, key: str, model: type[M]) -> None:
        self.model = model
        self.items: list[M] = []
        self.bad: list[bytes] = []
        self._cond = threading.Condition()
        self._sub = z.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        payload = sample.payload.to_bytes()
        with self._cond:
            try:
                self.items.append(decode(self.model, payload))
            except MessageError:
                self.bad.append(payload)
            self._cond.notify_all()

    def wait_for(self, pred: Callable[[M], bool], timeout: float = WAIT_S, nth: int = 0) -> M:
        """The ``nth`` (from 0) message, already seen or to come, that satisfies ``pred``."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                hits = [item for item in self.items if pred(item)]
                if len(hits) > nth:
                    return hits[nth]
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"no matching {self.model.__name__} within {timeout} s; seen: {self.items}")
                self._cond.wait(left)

    def snapshot(self) -> list[M]:
        with self._cond:
            return list(self.items)

    def close(self) -> None:
        self._sub.undeclare()


def wait_matching(publisher: Any, timeout: float = WAIT_S) -> None:
    """Block until ``publisher`` has a matching subscriber."""
    deadline = time.monotonic() + timeout
    while not publisher.matching_status.matching:
        if time.monotonic() > deadline:
            raise AssertionError("no subscriber matched the publisher")
        time.sleep(0.01)


def warm_kernels() -> None:
    """Compile (or load from numba's on-disk cache) every kernel a game uses, in this
    process, so the bridges and sim-robots under test — threads here, or processes that
    share NUMBA_CACHE_DIR — never compile inside a timeout."""
    from physics import Table
    from planner.agents import ModelHuman, RobotPlanner
    from planner.game.runner import play_game
    from planner.game.state import RulesConfig
    from planner.human.model import HumanModel
    from planner.search import PlanConfig
    from workers import LocalBackend

    backend = LocalBackend()
    robot = RobotPlanner(PlanConfig(depth=1, **TINY_TUNING), backend)
    play_game((robot, ModelHuman(HumanModel(), backend)), 1, Table.preset("8ft"), rules=RulesConfig(stroke_cap=6))

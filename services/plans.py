"""Running the service's plans: admission with bounded concurrency, off the event loop on
the configured simulation backend, every accepted plan persisted (GitHub issue 6).

- ``PlanRunner.submit`` admits a plan only while fewer than ``max_concurrent_plans`` run;
  otherwise it raises ``PlanBusy`` with a Retry-After estimate (the API answers 429).  There
  is no queue: memory stays bounded whatever the load, and a client (the robot) decides
  itself whether to retry or to play something else.
- Admitted plans run in a thread pool of exactly that many threads, each within its own
  time budget (the planner deepens iteratively and returns the deepest completed plan,
  planner.search).  Each is recorded as running when admitted and as done (or failed) when
  it ends, so ``GET /v1/plans/{id}`` can answer for it at any moment.
- ``compute_plan`` runs one plan: the checked GameState and the options' PlanConfig
  (``services.convert``) → ``planner.search.plan``; the runner stores its wire form.
"""

from __future__ import annotations

import logging
import math
import sqlite3
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor, wait

from planner.game.state import GameState
from planner.human.model import HumanModel
from planner.search import PlanResult, plan
from planner.simulation import SimulationBackend
from services import schemas as s
from services.convert import plan_config_from, plan_out
from services.metrics import Metrics
from services.storage import Storage, StoredPlan

log = logging.getLogger("robopool.plans")
Compute = Callable[[GameState, s.PlanOptions, HumanModel, SimulationBackend], PlanResult]


class PlanBusy(Exception):
    """Every plan slot is taken; ``retry_after`` (s) estimates when one frees."""

    def __init__(self, retry_after: int, limit: int) -> None:
        super().__init__(f"all {limit} plan slots are busy; retry after {retry_after} s")
        self.retry_after = retry_after


def compute_plan(game: GameState, options: s.PlanOptions, human: HumanModel, backend: SimulationBackend) -> PlanResult:
    """Plan for the player to move (the robot), SPEC §8."""
    return plan(game, plan_config_from(options, human), backend)


class PlanRunner:
    """Runs at most ``limit`` plans at once; see the module docstring."""

    def __init__(
        self, limit: int, storage: Storage, metrics: Metrics, backend: SimulationBackend, compute: Compute | None = None
    ) -> None:
        self.limit = limit
        self._storage = storage
        self._metrics = metrics
        self._backend = backend
        self._compute = compute or compute_plan
        self._pool = ThreadPoolExecutor(max_workers=limit, thread_name_prefix="plan")
        self._lock = threading.Lock()
        self._running: dict[str, tuple[float, Future]] = {}  # plan id -> (deadline, future)

    def submit(self, plan_id: str, request: s.PlanRequest, game: GameState, human: HumanModel) -> Future[StoredPlan]:
        """Admit and start a plan (``game``: its checked state); raises PlanBusy when no
        slot is free."""
        budget = request.options.time_budget_s
        with self._lock:
            if len(self._running) >= self.limit:
                raise PlanBusy(self._retry_after(), self.limit)
            future: Future[StoredPlan] = Future()
            self._running[plan_id] = (time.monotonic() + budget, future)
        try:
            self._storage.start_plan(plan_id, request.table_id, request.model_dump(mode="json"))
        except BaseException:
            with self._lock:
                del self._running[plan_id]
            raise
        self._metrics.plans_in_flight.inc()
        self._pool.submit(self._run, plan_id, request, game, human, future)
        return future

    def _retry_after(self) -> int:
        """Seconds until the earliest running plan's budget runs out (at least 1)."""
        now = time.monotonic()
        soonest = min(deadline for deadline, _ in self._running.values())
        return max(1, math.ceil(soonest - now))

    def _run(self, plan_id: str, request: s.PlanRequest, game: GameState, human: HumanModel, future: Future) -> None:
        started = time.perf_counter()
        try:
            result = self._compute(game, request.options, human, self._backend)
            created = self._storage.get_plan(plan_id).created_at
            response = plan_out(plan_id, request, game.table.name, result, created).model_dump(mode="json")
            stored = self._storage.finish_plan(plan_id, response=response)
            self._metrics.simulations.inc(result.stats.simulations)
        except Exception as err:  # a failed plan is recorded and reported, never lost
            log.exception("plan %s failed", plan_id)
            try:
                stored = self._storage.finish_plan(plan_id, error=f"{type(err).__name__}: {err}")
            except sqlite3.Error as store_err:  # the database closed under a plan at shutdown
                future.set_exception(store_err)
                return
        finally:
            self._metrics.plan_seconds.observe(time.perf_counter() - started)
            self._metrics.plans_in_flight.dec()
            with self._lock:
                self._running.pop(plan_id, None)
        future.set_result(stored)

    def in_flight(self) -> int:
        with self._lock:
            return len(self._running)

    def close(self, grace_s: float) -> None:
        """Stop admitting; wait up to ``grace_s`` for running plans (a plan still running
        after that is marked failed at the next start)."""
        with self._lock:
            self.limit = 0
            futures = [f for _, f in self._running.values()]
        wait(futures, timeout=grace_s)
        self._pool.shutdown(wait=False, cancel_futures=True)

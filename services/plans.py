"""Plans on the service: admission with bounded concurrency, running them off the event loop
on the configured simulation backend, persisting every accepted plan (GitHub issue 6).

- ``PlanRunner.submit`` admits a plan only while fewer than ``max_concurrent_plans`` run;
  otherwise it raises ``PlanBusy`` with a Retry-After estimate (the API answers 429).  There
  is no queue: memory stays bounded whatever the load, and a client (the robot) decides
  itself whether to retry or to play something else.
- Admitted plans run in a thread pool of exactly that many threads, each within its own
  time budget (the planner deepens iteratively and returns the deepest completed plan,
  planner.search).  Each is recorded as running when admitted and as done (or failed) when
  it ends, so ``GET /v1/plans/{id}`` can answer for it at any moment.
- ``compute_plan`` is the boundary: wire request → planner.rules.GameState and
  planner.search.PlanConfig → ``plan`` → wire response.
"""

from __future__ import annotations

import logging
import math
import sqlite3
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor, wait
from datetime import datetime
from typing import Any

from planner.human_model import HumanModel
from planner.rules import GameState, Group
from planner.search import PlanConfig, PlanResult, plan
from services import schemas as s
from services.metrics import Metrics
from services.storage import Storage, StoredPlan, utc_now
from workers.backend import SimulationBackend

log = logging.getLogger("robopool.plans")
Compute = Callable[[s.GameInput, s.PlanOptions, HumanModel, SimulationBackend], PlanResult]


class PlanBusy(Exception):
    """Every plan slot is taken; ``retry_after`` (s) estimates when one frees."""

    def __init__(self, retry_after: int, limit: int) -> None:
        super().__init__(f"all {limit} plan slots are busy; retry after {retry_after} s")
        self.retry_after = retry_after


def game_state_from(game: s.GameInput) -> GameState:
    """The planner's game state of a checked wire state."""
    return GameState(
        table=game.state, groups=(Group(game.groups[0]), Group(game.groups[1])), to_move=game.to_move,
        ball_in_hand=game.ball_in_hand, strokes=game.strokes, is_break=game.is_break,
        winner=None, draw=False, board=game.table,
    )


def plan_config_from(options: s.PlanOptions, human: HumanModel) -> PlanConfig:
    return PlanConfig(
        depth=options.depth, opponent_mode=options.opponent_mode, kinematic_mode=options.kinematic_mode,
        seed=options.seed, time_budget=options.time_budget_s, human=human,
    )


def compute_plan(game: s.GameInput, options: s.PlanOptions, human: HumanModel, backend: SimulationBackend) -> PlanResult:
    """Plan for the player to move (the robot), SPEC §8."""
    return plan(game_state_from(game), plan_config_from(options, human), backend)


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

    def submit(self, plan_id: str, request: s.PlanRequest, game: s.GameInput, human: HumanModel) -> Future[StoredPlan]:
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

    def _run(self, plan_id: str, request: s.PlanRequest, game: s.GameInput, human: HumanModel, future: Future) -> None:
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


# ---------------------------------------------------------------- wire forms


def suggestion_out(sg: Any) -> s.Suggestion:
    return s.Suggestion(
        stroke=s.stroke_out(sg.stroke), q=sg.q, ps=sg.ps, target_ball=sg.ball, pocket=sg.pocket, kind=sg.kind,
        cue_ball=None if sg.placement is None else list(sg.placement),
    )


def plan_out(plan_id: str, request: s.PlanRequest, table: str, result: PlanResult, created_at: datetime) -> s.PlanResponse:
    """The wire form of a finished plan (``table``: the preset it was planned on)."""
    best = suggestion_out(result.best)
    st = result.stats
    return s.PlanResponse(
        **best.model_dump(), plan_id=plan_id, table_id=request.table_id, status="done",
        created_at=created_at, finished_at=utc_now(), state=request.state.model_copy(update={"table": table}),
        options=request.options,
        foul=result.foul, repositioned=None if result.repositioned is None else list(result.repositioned),
        suggestions=[suggestion_out(sg) for sg in result.suggestions],
        stats=s.PlanStats(nodes=st.nodes, simulations=st.simulations, batches=st.batches, seconds=st.seconds,
                          depth=st.depth),
    )


def plan_status_out(stored: StoredPlan) -> s.PlanStatusOut:
    return s.PlanStatusOut(
        plan_id=stored.plan_id, table_id=stored.table_id, status=stored.status, error=stored.error,
        created_at=stored.created_at, finished_at=stored.finished_at,
    )

"""Stopping a search (SPEC §8 anytime; issue: the deadline holds): a stop event abandons
the search at its next chunk boundary; with a time budget the level in progress is cut
and the deepest completed depth comes back — exactly that depth's fixed-depth plan."""

from __future__ import annotations

import threading
import time

import pytest
from search_games import FREE, GAME

from planner.search import PlanCancelled, PlanConfig, plan
from planner.search.tree import MIN_CHUNK, SearchContext
from workers import LocalBackend


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


def test_a_set_stop_event_cancels_before_any_simulation(backend):
    stop = threading.Event()
    stop.set()
    with pytest.raises(PlanCancelled):
        plan(GAME, PlanConfig(depth=1, kinematic_mode=FREE), backend, stop=stop)


def test_stop_set_while_a_depth2_plan_runs_cancels_it(backend):
    stop = threading.Event()
    timer = threading.Timer(0.2, stop.set)  # a depth-2 plan of this position takes seconds
    timer.start()
    try:
        with pytest.raises(PlanCancelled):
            plan(GAME, PlanConfig(depth=2, kinematic_mode=FREE), backend, stop=stop)
    finally:
        timer.cancel()


def test_an_unset_stop_event_changes_nothing(backend):
    cfg = PlanConfig(depth=1, kinematic_mode=FREE, seed=3)
    chunked = plan(GAME, cfg, backend, stop=threading.Event())  # small chunks: the stop is looked at often
    assert chunked.suggestions == plan(GAME, cfg, backend).suggestions
    assert chunked.stats.batches > plan(GAME, cfg, backend).stats.batches


def test_the_budget_cuts_the_level_in_progress(backend):
    """B = 0.3 s against a depth-3 request: the answer is a completed shallower depth, equal
    to that depth's plan, and it comes back near the budget — not after the level (seconds
    of simulation) that was in progress (a generous bound; the real figure is in
    bench/RESULTS.md)."""
    cfg = PlanConfig(depth=3, kinematic_mode=FREE, time_budget=0.3, seed=2)
    began = time.perf_counter()
    result = plan(GAME, cfg, backend)
    elapsed = time.perf_counter() - began
    assert result.stats.depth < 3
    fixed = plan(GAME, PlanConfig(depth=result.stats.depth, kinematic_mode=FREE, seed=2), backend)
    assert result.suggestions == fixed.suggestions
    assert elapsed < 0.3 + 2.0


def test_chunks_follow_the_measured_rate():
    ctx = SearchContext(GAME, PlanConfig(depth=1), LocalBackend(), deadline=time.perf_counter() + 60)
    assert ctx.chunk() == MIN_CHUNK  # nothing measured yet
    ctx.rate = 1e6  # strokes per second
    assert ctx.chunk() == 20_000  # 20 ms of work
    ctx.rate = 10.0
    assert ctx.chunk() == MIN_CHUNK
    assert SearchContext(GAME, PlanConfig(depth=1), LocalBackend(), None).chunk() == PlanConfig().max_batch

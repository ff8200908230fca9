"""The last level settled group by group (planner.search.finish): the plan does not depend
on how the level is cut, in which order the groups run, or on the groups travelling as
pickles to another context (what a Ray worker does); a group out of time says so, and the
budget still holds."""

from __future__ import annotations

import pickle
import time
from itertools import pairwise

import pytest
from search_games import FREE, GAME

from planner.search import PlanConfig, plan
from planner.search.expand import NODE_GROUP
from planner.search.finish import GROUPS_PER_WORKER, NodeGroup, Shared, cuts, settle_group
from workers import LocalBackend


class MappingBackend(LocalBackend):
    """An in-process backend that also runs planner work (``map``, as ``RayBackend`` does):
    ``width`` parts at a time in its own contexts, the parts pickled there and back like
    Ray's object store would, run last part first."""

    def __init__(self, width: int) -> None:
        super().__init__()
        self.width = width
        self.parts = 0

    def map(self, fn, shared, parts, check=None):
        out = [None] * len(parts)
        for i in reversed(range(len(parts))):
            if check is not None:
                check()
            done = fn(pickle.loads(pickle.dumps(shared)), pickle.loads(pickle.dumps(parts[i])), LocalBackend())
            out[i] = pickle.loads(pickle.dumps(done))
        self.parts += len(parts)
        return out


@pytest.mark.parametrize(("n", "width"), [(1, 1), (5, 1), (285, 2), (285, 40), (1000, 3), (90_000, 40)])
def test_a_level_is_cut_into_small_contiguous_groups_several_per_worker(n, width):
    c = cuts(n, width)
    sizes = [b - a for a, b in pairwise(c)]
    assert c[0] == 0 and c[-1] == n and min(sizes) >= 1
    assert max(sizes) <= NODE_GROUP and max(sizes) - min(sizes) <= 1
    assert len(sizes) >= min(n, GROUPS_PER_WORKER * width)


@pytest.mark.parametrize("config", [
    {"opponent_mode": "predictive", "kinematic_mode": "with-repositioning"},
    {"opponent_mode": "rational", "kinematic_mode": "without-repositioning"},
])
def test_the_plan_is_the_same_mapped_for_other_opponents_and_robots(config):
    cfg = PlanConfig(depth=2, seed=4, **config)
    mapped, local = plan(GAME, cfg, MappingBackend(3)), plan(GAME, cfg, LocalBackend())
    assert (mapped.suggestions, mapped.repositioned, mapped.foul) == (local.suggestions, local.repositioned, local.foul)
    assert (mapped.stats.nodes, mapped.stats.simulations) == (local.stats.nodes, local.stats.simulations)


@pytest.fixture(scope="module")
def in_process():
    return {seed: plan(GAME, PlanConfig(depth=2, seed=seed, kinematic_mode=FREE), LocalBackend()) for seed in (1, 2)}


@pytest.mark.parametrize(("width", "seed"), [(1, 1), (2, 2), (7, 1), (500, 2)])
def test_the_plan_does_not_depend_on_how_the_last_level_is_cut(in_process, width, seed):
    backend = MappingBackend(width)
    mapped = plan(GAME, PlanConfig(depth=2, seed=seed, kinematic_mode=FREE), backend)
    local = in_process[seed]
    assert mapped.suggestions == local.suggestions  # exact floats
    assert (mapped.stats.nodes, mapped.stats.simulations) == (local.stats.nodes, local.stats.simulations)
    assert backend.parts >= min(width, 3)  # the level went out in groups


def test_a_group_out_of_time_says_so():
    shared = Shared(GAME, PlanConfig(depth=2, seed=3, kinematic_mode=FREE))
    nodes = ((GAME.replace(to_move=1), (0, 0), False), (GAME, (1, 0), True))
    done = settle_group(shared, NodeGroup(nodes), LocalBackend())
    assert not done.out_of_time and done.values.shape == (2,) and done.simulations > 0
    assert settle_group(shared, NodeGroup(nodes, until=time.time()), LocalBackend()).out_of_time


def test_the_budget_holds_when_the_last_level_is_mapped():
    """B = 0.3 s against depth 3: the answer is a completed shallower depth, equal to that
    depth's plan (a generous wall bound; the figures are in bench/RESULTS.md)."""
    cfg = PlanConfig(depth=3, kinematic_mode=FREE, time_budget=0.3, seed=2)
    began = time.perf_counter()
    result = plan(GAME, cfg, MappingBackend(4))
    elapsed = time.perf_counter() - began
    assert result.stats.depth < 3
    fixed = plan(GAME, PlanConfig(depth=result.stats.depth, kinematic_mode=FREE, seed=2), LocalBackend())
    assert result.suggestions == fixed.suggestions
    assert elapsed < 0.3 + 2.0

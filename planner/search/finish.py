"""The last level of a search, a group of nodes at a time (SPEC §8, §11).

Below the last prepared level every node's subtree is its own: its candidates, their
simulated samples, the rules' verdicts and the leaf values need nothing from any other
node, and the parent needs back only the node's value V.  ``finish_level`` therefore hands
the level over in groups: to the backend's workers when the backend can run planner work
(``map``, as ``workers.RayBackend`` does), so the driver no longer prepares, judges and
values ~300 nodes in series while the cluster waits; in this process otherwise.  Each
group is settled by the same ``settle`` (``prepare_level``, ``expand`` of the last level,
``backup``), so a plan is the same, bit for bit, wherever its groups ran and however the
level was cut.

A worker builds its own ``SearchContext`` from a ``Shared`` (the root and the config, sent
once a level) and its ``NodeGroup``; it counts nodes, simulations and backend calls into a
``Settled`` that the driver adds up.  With a deadline the group carries the plan's deadline
as wall-clock time, so a group that waited in a worker's queue does not run past it, and a
worker out of time answers ``Settled.out_of_time``.  The driver's own clock still decides: it
stops waiting at its deadline or when its stop event is set.  The workers do not see the
stop event: each finishes the group it is on (at most ``NODE_GROUP`` nodes, ~0.3 s of
work here) and gets no other.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from physics import Table, TableState
from planner.game.state import GameState, Group
from planner.robot.reach import KinematicMode
from planner.search.backup import backup
from planner.search.config import PlanConfig
from planner.search.expand import NODE_GROUP, expand, prepare_level
from planner.search.tree import Deadline, Node, SearchContext
from planner.simulation import SimulationBackend

#: Groups per worker of a backend that maps (``cuts``).
GROUPS_PER_WORKER = 3


@dataclass(frozen=True)
class Shared:
    """What every group of a level needs: the root (its table and the robot's seat) and the config."""

    root: GameState
    config: PlanConfig


@dataclass(frozen=True)
class NodeGroup:
    """Nodes of the last level: (game, path, robot's turn) each; ``until``: the plan's
    deadline as wall-clock time (``time.time()``; None: no deadline)."""

    nodes: tuple[tuple[GameState, tuple[int, ...], bool], ...]
    until: float | None = None


@dataclass(frozen=True)
class Settled:
    """The values V of a group's nodes (in order) and what settling them counted."""

    values: np.ndarray
    nodes: int
    simulations: int
    batches: int
    out_of_time: bool = False


def settle(ctx: SearchContext, nodes: list[Node]) -> np.ndarray:
    """Prepare, simulate and back up ``nodes`` as the tree's last level: their values V."""
    prepare_level(ctx, nodes)
    expand(ctx, nodes, last=True)
    return np.array([backup(ctx, n) for n in nodes], dtype=np.float64)


def settle_group(shared: Shared, group: NodeGroup, backend: SimulationBackend) -> Settled:
    """``settle`` a group on ``backend`` in a context of its own (what a worker runs)."""
    deadline = None if group.until is None else time.perf_counter() + (group.until - time.time())
    ctx = SearchContext(shared.root, shared.config, backend, deadline)
    nodes = [Node(game, path, turn) for game, path, turn in group.nodes]
    try:
        values = settle(ctx, nodes)
    except Deadline:
        return Settled(np.zeros(0), ctx.nodes, ctx.simulations, ctx.batches, out_of_time=True)
    return Settled(values, ctx.nodes, ctx.simulations, ctx.batches)


def cuts(n: int, width: int) -> list[int]:
    """Where a level of ``n`` nodes is cut for ``width`` workers: into contiguous groups, at
    least ``GROUPS_PER_WORKER`` per worker (a slow one is balanced by the others) and of at
    most ``NODE_GROUP`` nodes (so a worker that must stop has little left of its group)."""
    groups = min(n, max(GROUPS_PER_WORKER * width, -(-n // NODE_GROUP)))
    return [n * i // groups for i in range(groups + 1)]


def finish_level(ctx: SearchContext, level: list[Node]) -> None:
    """Settle the last prepared level: each node's ``settled`` value, on the backend's
    workers when it maps and has workers (``width`` ≥ 1), else here ``NODE_GROUP`` nodes at
    a time."""
    if not level:
        return
    mapper = getattr(ctx.backend, "map", None)
    width = int(getattr(ctx.backend, "width", 0)) if mapper is not None else 0
    if width < 1:
        for lo in range(0, len(level), NODE_GROUP):
            ctx.check_time()
            group = level[lo:lo + NODE_GROUP]
            for node, value in zip(group, settle(ctx, group), strict=True):
                node.settled = float(value)
        return
    bounds = list(pairwise(cuts(len(level), width)))
    until = None if ctx.deadline is None else time.time() + (ctx.deadline - time.perf_counter())
    groups = [NodeGroup(tuple((n.game, n.path, n.robot_turn) for n in level[a:b]), until) for a, b in bounds]
    ctx.check_time()
    results = mapper(settle_group, Shared(ctx.root_game, ctx.cfg), groups, ctx.check_time)
    for (a, b), done in zip(bounds, results, strict=True):
        ctx.nodes += done.nodes
        ctx.simulations += done.simulations
        ctx.batches += done.batches
        if done.out_of_time:
            raise Deadline
        for node, value in zip(level[a:b], done.values, strict=True):
            node.settled = float(value)


def warm(backend: SimulationBackend) -> None:
    """Load every kernel that settling a group uses (from numba's cache, or compile it), so a
    worker's first group costs what the others do: two small nodes settled, one of them with
    ball in hand, for a robot with and without its reach."""
    table = Table.preset("8ft")
    balls = TableState.from_positions({0: (0.6, 0.6), 1: (1.2, 0.5), 2: (0.9, 1.0), 9: (1.8, 0.9), 8: (1.5, 0.3)})
    game = GameState(balls=balls, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False, strokes=6,
                     is_break=False, winner=None, draw=False, table=table)
    nodes = ((game, (0, 0), True), (game.replace(to_move=1, ball_in_hand=True), (0, 1), False))
    for mode in (KinematicMode.WITHOUT_CONSTRAINTS, KinematicMode.WITHOUT_REPOSITIONING):
        settle_group(Shared(game, PlanConfig(depth=2, kinematic_mode=mode)), NodeGroup(nodes), backend)

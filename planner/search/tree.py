"""The search tree's nodes and the context every step of a search shares (SPEC §8).

``SearchContext`` holds what one search of one root needs: its config, the simulation
backend, the judges of both players' pot chances, the leaf-shot geometry, the counters and
the deadline; ``Node`` one decision state of the tree.  The steps are functions over them:
``expand`` (a level's strokes per backend call), ``leaves``, ``backup``, ``finish`` (the last
level a group of nodes at a time, here or on the backend's workers), ``deepening``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from physics import BatchResult
from planner.game.skill import PlayerSkill
from planner.game.state import GameState
from planner.search.config import OpponentMode, PlanConfig
from planner.shots.actions import Actions
from planner.shots.grid import GridGeometry
from planner.shots.judge import Judge, JudgeKind
from planner.simulation import SimulationBackend


class Deadline(Exception):
    """The time budget ran out inside a level (raised at a chunk boundary)."""


class PlanCancelled(Exception):
    """The caller asked the search to stop (its ``stop`` event was set)."""


#: With a deadline, a level's strokes go to the backend in chunks sized from the measured
#: throughput to take about this long, so the budget is checked often enough to hold
#: (results do not depend on the chunking).
CHUNK_SECONDS = 0.02
MIN_CHUNK = 64  # strokes


@dataclass(eq=False)
class Node:
    game: GameState
    path: tuple[int, ...]
    robot_turn: bool
    stances: list[GameState] = field(default_factory=list)
    placements: list[tuple[float, float] | None] = field(default_factory=list)
    actions: Actions = field(default_factory=Actions.empty)
    rows: np.ndarray | None = None  # level rows, (n_actions, K)
    predicted: int | None = None  # predictive mode: the human's predicted action
    forced: float | None = None  # value of a node without a stroke (robot cannot reach)
    settled: float | None = None  # V of a last-level node, settled by ``finish`` (here or on a worker)
    repositioned: tuple[float, float] | None = None
    value: float = 0.0
    q: np.ndarray | None = None
    reward: np.ndarray | None = None  # (n_actions, K) R of each sample
    child_values: np.ndarray | None = None  # (n_actions, K) V of each sample's state
    fouled: np.ndarray | None = None  # (n_actions, K) whether each sample was a foul
    children: list[Node] | None = None  # row order: action-major, sample-minor



class SearchContext:
    """One search's shared state; the tree's steps read it and count into it."""

    def __init__(self, game: GameState, config: PlanConfig, backend: SimulationBackend,
                 deadline: float | None, stop: threading.Event | None = None) -> None:
        self.root_game = game
        self.cfg = config
        self.backend = backend
        self.deadline = deadline
        self.stop = stop
        self.rate: float | None = None  # strokes per second the backend has delivered
        # the leaf grid runs in this process: on as many numba threads as an in-process
        # backend was given (a remote backend's workers are elsewhere: one)
        self.threads = max(1, int(getattr(backend, "threads", 1)))
        self.robot = game.to_move
        p = config.params
        self.table = game.table
        self.geom = GridGeometry.build(self.table, p, config.profile)
        self.robot_judge = Judge(JudgeKind.ROBOT, config.robot, constrained=config.constrained, profile=config.profile)
        if config.opponent_mode == OpponentMode.RATIONAL:
            self.human_judge = Judge(JudgeKind.RATIONAL, config.human.skill)
        else:
            self.human_judge = Judge(JudgeKind.HUMAN, config.human.skill, config.human)
        self.fixed_samples: int | None = None  # K for every node while set (the root's halving)
        self.simulations = 0
        self.batches = 0
        self.nodes = 0

    def check_time(self) -> None:
        """Raise PlanCancelled if asked to stop, Deadline if the budget is spent."""
        if self.stop is not None and self.stop.is_set():
            raise PlanCancelled
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise Deadline

    def chunk(self) -> int:
        """Strokes per backend call: ``max_batch``, or with a deadline (or a stop event) as
        many as the backend runs in ``CHUNK_SECONDS``."""
        if self.deadline is None and self.stop is None:
            return self.cfg.max_batch
        if self.rate is None:
            return min(self.cfg.max_batch, MIN_CHUNK)
        return int(min(self.cfg.max_batch, max(MIN_CHUNK, self.rate * CHUNK_SECONDS)))

    def judge(self, robot_turn: bool) -> Judge:
        return self.robot_judge if robot_turn else self.human_judge

    def skill(self, robot_turn: bool) -> PlayerSkill:
        return self.cfg.robot if robot_turn else self.cfg.human.skill

    def robot_to_move(self, game: GameState) -> bool:
        return game.to_move == self.robot

    def gamma(self, robot_turn: bool) -> float:
        return self.cfg.robot.gamma if robot_turn else self.cfg.human.gamma

    def samples(self, n_actions: int) -> int:
        """K at a node of n_actions: ``samples``, raised so the node gets about
        ``node_budget`` simulations when it has few actions (``fixed_samples`` while set)."""
        if self.fixed_samples is not None:
            return self.fixed_samples
        return max(self.cfg.samples, self.cfg.budget // max(n_actions, 1))

    def noise(self, path: tuple[int, ...], rows: int) -> np.ndarray:
        """Standard normals (rows, 4) of the node at ``path``: a Philox stream keyed by
        (seed, path), read in (candidate, sample) order."""
        ss = np.random.SeedSequence(self.cfg.seed, spawn_key=path)
        return np.random.Generator(np.random.Philox(ss)).standard_normal((rows, 4))

    def run(self, starts: np.ndarray, start_index: np.ndarray, strokes: np.ndarray) -> BatchResult:
        parts = []
        lo = 0
        while lo < len(strokes):
            self.check_time()
            step = self.chunk()
            began = time.perf_counter()
            parts.append(self.backend.run(self.table, self.cfg.params, starts, start_index[lo:lo + step],
                                          strokes[lo:lo + step], check=self.check_time))
            took = time.perf_counter() - began
            n = len(parts[-1])
            if took > 0:
                self.rate = n / took if self.rate is None else 0.5 * (self.rate + n / took)
            lo += step
            self.batches += 1
        self.simulations += len(strokes)
        return BatchResult.concat(parts)

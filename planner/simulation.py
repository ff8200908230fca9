"""The seam between the planner and where simulations run (SPEC §11): the
``SimulationBackend`` protocol the planner types its backends with, and ``LocalBackend``,
the in-process implementation (``workers`` adds Ray and the choice between them).

The planner hands whole batches — a tree level or a large chunk of it — to a
``SimulationBackend``; it never loops over strokes in Python.  A backend may also run
planner work on its workers: with ``map(fn, shared, parts, check)`` and ``width`` (as
``workers.RayBackend`` has) the search sends it its last level in groups of nodes
(``planner.search.finish``); without them that level is settled in this process.  A batch is K strokes, each
starting from one of S table positions.  Every backend must return exactly what
``physics.simulate_batch`` returns for the same inputs: plans never depend on the backend.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from physics import BatchResult, Params, Table, simulate_batch


@runtime_checkable
class SimulationBackend(Protocol):
    """Runs batches of strokes.  Implementations: ``LocalBackend``, ``workers.RayBackend``.

    Optional, outside the protocol: ``map(fn, shared, parts, check) -> list`` and ``width``
    (workers, 0 for none), for a backend whose workers can run planner work
    (``planner.search.finish``).  A wrapper around a backend must forward both, or the
    planner settles its last level in its own process (the same plan, slower on a cluster).
    """

    name: str

    def run(
        self,
        table: Table,
        params: Params,
        starts: np.ndarray,
        start_index: np.ndarray,
        strokes: np.ndarray,
        check: Callable[[], None] | None = None,
    ) -> BatchResult:
        """Simulate strokes (K, 4) from ``starts[start_index]`` ((S, 16, 2), (K,)).

        Inputs are trusted (built by the planner); no validation is repeated.  ``check``:
        a backend that waits on other processes calls it between its waits (the plan's
        deadline and stop event raise from it); one that computes in-process ignores it.
        """
        ...

    def ready(self) -> bool:
        """True when the backend can run a batch now (used by readiness probes)."""
        ...

    def close(self) -> None: ...


class LocalBackend:
    """Simulates in this process, optionally on several numba threads (same results)."""

    name = "local"

    def __init__(self, threads: int = 1) -> None:
        if threads < 1:
            raise ValueError(f"threads must be at least 1, got {threads}")
        self.threads = threads
        self.simulations = 0

    def run(self, table: Table, params: Params, starts: np.ndarray, start_index: np.ndarray, strokes: np.ndarray,
            check: Callable[[], None] | None = None) -> BatchResult:
        self.simulations += len(strokes)
        return simulate_batch(
            table, starts, strokes, params, start_index=start_index, threads=self.threads, validate=False
        )

    def ready(self) -> bool:
        return True

    def close(self) -> None:
        pass

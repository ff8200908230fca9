"""In-process backend: calls the compiled batch kernel directly."""

from __future__ import annotations

import numpy as np

from physics import BatchResult, Params, Table, simulate_batch


class LocalBackend:
    """Simulates in this process, optionally on several numba threads (same results)."""

    name = "local"

    def __init__(self, threads: int = 1) -> None:
        if threads < 1:
            raise ValueError(f"threads must be at least 1, got {threads}")
        self.threads = threads
        self.simulations = 0

    def run(self, table: Table, params: Params, starts: np.ndarray, start_index: np.ndarray, strokes: np.ndarray) -> BatchResult:
        self.simulations += len(strokes)
        return simulate_batch(
            table, starts, strokes, params, start_index=start_index, threads=self.threads, validate=False
        )

    def ready(self) -> bool:
        return True

    def close(self) -> None:
        pass

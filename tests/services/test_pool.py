"""Plan worker processes load a plan's compiled kernels before their first job, so the
first plan's time budget is spent planning, not compiling (services.pool, issue 15)."""

from __future__ import annotations

from services.pool import BackendSpec, ProcessExecutor


def kernels_loaded(backend, stop) -> dict[str, int]:
    """A job: how many compiled versions of the plan's kernels this worker holds."""
    from physics import engine
    from planner.shots import grid

    return {name: len(getattr(mod, name).overloads) for mod, name in (
        (engine, "batch_serial"), (grid, "_best"), (grid, "_best_hand"))}


def test_a_worker_is_warm_before_its_first_job():
    executor = ProcessExecutor(BackendSpec("local"), 1)
    try:
        loaded = executor.call("probe", kernels_loaded)
    finally:
        executor.close()
    # a fresh spawned process holds none until it plans (without the warm-up this fails)
    assert all(n >= 1 for n in loaded.values()), loaded

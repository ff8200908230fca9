"""Load a plan's compiled kernels before the first plan that has a time budget.

A fresh process compiles or loads from numba's cache every kernel a plan touches (the
batched simulator, serial and threaded; the leaf grid, plain and ball in hand; reach) on
its first use, and starts numba's thread pool: a first plan with ``time_budget`` 1 s took
4.7–5.9 s here, the budget spent loading code.  ``warm_up`` runs two small plans that touch
them all — a post-break rack and the same rack with the cue ball in hand — so a worker can
do it before it takes jobs.  It changes nothing a later plan computes.
"""

from __future__ import annotations

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game
from planner.search.config import PlanConfig
from planner.search.deepening import plan
from planner.simulation import SimulationBackend

#: A small tree with every kind of node (pots, safeties, ball-in-hand placements, leaves).
WARM_CONFIG = PlanConfig(depth=1, samples=2, candidates=2, intensities=(1.0,), safeties=1, placements=2,
                         node_budget=0, kinematic_mode="without-repositioning")


def warm_up(backend: SimulationBackend, table: Table | None = None) -> None:
    """Two small plans on rack 1 after its break: as it lies, and with ball in hand."""
    table = table or Table.preset("8ft")
    game = new_game(table, 1)
    game, _ = apply_shot(game, simulate(table, game.balls, break_stroke(table, game.balls)))
    if game.over:
        return
    plan(game, WARM_CONFIG, backend)
    plan(game.replace(ball_in_hand=True), WARM_CONFIG, backend)

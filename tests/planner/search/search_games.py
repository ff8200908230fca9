"""Positions the search tests plan: an open table of seven object balls, solids to move."""

from __future__ import annotations

from physics import Table, TableState
from planner.game.state import GameState, Group

TABLE = Table.preset("8ft")
OPEN = {0: (0.55, 0.55), 1: (0.25, 0.25), 2: (0.95, 0.95), 3: (1.5, 0.8), 9: (1.9, 0.3), 10: (2.0, 0.9),
        11: (1.2, 0.3), 8: (1.6, 0.55)}
GAME = GameState(balls=TableState.from_positions(OPEN), groups=(Group.SOLIDS, Group.STRIPES), to_move=0,
                 ball_in_hand=False, strokes=10, is_break=False, winner=None, draw=False, table=TABLE)
FREE = "without-constraints"

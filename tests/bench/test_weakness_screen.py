"""The weakness screen (bench/weakness_screen.py): believing the truth's own model changes
no decision and costs nothing; the tables it screens are mid-game, robot to move."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.weakness_screen import screen, tables
from physics import CUE
from planner.game.state import Group
from workers import LocalBackend


def test_believing_the_default_model_changes_nothing():
    games = tables(3, 5)
    assert all(g.to_move == 0 and not g.is_break and g.groups == (Group.SOLIDS, Group.STRIPES)
               and g.balls.has(CUE) for g in games)
    out = screen(games, "without-constraints", "control", LocalBackend(), "human-like")
    assert out["decisions"] == 3 and out["changed_share"] == 0.0
    assert out["regret_mean"] == 0.0 and out["absent"] == 0

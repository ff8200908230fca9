"""The cost screen (bench/cost_screen.py): the default never differs from itself, regret
under the reference is never negative, and a cheaper halving simulates less."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.cost_screen import VARIANTS, screen
from bench.weakness_screen import tables
from workers import LocalBackend


def test_the_screen_measures_the_variants_against_a_reference():
    games = tables(3, 8)
    names = ("default", "halving_samples=1", "root_safeties=18")
    out = screen(games, "without-constraints", 22, LocalBackend(), {n: VARIANTS[n] for n in names})
    assert out["decisions"] == 3
    v = out["variants"]
    assert v["default"]["changed_share"] == 0.0
    for name in names:
        assert v[name]["regret_mean"] is None or v[name]["regret_mean"] >= 0.0
        assert 0.0 <= v[name]["changed_share"] <= 1.0
    assert v["halving_samples=1"]["simulations_median"] < v["default"]["simulations_median"]
    assert v["root_safeties=18"]["simulations_median"] < v["default"]["simulations_median"]

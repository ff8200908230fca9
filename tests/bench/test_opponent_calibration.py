"""The calibration's games are distinct: two human-like players of one truth are the same
agent, so a rack replayed with the breaker swapped is the same game (the noise is keyed by
the seed and the stroke's number) — each calibration game has a rack of its own."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.opponent_calibration import calibration_tasks
from workers import LocalBackend


def test_a_swapped_breaker_replays_the_game_so_every_game_has_its_own_rack():
    backend = LocalBackend()
    tasks = calibration_tasks(4, None)
    assert len({t.payload.seed for t in tasks}) == 4 and [t.payload.breaker for t in tasks] == [0, 1, 0, 1]
    first, second = (t.payload.run(backend)["pots"] for t in tasks[:2])
    assert first and second and first != second
    # the premise: the first rack with the breaker swapped replays the first game pot for pot
    swapped = type(tasks[0].payload)(tasks[0].payload.seed, 1, None).run(backend)["pots"]
    assert [p[:3] for p in swapped] == [p[:3] for p in first]

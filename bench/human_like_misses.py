"""Why does the human-like opponent miss the pots its fp says it always makes?  Two
``HumanLike`` players of one ground truth (the paper's player one) play ``--games`` games on
racks from 7 100 000 (no study's, nor the calibration's); every chosen pot with p* = 1
(fp(κh) ≥ 0.999) that missed is re-simulated from its state and put in one class:

- ``empty``: the shot's simulated AAD is empty at the impulse played (no aim pots);
- ``aim``: the planned aim does not pot at the planned impulse (for the opponent before
  commit ``0031a96``, which aimed at the AAD's centre: a hole splits the AAD);
- ``impulse noise``: the executed angle with the planned impulse would have potted;
- ``angle noise``: the planned angle with the executed impulse would have potted;
- ``both``: neither alone.

Prints JSON (``bench.report``): pots at p* = 1, potted, and the misses per class.
Usage: python bench/human_like_misses.py [--games 200]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np

from physics import Table, simulate_batch
from planner.agents import HumanLike
from planner.game.runner import play_game
from planner.human.model import HumanModel
from planner.shots.candidates import candidate_shots
from planner.shots.simulated_aad import pot_mask, simulated_aad
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit

SEED0 = 7_100_000


def classify(table: Table, truth: HumanModel, turn, backend) -> str | None:
    """The class of one recorded pot at p* = 1 ("potted" or a miss's), None for other strokes."""
    if turn.number == 0 or turn.ball is None or turn.executed is None:
        return None
    state = turn.struck_from()
    cands = candidate_shots(table, state, [turn.ball])
    rows = np.flatnonzero(cands.pocket == turn.pocket)
    r = int(rows[0])
    if truth.pocket_probability(cands.d1[r], cands.d2[r], cands.cut_angle[r]) < 0.999:
        return None

    def pots(angle: float, impulse: float) -> bool:
        stroke = np.array([[angle, impulse, turn.executed[2], turn.executed[3]]], dtype=np.float64)
        batch = simulate_batch(table, state, stroke)
        return bool(pot_mask(batch, cands.ball[[r]], cands.pocket[[r]], cands.first_ball[[r]])[0])

    (angle, impulse), (planned_angle, planned_impulse) = turn.executed[:2], turn.planned[:2]
    if pots(angle, impulse):
        return "potted"
    aad = simulated_aad(table, state, cands, impulse=planned_impulse, rows=rows, backend=backend)
    if aad.empty[r]:
        return "empty"
    if not pots(planned_angle, planned_impulse):
        return "aim"
    if pots(angle, planned_impulse):
        return "impulse noise"
    if pots(planned_angle, impulse):
        return "angle noise"
    return "both"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=200)
    args = ap.parse_args()
    truth, backend, table = HumanModel(), LocalBackend(), Table.preset("8ft")
    counts: Counter[str] = Counter()
    for i in range(args.games):
        players = (HumanLike(truth, backend), HumanLike(truth, backend))
        for turn in play_game(players, SEED0 + i, table, breaker=i % 2).strokes:
            what = classify(table, truth, turn, backend)
            if what is not None:
                counts[what] += 1
    emit({"pots_at_certainty": sum(counts.values()), "potted": counts.pop("potted", 0), "missed": dict(counts)},
         args)


if __name__ == "__main__":
    main()

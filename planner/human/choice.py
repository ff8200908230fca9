"""How the modelled human chooses (SPEC §7): the stroke c that maximises the human's own
perceived value one stroke ahead, Q̃h(c) = Ph(c) · (1 + γh · max_c' Ph(c' | S'_c)), S'_c the
table after c is played as planned (simulated without noise).  γh = 0 picks the stroke the
human perceives as easiest.

``choice_terms`` returns Ph(c) and max Ph(c' | S'_c) per candidate from one batch of
noise-free simulations, so a whole γh grid is evaluated without simulating again (the
maximum-likelihood fit of γh, eq. (18), uses that).  ``HumanChooser`` is the choice at a
game state: the pots a human weighs and their terms.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from physics import DEFAULT_PARAMS, Params
from planner.game.rules import judge_batch
from planner.game.state import GameState, target_masks
from planner.human.model import HumanModel
from planner.shots.actions import Actions, pot_actions
from planner.shots.grid import GridGeometry, best_shot
from planner.shots.judge import Judge, JudgeKind
from planner.simulation import SimulationBackend

HUMAN_CANDIDATES = 8  # pots a model human weighs


@dataclass(frozen=True, eq=False)
class ChoiceTerms:
    """Per candidate (n,): ph_now = Ph(c); ph_next = max Ph(c' | S'_c), 0 unless c, played
    as planned, pots legally and the human keeps the turn."""

    ph_now: np.ndarray
    ph_next: np.ndarray

    def values(self, gamma: float) -> np.ndarray:
        """Q̃h(c) for one γh."""
        return self.ph_now * (1.0 + gamma * self.ph_next)

    def choose(self, gamma: float) -> int:
        """The predicted choice: argmax Q̃h (ties: the lowest index)."""
        return int(np.argmax(self.values(gamma)))


def best_next_probability(
    model: HumanModel, geom: GridGeometry, positions: np.ndarray, masks: np.ndarray
) -> np.ndarray:
    """(K,) max Ph over the shots of K positions for the given target masks."""
    return best_shot(geom, positions, masks, np.zeros(len(positions), bool), model.kernel_code())


def choice_terms(
    game: GameState,
    planned: np.ndarray,
    ph_now: np.ndarray,
    model: HumanModel,
    backend: SimulationBackend,
    geom: GridGeometry,
    params: Params = DEFAULT_PARAMS,
) -> ChoiceTerms:
    """The terms of Q̃h for candidates ``planned`` (n, 4) with Ph ``ph_now`` (n,) at
    ``game`` (the human to move, cue ball on the table): one noise-free batch."""
    n = len(planned)
    if n == 0:
        return ChoiceTerms(np.zeros(0), np.zeros(0))
    starts = game.balls.positions[None].copy()
    batch = backend.run(game.table, params, starts, np.zeros(n, np.int64), np.ascontiguousarray(planned))
    judged = judge_batch(game, batch)
    keep = judged.keeps_turn
    ph_next = np.zeros(n)
    if keep.any():
        rows = np.flatnonzero(keep)
        player = np.full(len(rows), game.to_move)
        masks = target_masks(batch.final_positions[rows], judged.groups[rows], player)
        ph_next[rows] = best_next_probability(model, geom, batch.final_positions[rows], masks)
    return ChoiceTerms(np.asarray(ph_now, dtype=np.float64), ph_next)


@dataclass
class HumanChooser:
    """The pots ``model``'s human weighs at a game state and their Q̃h terms (the best
    ``candidates`` pots by Ph, noise-free next states simulated on ``backend``)."""

    model: HumanModel
    backend: SimulationBackend
    params: Params = DEFAULT_PARAMS
    candidates: int = HUMAN_CANDIDATES
    _geom: dict = field(default_factory=dict, repr=False)

    @property
    def judge(self) -> Judge:
        return Judge(JudgeKind.HUMAN, self.model.skill, self.model)

    def geometry(self, game: GameState) -> GridGeometry:
        """The leaf-shot geometry of the game's table (built once per table: keyed by the
        table's dimensions, so equal tables share it and no other table ever gets it)."""
        key = game.table
        if key not in self._geom:
            self._geom[key] = GridGeometry.build(game.table, self.params)
        return self._geom[key]

    def options(self, game: GameState) -> tuple[Actions, ChoiceTerms]:
        """The pots weighed at ``game`` (cue ball on the table) and their Q̃h terms."""
        pots = pot_actions(game.table, game.balls, game.target_mask(), self.judge, self.candidates, (1.0,),
                           self.params)
        terms = choice_terms(game, pots.strokes, pots.prob, self.model, self.backend, self.geometry(game),
                             self.params)
        return pots, terms

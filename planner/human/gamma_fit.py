"""The human's discount γh by maximum likelihood from recorded decisions (SPEC §7; paper
eq. (18), Fig. 5): each decision's options and Q̃h terms under a model, the likelihood
over a γh grid, its maximum and plateau."""


from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from physics import DEFAULT_PARAMS, Params, Table, TableState
from planner.game.state import GameState
from planner.human.choice import ChoiceTerms, HumanChooser
from planner.human.data.jsonl import GROUPS
from planner.human.data.strokes import Decision, StrokeLog
from planner.human.model import HumanModel

GAMMA_GRID = np.linspace(0.0, 1.0, 101)


def decision_game(decision: Decision) -> GameState:
    """The game position of a recorded decision: its balls on its table, the chooser to
    move (player 0) with its group, cue ball already placed, no stroke played yet."""
    group = GROUPS[decision.group]
    return GameState(
        balls=TableState.from_positions(decision.balls), groups=(group, group.other), to_move=0,
        ball_in_hand=False, strokes=0, is_break=False, winner=None, draw=False, table=Table.preset(decision.table),
    )


@dataclass(frozen=True, eq=False)
class DecisionOptions:
    """One recorded decision as the choice model sees it: the candidate pots (ball,
    pocket (n,)), their Q̃h terms, and ``chosen``, the candidate the player chose (−1
    when it is not among them: mispredicted at every γh)."""

    ball: np.ndarray
    pocket: np.ndarray
    terms: ChoiceTerms
    chosen: int

    def predicted(self, gammas) -> np.ndarray:
        """(G,) the predicted candidate per γh (argmax of Q̃h, ties to the lowest index,
        as ``ChoiceTerms.choose``)."""
        g = np.asarray(gammas, dtype=np.float64)
        return np.argmax(self.terms.ph_now[None, :] * (1.0 + g[:, None] * self.terms.ph_next[None, :]), axis=1)


def decision_options(
    decisions: Sequence[Decision], model: HumanModel, backend, params: Params = DEFAULT_PARAMS
) -> list[DecisionOptions]:
    """The options of every decision under ``model``'s Ph (its γh is not used): one
    noise-free batch per decision (``HumanChooser.options``), so any γh grid is evaluated
    without simulating again.  Decisions with no pot on offer are dropped."""
    human = HumanChooser(model, backend, params)
    out = [options_at(human, decision_game(dec), dec.ball, dec.pocket) for dec in decisions]
    return [o for o in out if o is not None]


def options_at(human: HumanChooser, game: GameState, ball: int, pocket: int) -> DecisionOptions | None:
    """The options ``human`` weighs at ``game`` with the pot (ball, pocket) as the choice
    made; None when no pot is on offer."""
    pots, terms = human.options(game)
    if len(pots) == 0:
        return None
    match = np.flatnonzero((pots.ball == ball) & (pots.pocket == pocket))
    return DecisionOptions(pots.ball, pots.pocket, terms, int(match[0]) if len(match) else -1)


def _argmax_plateau(values: np.ndarray) -> tuple[int, int]:
    """First and last index of the longest run of entries equal to the maximum (the
    first such run on ties)."""
    top = values == values.max()
    best, run_start, best_len = (0, 0), None, 0
    for i, t in enumerate(np.append(top, False)):
        if t and run_start is None:
            run_start = i
        elif not t and run_start is not None:
            if i - run_start > best_len:
                best, best_len = (run_start, i - 1), i - run_start
            run_start = None
    return best


@dataclass(frozen=True)
class GammaFit:
    """(18): L(γh), the share of decisions whose choice the model predicts, on ``gammas``;
    ``gamma`` the estimate — the middle of the longest run of γh at the maximum share (the
    share is piecewise constant in γh, so its maximum is an interval); ``interval`` that
    run's ends; ``covered``: decisions whose choice was among the candidates."""

    gammas: tuple[float, ...]
    share: tuple[float, ...]
    gamma: float
    interval: tuple[float, float]
    n_decisions: int
    covered: int

    @property
    def best_share(self) -> float:
        return max(self.share)

    def to_dict(self) -> dict[str, Any]:
        return {"gamma": self.gamma, "interval": list(self.interval), "best_share": self.best_share,
                "n_decisions": self.n_decisions, "covered": self.covered,
                "gammas": list(self.gammas), "share": list(self.share)}


def gamma_likelihood(options: Sequence[DecisionOptions], gammas=GAMMA_GRID) -> GammaFit:
    """L(γh) over ``gammas`` (sorted, in [0, 1]) and its maximiser (18)."""
    g = np.asarray(gammas, dtype=np.float64)
    if g.ndim != 1 or g.size == 0 or not np.all(np.diff(g) > 0) or g[0] < 0 or g[-1] > 1:
        raise ValueError("gammas must be a non-empty increasing grid in [0, 1]")
    if not options:
        raise ValueError("no recorded decision with a pot on offer: γh cannot be fitted")
    hits = np.zeros(g.size)
    for opt in options:
        if opt.chosen >= 0:
            hits += opt.predicted(g) == opt.chosen
    share = hits / len(options)
    lo, hi = _argmax_plateau(share)
    return GammaFit(
        gammas=tuple(float(v) for v in g), share=tuple(float(v) for v in share),
        gamma=float(0.5 * (g[lo] + g[hi])), interval=(float(g[lo]), float(g[hi])),
        n_decisions=len(options), covered=sum(o.chosen >= 0 for o in options),
    )


def fit_gamma(
    log: StrokeLog, model: HumanModel, backend, *, gammas=GAMMA_GRID, params: Params = DEFAULT_PARAMS
) -> GammaFit:
    """(18) from the decisions recorded in one player's stroke log, under ``model``'s Ph."""
    decisions = [s.decision for s in log.strokes if s.decision is not None]
    if not decisions:
        raise ValueError(f"{log.source}: field 'decision': no stroke records its decision; γh needs them")
    return gamma_likelihood(decision_options(decisions, model, backend, params), gammas)

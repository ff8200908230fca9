"""Online adaptation to one opponent (beyond the paper; its §VII names it as future
work): after every observed human stroke the robot's human model is updated, and the
next plan uses it.

- γh: a posterior over a grid.  A decision's likelihood under γh is that of a player who
  makes the model's choice (argmax Q̃h, SPEC §7) but lapses with probability ε to a pot
  drawn uniformly from the n on offer: P(chosen | γh) = (1 − ε) [chosen = predicted(γh)]
  + ε / n.  One noise-free batch per decision gives the prediction for the whole grid
  (``HumanChooser.options``, as the offline fit (18) uses); the choice is judged with the
  model's current fp and κh.
- fp: refitted after every observed stroke by maximum likelihood on the strokes seen so
  far plus ``prior_strokes`` pseudo-strokes that follow the prior fp (fractional
  outcomes on a κh grid): a MAP estimate that starts at the prior and moves as evidence
  comes in (``map_fp``).

- weaknesses by stroke feature (SPEC §7.4): the pots seen with their features are refitted
  by ``feature_fit.fit_features`` once ``FEATURE_MIN_POTS`` have been seen and then after
  every ``FEATURE_EVERY`` more; where the fit finds a weakness the model plans with it and
  the fp fitted with it (the MAP fp otherwise).  ``found`` is the last fit, with its evidence.

``OnlineHumanModel.model()`` is the HumanModel to plan with: γh the posterior mean.  The
agents that use it in games are in ``planner.experiments.adaptation``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from physics import DEFAULT_PARAMS, Params
from planner.game.agent import Action
from planner.game.state import GameState, place_cue_ball
from planner.human.choice import HumanChooser
from planner.human.data.strokes import StrokeLog, StrokeRecord, record_fields
from planner.human.feature_fit import FeatureFit, fit_features
from planner.human.gamma_fit import DecisionOptions, options_at
from planner.human.model import HumanModel
from planner.human.pocket_fit import LAPSE_MAX, fit_capped_line_mle
from planner.shots.candidates import candidate_shots
from planner.shots.difficulty import human_difficulty
from planner.shots.features import shot_features
from planner.shots.probability import PocketProbabilityMap
from planner.simulation import SimulationBackend

GAMMA_GRID = np.linspace(0.0, 1.0, 21)
FEATURE_MIN_POTS = 100  # pots with features before the first feature fit
FEATURE_EVERY = 25  # pots between two feature fits
LAPSE = 0.2
PRIOR_STROKES = 20.0
_PRIOR_KAPPA = np.linspace(0.3, 3.0, 10)  # where the prior fp's pseudo-strokes lie
_PRIOR_CAP_KAPPA = 10.0  # where the prior's ceiling's pseudo-strokes lie (past any saturation)


def choice_likelihood(option: DecisionOptions, gammas: np.ndarray, lapse: float) -> np.ndarray:
    """(G,) P(the recorded choice | γh) of a player who lapses with probability ``lapse``
    to a uniform pick among the n pots on offer; a choice not on offer counts as one
    more option, the same at every γh."""
    n = len(option.ball)
    if option.chosen < 0:
        return np.full(len(gammas), lapse / (n + 1))
    return (1.0 - lapse) * (option.predicted(gammas) == option.chosen) + lapse / n


def map_fp(prior: PocketProbabilityMap, kappa_h, pocketed, prior_strokes: float = PRIOR_STROKES,
           start: PocketProbabilityMap | None = None) -> PocketProbabilityMap:
    """The MAP fp of strokes of difficulty ``kappa_h`` that ``pocketed`` or not: maximum
    likelihood over them plus ``prior_strokes`` pseudo-strokes following ``prior`` (their
    outcomes its probabilities on a κh grid) and as many again at κh = ``_PRIOR_CAP_KAPPA``,
    far past any saturation, potting at the prior's ceiling (a prior on the lapse rate,
    so one easy miss moves it by about 1 / prior_strokes, not to its bound); searched
    from ``start`` (default ``prior``).  Its ceiling is 1 − the fitted lapse rate
    (``fit_capped_line_mle``; the bound on λ is widened to the prior's own when that is
    lower)."""
    start = prior if start is None else start
    kappa_h = np.asarray(kappa_h, dtype=np.float64)
    x = np.concatenate([_PRIOR_KAPPA, [_PRIOR_CAP_KAPPA], kappa_h])
    y = np.concatenate([prior(_PRIOR_KAPPA), [prior.ceiling], np.asarray(pocketed, dtype=np.float64)])
    w = np.concatenate([np.full(_PRIOR_KAPPA.size, prior_strokes / _PRIOR_KAPPA.size), [prior_strokes],
                        np.ones(kappa_h.size)])
    lapse_max = max(LAPSE_MAX, 1.0 - prior.ceiling)
    slope, intercept, lapse = fit_capped_line_mle(x, y, (start.slope, start.intercept, 1.0 - start.ceiling),
                                                  weights=w, lapse_max=lapse_max)
    return PocketProbabilityMap(slope, intercept, prior.difficulty, ceiling=1.0 - lapse)


@dataclass
class OnlineHumanModel:
    """The robot's running model of one opponent, starting from ``prior``.

    adapt_gamma / adapt_fp switch the two updates; ``gammas`` the γh grid (uniform prior);
    ``lapse`` ε of the choice likelihood; ``prior_strokes`` the weight of the prior fp.
    """

    prior: HumanModel = field(default_factory=HumanModel)
    backend: SimulationBackend | None = None
    adapt_gamma: bool = True
    adapt_fp: bool = True
    gammas: np.ndarray = field(default_factory=lambda: GAMMA_GRID.copy())
    lapse: float = LAPSE
    prior_strokes: float = PRIOR_STROKES
    params: Params = DEFAULT_PARAMS

    def __post_init__(self) -> None:
        g = np.asarray(self.gammas, dtype=np.float64)
        if g.ndim != 1 or g.size == 0 or g.min() < 0 or g.max() > 1:
            raise ValueError("gammas must be a non-empty grid in [0, 1]")
        if not 0.0 < self.lapse <= 1.0:
            raise ValueError(f"lapse must lie in (0, 1], got {self.lapse!r}")
        if not self.prior_strokes > 0:
            raise ValueError(f"prior_strokes must be > 0, got {self.prior_strokes!r}")
        if self.adapt_gamma and self.backend is None:
            raise ValueError("adapting γh needs a simulation backend (the decisions' next-turn terms)")
        self.gammas = g
        self.log_posterior = np.zeros(g.size)
        self.kappa_seen: list[float] = []
        self.pocketed_seen: list[bool] = []
        self.decisions = 0  # pot decisions seen
        self.weighed = 0  # of them, those with an option to weigh (in the γh posterior)
        self._fp = self.prior.fp
        self.feature_records: list[StrokeRecord] = []  # the pots seen with their features
        self.found: FeatureFit | None = None  # the last feature fit
        self._fitted_at = 0  # feature records when it ran
        self._pending_record: StrokeRecord | None = None
        self._pending: int | None = None  # the ball of the last human pot attempt not yet settled
        self._pending_kappa = 0.0

    # ------------------------------------------------------------------ the model to plan with

    @property
    def posterior(self) -> np.ndarray:
        """The normalised posterior over ``gammas``."""
        p = np.exp(self.log_posterior - self.log_posterior.max())
        return p / p.sum()

    @property
    def gamma(self) -> float:
        """The posterior mean of γh (the prior's γh until a decision has been weighed, or
        when not adapting it)."""
        if not self.adapt_gamma or self.weighed == 0:
            return self.prior.gamma
        return float(self.posterior @ self.gammas)

    def model(self) -> HumanModel:
        if self.found is not None and self.found.found:
            return replace(self.prior, gamma=self.gamma, fp=self.found.fp,
                           weaknesses=tuple(self.prior.weaknesses) + self.found.weaknesses)
        return replace(self.prior, gamma=self.gamma, fp=self._fp)

    # ------------------------------------------------------------------ updates

    def observe_decision(self, game: GameState, ball: int, pocket: int) -> None:
        """A pot chosen by the human at ``game`` (to move, cue ball on the table)."""
        self.decisions += 1
        if not self.adapt_gamma:
            return
        option = options_at(HumanChooser(self.model(), self.backend, self.params), game, ball, pocket)
        if option is not None:
            self.log_posterior += np.log(choice_likelihood(option, self.gammas, self.lapse))
            self.weighed += 1

    def observe_outcome(self, kappa_h: float, pocketed: bool, record: StrokeRecord | None = None) -> None:
        """A human stroke of difficulty κh (15) and whether it potted: refit fp; ``record``
        (its stroke record, with its features) feeds the feature fit."""
        self.kappa_seen.append(float(kappa_h))
        self.pocketed_seen.append(bool(pocketed))
        if not self.adapt_fp:
            return
        self._fp = map_fp(self.prior.fp, self.kappa_seen, self.pocketed_seen, self.prior_strokes, start=self._fp)
        if record is None or record.features is None or record.cue is None:
            return
        self.feature_records.append(replace(record, pocketed=bool(pocketed)))
        n = len(self.feature_records)
        if n >= FEATURE_MIN_POTS and n - self._fitted_at >= (FEATURE_EVERY if self._fitted_at else 0):
            self.found = fit_features(StrokeLog(tuple(self.feature_records), "online"), self.prior.coeffs,
                                      start=self._fp)
            self._fitted_at = n

    # ------------------------------------------------------------------ wiring into games

    def settle(self, game: GameState) -> None:
        """Resolve the last human pot attempt from the state that followed it: potted when
        its ball left the table and the next player has no ball in hand (no foul)."""
        if self._pending is None:
            return
        ball, self._pending = self._pending, None
        if game.strokes == 0:  # a new game began: the outcome was the end of the last one
            return
        potted = not game.balls.has(ball) and not game.ball_in_hand
        record, self._pending_record = self._pending_record, None
        self.observe_outcome(self._pending_kappa, potted, record)

    def watch(self, game: GameState, action: Action) -> None:
        """The human is about to play ``action`` at ``game``."""
        if action.ball is None or action.pocket is None or action.stroke is None or game.is_break:
            return
        if game.ball_in_hand:
            game = place_cue_ball(game, action.placement, self.params)
        self.observe_decision(game, action.ball, action.pocket)
        shots = candidate_shots(game.table, game.balls, [action.ball], self.params)
        row = np.flatnonzero((shots.pocket == action.pocket) & (shots.via < 0))
        if len(row):
            r = row[0]
            coeffs = self.prior.coeffs
            self._pending_kappa = float(human_difficulty(shots.d1[r], shots.d2[r], shots.cut_angle[r], coeffs))
            self._pending = action.ball
            features = shot_features(game.table, shots, [r], action.stroke.angle, action.stroke.impulse, self.params)
            self._pending_record = StrokeRecord("online", pocketed=False,
                                                **record_fields(features, action.stroke.as_array()))

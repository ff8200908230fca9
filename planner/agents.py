"""Players with one interface, for games, studies and the simulated robot (SPEC §8, §10).

An agent decides (``act``); the game runner executes the decision with the agent's noise
(``skill``) and, for a robot, its reach (``reach``: the kinematic mode enforced at
execution; None for a human).

- ``RobotPlanner``: the search of ``planner.search``.
- ``ModelHuman``: a simulated human who chooses by the human decision model (SPEC §7) with
  its γh and pots with the human's noise.
- ``HumanLike``: the studies' opponent (SPEC §10): it chooses as ``ModelHuman`` and pots
  with the probability its ground truth gives, fp(κh) times its weaknesses' factors
  (SPEC §7.4), its angular noise set per shot; ``persona`` builds one by name
  (``planner.human.personas``: ``human-like``, ``rail-shy``, ``short-reach``,
  ``cut-weak``, ``never-safe``).
- ``Greedy``: the stroke with the highest Ps now (no look-ahead).
- ``RandomLegal``: a random stroke among the pots and safeties on offer.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from physics import DEFAULT_PARAMS, Params, Stroke
from planner.game.agent import Action
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.game.state import GameState, free_spot, place_cue_ball
from planner.human.choice import HUMAN_CANDIDATES, HumanChooser
from planner.human.model import HumanModel
from planner.human.personas import ALWAYS_POT, persona_model
from planner.robot.reach import KinematicMode
from planner.search import PlanConfig, plan
from planner.search.breaks import searched_break
from planner.shots.actions import Actions, best_placements, pot_actions, safety_actions
from planner.shots.candidates import candidate_shots
from planner.shots.difficulty import human_difficulty
from planner.shots.features import shot_features
from planner.shots.geometric_aad import default_impulse
from planner.shots.grid import GridGeometry
from planner.shots.judge import Judge, JudgeKind
from planner.shots.pot_set import matched_noise
from planner.shots.safeties import legal_safeties_many
from planner.shots.simulated_aad import simulated_aad
from planner.simulation import LocalBackend, SimulationBackend

SAFETY_SCREEN = 8  # noisy plays that rank a simulated player's own safeties


def _break(game: GameState, skill: PlayerSkill, params: Params) -> Action:
    """The player's searched break (``planner.game.breaks``; a human reaches everywhere)."""
    _, stroke, spot = searched_break(game, skill, None, params)
    return Action(stroke, spot)


def _stroke(row: np.ndarray) -> Stroke:
    return Stroke(float(row[0]), float(row[1]), float(row[2]), float(row[3]))


@dataclass
class RobotPlanner:
    """The robot: plans with ``config`` (its seed replaced per decision) on ``backend``."""

    config: PlanConfig
    backend: SimulationBackend
    name: str = "robot"

    @property
    def skill(self) -> PlayerSkill:
        return self.config.robot

    @property
    def reach(self) -> KinematicMode:
        return self.config.kinematic_mode

    def act(self, game: GameState, seed: int) -> Action:
        result = plan(game, replace(self.config, seed=seed), self.backend)
        if result.foul:
            return Action(None, plan=result)
        best = result.best
        return Action(best.stroke, best.placement, best.ball, best.pocket, result, result.repositioned,
                      q=best.q, ps=best.ps)


@dataclass
class ModelHuman:
    """A simulated human: Q̃h choice (SPEC §7, ``planner.human.choice``) over its best
    ``candidates`` pots; a safety when nothing can be potted.  Deterministic given the
    game state."""

    model: HumanModel
    backend: SimulationBackend
    params: Params = DEFAULT_PARAMS
    candidates: int = HUMAN_CANDIDATES
    name: str = "model-human"
    reach: None = None

    def __post_init__(self) -> None:
        self.chooser = HumanChooser(self.model, self.backend, self.params, self.candidates)

    @property
    def skill(self) -> PlayerSkill:
        return self.model.skill

    def act(self, game: GameState, seed: int) -> Action:
        if game.is_break:
            return _break(game, self.skill, self.params)
        judge = self.chooser.judge
        game, placement = _take_ball_in_hand(game, judge, self.chooser.geometry(game), self.params)
        pots, terms = self.chooser.options(game)
        if len(pots):
            k = terms.choose(self.model.gamma)
            return Action(_stroke(pots.strokes[k]), placement, int(pots.ball[k]), int(pots.pocket[k]))
        return _safety(game, judge, placement, self.params, self.backend)


@dataclass
class HumanLike(ModelHuman):
    """A simulated human that behaves like the measured ones (SPEC §10): it chooses by
    Q̃h with its own γh (as ``ModelHuman``), and executes each pot with the angular noise
    σ* under which its pot probability equals its ground-truth curve p* = fp(κh(shot)):
    aimed at the centre of the widest potting interval of the shot's simulated AAD at the
    planned impulse, σ* solves Ps(σ*) = p* over the simulated pot set, its impulse noise
    integrated (``planner.shots.pot_set.matched_noise``, clamped into
    ``MATCHED_SIGMA_RANGE``).  Where the AAD is empty at the planned impulse it plays the
    pot at the first of ``SPEEDS`` × that impulse (within its skill's range) that has one,
    as a player who sees the ball would not get there would; where none has (or no stroke
    near the AAD pots at any impulse its noise gives), it keeps its planned stroke and its
    skill's σθ.  The impulse noise stays its skill's σp and misses
    stay physical (simulated).  ``model`` is its ground truth (default: the paper's player
    one): p* = fp(κh) times the factors of its weaknesses that apply to the stroke
    (``planner.shots.features`` of the planned stroke).  Safeties and the break are played
    with its skill.  ``always_pot`` (the ``never-safe`` persona): where it would play a
    safety it attempts a pot instead — its Q̃h choice when it weighs any, else the pot
    that looks easiest (largest κh) among every direct shot on the table with a cut below
    90°, blocked or not."""

    name: str = "human-like"
    always_pot: bool = False
    SPEEDS = (1.0, 1.5, 2.0, 0.7)

    def act(self, game: GameState, seed: int) -> Action:
        action = super().act(game, seed)
        if game.is_break or action.stroke is None and not self.always_pot:
            return action
        at = game if action.placement is None else place_cue_ball(game, action.placement, self.params)
        if action.ball is None and self.always_pot:
            action = self.any_pot(at, action)
        if action.ball is None:
            return action
        return self.matched(at, action)

    def any_pot(self, game: GameState, action: Action) -> Action:
        """A pot in place of ``action`` (a safety or no stroke) at ``game`` (cue ball placed):
        the Q̃h choice among the pots weighed, else the direct shot with the largest κh
        among all of them (its ghost-ball aim, its default impulse); ``action`` when no
        target has any."""
        pots, terms = self.chooser.options(game)
        if len(pots):
            k = terms.choose(self.model.gamma)
            return replace(action, stroke=_stroke(pots.strokes[k]), ball=int(pots.ball[k]), pocket=int(pots.pocket[k]))
        targets = [b for b in range(1, 16) if game.target_mask() >> b & 1 and game.balls.has(b)]
        cands = candidate_shots(game.table, game.balls, targets, self.params)
        with np.errstate(invalid="ignore"):
            rows = np.flatnonzero((cands.via < 0) & np.isfinite(cands.aim_angle) & np.isfinite(cands.d1)
                                  & np.isfinite(cands.d2) & (cands.cut_angle < 0.5 * np.pi))  # a cut past 90° cannot pot
        if len(rows) == 0:
            return action
        ease = human_difficulty(cands.d1[rows], cands.d2[rows], cands.cut_angle[rows], self.model.coeffs)
        r = int(rows[np.argmax(ease)])
        impulse = float(default_impulse(cands.take(np.array([r])), self.params, self.model.skill)[0])
        return replace(action, stroke=Stroke(float(cands.aim_angle[r]), impulse), ball=int(cands.ball[r]),
                       pocket=int(cands.pocket[r]))

    def matched(self, game: GameState, action: Action) -> Action:
        """``action`` (a pot at ``game``, cue ball placed) aimed and carrying the matched
        noise σ*."""
        skill = self.model.skill
        cands = candidate_shots(game.table, game.balls, [action.ball], self.params)
        rows = np.flatnonzero(cands.pocket == action.pocket)
        r = int(rows[0])
        s = action.stroke
        tried: list[float] = []
        for speed in self.SPEEDS:
            impulse = s.impulse if speed == 1.0 else float(np.clip(speed * s.impulse, skill.p_min, skill.p_max))
            if impulse in tried:
                continue
            tried.append(impulse)
            res = simulated_aad(game.table, game.balls, cands, self.params, impulse=impulse, rows=rows,
                                backend=self.backend)
            if not res.empty[r]:
                break
        else:
            return action
        target = float(self.truth(game, cands, r, s.angle, impulse))
        matched = matched_noise(game.table, game.balls, cands, res, r, target, skill, self.params,
                                backend=self.backend)
        if matched is None:
            return action
        aim, sigma = matched
        return replace(action, stroke=Stroke(aim, impulse, s.side, s.top), skill=replace(skill, sigma_theta=sigma))

    def truth(self, game: GameState, cands, r: int, angle: float, impulse: float) -> float:
        """p* of row ``r`` of ``cands`` played at ``angle`` with ``impulse``: fp(κh) times
        the factors of the model's weaknesses that apply."""
        ph = self.model.pocket_probability(cands.d1[r], cands.d2[r], cands.cut_angle[r])
        if not self.model.weaknesses:
            return float(ph)
        return float(self.model.weighed(np.atleast_1d(ph), shot_features(game.table, cands, [r], angle, impulse,
                                                                         self.params))[0])


def persona(name: str, backend: SimulationBackend, params: Params = DEFAULT_PARAMS,
            truth: HumanModel | None = None) -> HumanLike:
    """The ``HumanLike`` opponent of persona ``name`` (``planner.human.personas.PERSONAS``)
    on ``truth`` (default: the paper's player one), named after the persona."""
    return HumanLike(persona_model(name, truth), backend, params, name=name, always_pot=name in ALWAYS_POT)


def _safety(game: GameState, judge: Judge, placement, params: Params, backend: SimulationBackend) -> Action:
    """The player's own safety: the legal one that stays legal most often under its noise
    (``planner.shots.safeties``; the planner's generator), else the paper's full-ball hit."""
    safe = legal_safeties_many(game.table, [game], judge, 1, backend, params, screen=SAFETY_SCREEN)[0]
    if len(safe) == 0:
        safe = safety_actions(game.table, game.balls, game.target_mask(), judge, 1, params)
    if len(safe) == 0:
        return Action(None, placement)
    return Action(_stroke(safe.strokes[0]), placement)


def _take_ball_in_hand(
    game: GameState, judge: Judge, geom: GridGeometry, params: Params
) -> tuple[GameState, tuple[float, float] | None]:
    """With ball in hand: the cue ball on the spot with the judge's best pot (the head
    spot's nearest legal spot when there is none); otherwise the game unchanged."""
    if not game.ball_in_hand:
        return game, None
    spots = best_placements(game.table, game.balls, game.target_mask(), judge, geom, 1, params)
    xy = tuple(float(v) for v in spots[0]) if len(spots) else _centre_spot(game, params)
    return place_cue_ball(game, xy, params), xy


def _centre_spot(game: GameState, params: Params) -> tuple[float, float]:
    """The legal spot nearest the head spot."""
    table = game.table
    return free_spot(table, game.balls, (table.length / 4.0, table.width / 2.0), params)


@dataclass
class Greedy:
    """The pot with the highest Ps now (11) at its default impulse; ball in hand on the
    spot with the best Ps.  Judged and executed with ``skill``."""

    skill: PlayerSkill = ROBOT_DEFAULT
    params: Params = DEFAULT_PARAMS
    name: str = "greedy"
    reach: KinematicMode | None = None

    def act(self, game: GameState, seed: int) -> Action:
        if game.is_break:
            return _break(game, self.skill, self.params)
        judge = Judge(JudgeKind.ROBOT, self.skill)
        game, placement = _take_ball_in_hand(game, judge, GridGeometry.build(game.table, self.params), self.params)
        pots = pot_actions(game.table, game.balls, game.target_mask(), judge, 1, (1.0,), self.params)
        if len(pots):
            return Action(_stroke(pots.strokes[0]), placement, int(pots.ball[0]), int(pots.pocket[0]))
        return _safety(game, judge, placement, self.params, LocalBackend())


@dataclass
class RandomLegal:
    """A uniformly random stroke among the pots and safeties on offer (seeded)."""

    skill: PlayerSkill = ROBOT_DEFAULT
    params: Params = DEFAULT_PARAMS
    name: str = "random"
    reach: KinematicMode | None = None

    def act(self, game: GameState, seed: int) -> Action:
        if game.is_break:
            return _break(game, self.skill, self.params)
        rng = np.random.default_rng(seed)
        judge = Judge(JudgeKind.ROBOT, self.skill)
        placement = None
        if game.ball_in_hand:
            xy = _centre_spot(game, self.params)
            game = place_cue_ball(game, xy, self.params)
            placement = xy
        mask = game.target_mask()
        acts = Actions.concat([
            pot_actions(game.table, game.balls, mask, judge, 15, (1.0,), self.params),
            safety_actions(game.table, game.balls, mask, judge, 15, self.params),
        ])
        if len(acts) == 0:
            return Action(None, placement)
        k = int(rng.integers(len(acts)))
        pot = acts.ball[k] >= 0 and acts.pocket[k] >= 0
        return Action(_stroke(acts.strokes[k]), placement, int(acts.ball[k]) if pot else None,
                      int(acts.pocket[k]) if pot else None)

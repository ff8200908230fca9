"""Whole games between two agents (SPEC §3, §10): break, fouls, ball in hand, win, loss
or a draw at the stroke cap.

Execution: the agent's planned stroke plus its Gaussian noise (9), drawn from a Philox
stream keyed by (game seed, stroke number); a robot's reach is enforced on the planned
angle — ``with-repositioning`` moves the cue ball the smallest distance to where the angle
is admissible, every other constrained mode fouls (the turn is lost, ball in hand to the
opponent); ``without-constraints`` reaches everywhere.  The same seed replays the same game.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, Stroke, Table, TableState, simulate
from planner.game.agent import Action, Agent
from planner.game.rules import Foul, Verdict, apply_shot, foul_without_shot
from planner.game.skill import noisy_strokes
from planner.game.state import GameState, RulesConfig, break_from, new_game, place_cue_ball
from planner.robot.reach import DEFAULT_PROFILE, KinematicMode, RobotProfile, admissible, reposition


@dataclass(frozen=True)
class TurnRecord:
    """One turn: who, the decision and what came of it."""

    number: int
    player: int
    agent: str
    placement: tuple[float, float] | None
    planned: tuple[float, float, float, float] | None
    executed: tuple[float, float, float, float] | None
    ball: int | None
    pocket: int | None
    verdict: Verdict
    state_before: dict[int, tuple[float, float]]
    groups_before: tuple[int, int]
    reposition: tuple[float, float] | None = None  # where the robot moved the cue ball to reach
    q: float | None = None  # the planner's value of the stroke (None: the agent does not plan)
    ps: float | None = None  # its pot probability, as the planner judged it

    def struck_from(self) -> TableState:
        """The table the stroke met: ``state_before`` with the cue ball where ball in hand
        placed it, or where the robot's reach moved it."""
        state = TableState.from_positions(self.state_before)
        cue = self.reposition if self.reposition is not None else self.placement
        return state if cue is None else state.with_ball(CUE, cue)

    @property
    def successful(self) -> bool:
        """A pot without a foul (the paper's successful stroke, Fig. 10)."""
        return self.verdict.legal_pot

    def to_dict(self) -> dict:
        v = self.verdict
        return {
            "number": self.number, "player": self.player, "agent": self.agent,
            "placement": None if self.placement is None else list(self.placement),
            "planned": None if self.planned is None else list(self.planned),
            "executed": None if self.executed is None else list(self.executed),
            "ball": self.ball, "pocket": self.pocket, "foul": v.foul.name.lower(), "legal_pot": v.legal_pot,
            "keeps_turn": v.keeps_turn, "describe": v.describe(),
            "state_before": {str(k): list(xy) for k, xy in self.state_before.items()},
            "groups_before": list(self.groups_before),
            "reposition": None if self.reposition is None else list(self.reposition),
            "q": self.q, "ps": self.ps,
        }


@dataclass(frozen=True)
class GameRecord:
    seed: int
    breaker: int
    winner: int | None
    draw: bool
    strokes: tuple[TurnRecord, ...]
    agents: tuple[str, str]
    final: GameState = field(repr=False)

    def successful_share(self, player: int) -> tuple[int, int]:
        """(successful strokes, strokes) of ``player``, the break excluded."""
        mine = [s for s in self.strokes if s.player == player and s.number > 0]
        return sum(s.successful for s in mine), len(mine)

    def to_dict(self) -> dict:
        return {"seed": self.seed, "breaker": self.breaker, "winner": self.winner, "draw": self.draw,
                "agents": list(self.agents), "strokes": [s.to_dict() for s in self.strokes]}


def _stream(seed: int, *key: int) -> np.random.Generator:
    return np.random.Generator(np.random.Philox(np.random.SeedSequence(seed, spawn_key=key)))


def decision_seed(seed: int, number: int) -> int:
    """The seed an agent gets for its decision at stroke ``number`` of game ``seed``."""
    return int(np.random.SeedSequence(seed, spawn_key=(2, number)).generate_state(1)[0])


def reach(game: GameState, action: Action, mode: KinematicMode | None, profile: RobotProfile = DEFAULT_PROFILE,
          params: Params = DEFAULT_PARAMS) -> tuple[GameState, bool, tuple[float, float] | None]:
    """The game as the player's stroke meets it, in the player's kinematic ``mode``: the cue
    ball where the robot moved it (the planner's ``action.reposition``, or with
    ``with-repositioning`` the smallest move that reaches), whether the stroke can be
    played, and where the cue ball was moved to (None: not moved).  Players without a
    reach, ``without-constraints`` and the break reach every stroke."""
    if mode is None or mode == KinematicMode.WITHOUT_CONSTRAINTS or game.is_break or action.stroke is None:
        return game, True, None
    angle = action.stroke.angle
    moved = None
    if action.reposition is not None:
        moved = (float(action.reposition[0]), float(action.reposition[1]))
        game = game.replace(balls=game.balls.with_ball(CUE, moved))
    if admissible(game.table, game.balls, angle, profile, params):
        return game, True, moved
    if mode == KinematicMode.WITH_REPOSITIONING:
        try:
            xy = reposition(game.table, game.balls, angle, profile, params)
        except ValueError:
            xy = None
        if xy is not None:
            moved = (float(xy[0]), float(xy[1]))
            game = game.replace(balls=game.balls.with_ball(CUE, moved))
    return game, admissible(game.table, game.balls, angle, profile, params), moved


def execute(
    game: GameState, action: Action, agent: Agent, seed: int, number: int,
    profile: RobotProfile = DEFAULT_PROFILE, params: Params = DEFAULT_PARAMS,
) -> tuple[GameState, Verdict, np.ndarray | None, tuple[float, float] | None]:
    """Play ``action`` on ``game`` as the world does: placement, reach, noise, physics,
    rules (an action without a stroke — a planner that found none — loses the turn, ball in
    hand or not: the ball needs no placement then).  Returns the new game, the verdict, the executed stroke (None: no stroke) and
    where the robot moved the cue ball to reach it (None: not moved)."""
    if game.is_break and action.placement is not None:  # the breaker places behind the head string
        game = break_from(game, action.placement, params)
    elif game.ball_in_hand and action.placement is not None:
        game = place_cue_ball(game, action.placement, params)
    elif game.ball_in_hand and action.stroke is not None:
        raise ValueError(f"{agent.name}: ball in hand but no placement given")
    game, reachable, moved = reach(game, action, agent.reach, profile, params)
    if action.stroke is None or not reachable:
        after, verdict = foul_without_shot(game, Foul.UNREACHABLE)
        return after, verdict, None, moved
    normals = _stream(seed, 1, number).standard_normal((1, 4))
    executed = noisy_strokes(action.stroke.as_array()[None], action.skill or agent.skill, normals)[0]
    shot = simulate(game.table, game.balls, Stroke(*map(float, executed)), params)
    after, verdict = apply_shot(game, shot, params)
    return after, verdict, executed, moved


def play_game(
    agents: tuple[Agent, Agent],
    seed: int,
    table: Table | None = None,
    breaker: int = 0,
    rules: RulesConfig | None = None,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
    start: GameState | None = None,
) -> GameRecord:
    """Play one game from the rack of ``seed``; agents[i] plays as player i.  ``start``:
    play on from that state instead (mid-game; ``table``, ``breaker`` and ``rules`` are
    then the state's own), the noise and decisions still keyed by ``seed``."""
    if start is not None:
        game, table = start, start.table
    else:
        table = table if table is not None else Table.preset("8ft")
        game = new_game(table, seed, breaker, rules, params)
    records = []
    number = 0
    while not game.over:
        me = game.to_move
        agent = agents[me]
        before = game
        action = agent.act(game, decision_seed(seed, number))
        game, verdict, executed, moved = execute(game, action, agent, seed, number, profile, params)
        records.append(TurnRecord(
            number=number, player=me, agent=agent.name, placement=action.placement,
            planned=None if action.stroke is None else tuple(action.stroke.as_array().tolist()),
            executed=None if executed is None else tuple(float(v) for v in executed),
            ball=action.ball, pocket=action.pocket, verdict=verdict,
            state_before=_on_table(before), groups_before=tuple(int(g) for g in before.groups),
            reposition=moved, q=action.q, ps=action.ps,
        ))
        number += 1
    return GameRecord(seed, breaker, game.winner, game.draw, tuple(records), (agents[0].name, agents[1].name), game)


def _on_table(game: GameState) -> dict[int, tuple[float, float]]:
    pos = game.balls.positions
    return {b: (float(pos[b, 0]), float(pos[b, 1])) for b in range(16) if not np.isnan(pos[b, 0])}

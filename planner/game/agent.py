"""What a player is to the game runner: an ``Agent`` that turns a game state into an
``Action`` (SPEC §8, §10).  The runner executes the action with the agent's noise
(``skill``) and, for a robot, its reach (``reach``: the kinematic mode enforced at
execution; None for a human).  Players themselves live in ``planner.agents``; ``Watched``
lets a caller see each decision of one."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from physics import Stroke
from planner.game.skill import PlayerSkill
from planner.game.state import GameState
from planner.robot.reach import KinematicMode


@dataclass(frozen=True)
class Action:
    """A decision: ``stroke`` None = no stroke (the robot cannot reach; the turn is lost);
    ``placement`` the cue-ball spot with ball in hand; ``ball``/``pocket`` the intent;
    ``plan`` the planner's result (a ``planner.search.PlanResult``) for robot decisions,
    kept opaque here so the game never depends on the search; ``reposition`` where a
    robot moved the cue ball to reach its stroke; ``skill`` the noise this stroke is
    executed with when it is not the agent's own (a human-like player's per-shot σ*);
    ``q`` / ``ps`` the planner's value of the stroke and its pot probability (None for
    agents that do not plan)."""

    stroke: Stroke | None
    placement: tuple[float, float] | None = None
    ball: int | None = None
    pocket: int | None = None
    plan: object | None = None
    reposition: tuple[float, float] | None = None
    skill: PlayerSkill | None = None
    q: float | None = None
    ps: float | None = None


class Agent(Protocol):
    name: str
    skill: PlayerSkill
    reach: KinematicMode | None

    def act(self, game: GameState, seed: int) -> Action: ...


@dataclass
class Watched:
    """Plays exactly as ``agent`` does (same name, noise, reach and decisions) and lets
    callers see each decision: ``before(game)`` ahead of it, ``after(game, action)``
    once it is made (a camera, an online model, a log of plans)."""

    agent: Agent
    before: Callable[[GameState], object] | None = None
    after: Callable[[GameState, Action], object] | None = None

    @property
    def name(self) -> str:
        return self.agent.name

    @property
    def skill(self) -> PlayerSkill:
        return self.agent.skill

    @property
    def reach(self) -> KinematicMode | None:
        return self.agent.reach

    def act(self, game: GameState, seed: int) -> Action:
        if self.before is not None:
            self.before(game)
        action = self.agent.act(game, seed)
        if self.after is not None:
            self.after(game, action)
        return action

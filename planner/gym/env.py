"""``EightBallEnv``: eight-ball against a robopool opponent as a Gymnasium environment
(``robopool/EightBall-v0``).  Spaces: ``planner.gym.spaces``; one step is the agent's
stroke and the opponent's turns that follow (``planner.gym.episodes``)."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from physics import DEFAULT_PARAMS, Params, Table
from planner.game.agent import Agent
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.game.state import GameState, RulesConfig
from planner.gym.episodes import Episodes
from planner.gym.spaces import action_space, observation_space, observe
from planner.robot.reach import KinematicMode


class EightBallEnv(gym.Env):
    """The agent is player 0 against ``opponent`` (a name in ``OPPONENTS`` or any Agent).

    ``table``: a preset name or a Table; ``reach``: the agent's kinematic mode
    (``without-repositioning`` by default: the robot's reach; ``without-constraints`` for
    none); ``skill``: its execution noise and impulse range; ``reward``: ``spec`` (balls ±1,
    win ±``w``, SPEC §8) or ``win`` (±1 at the end only).  ``reset(options={"breaker": 0|1})``
    chooses who breaks (random otherwise).  ``info``: after a reset the rack seed and
    breaker, ``opening_reward`` (the opponent's strokes before the agent's first, added
    to the first step's reward) and the racks the opponent finished before the agent
    moved (``racks_skipped``, ``racks_skipped_lost``; ``planner.gym.episodes``); after a
    step the agent's ``foul`` (0/1), ``opponent_strokes``, ``strokes`` (of the game) and
    ``winner`` (−1 none); ``game`` (the GameState) always.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, opponent: str | Agent = "model-human", table: str | Table = "8ft",
                 reach: str | KinematicMode | None = KinematicMode.WITHOUT_REPOSITIONING,
                 skill: PlayerSkill = ROBOT_DEFAULT, reward: str = "spec", w: float = 4.0,
                 rules: RulesConfig | None = None, params: Params = DEFAULT_PARAMS,
                 render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.episodes = Episodes(1, opponent, table, reach, skill, reward, w, rules, params=params)
        self.table = self.episodes.table
        self.observation_space = observation_space(self.table)
        self.action_space = action_space(skill)
        self.render_mode = render_mode

    @property
    def game(self) -> GameState:
        """The game now (for agents that plan and for drawing)."""
        return self.episodes.game(0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        info = self.episodes.reset(0, self.np_random, (options or {}).get("breaker"))
        return observe(self.game, self.table), {**info, "game": self.game}

    def step(self, action: np.ndarray):
        rewards, terminated, truncated, infos = self.episodes.step([0], np.asarray(action)[None])
        info = {**infos[0], "game": self.game}
        return observe(self.game, self.table), float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from planner.drawing.table import state_image

        return state_image(self.table, self.game.balls)

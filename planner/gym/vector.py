"""``EightBallVectorEnv``: K eight-ball environments as one Gymnasium ``VectorEnv`` whose
step sends the agent's K strokes through one ``physics.simulate_batch`` call
(``gymnasium.make_vec("robopool/EightBall-v0", num_envs=K)``).

Sub-environment i reset with ``seed`` plays as ``EightBallEnv`` reset with ``seed + i``
(the same games).  Autoreset is Gymnasium's default ``next-step``: the step after an
episode ends resets that sub-environment (its action ignored, reward 0) and its infos are
that reset's.  ``infos`` hold arrays (with ``_name`` masks: which sub-environments have
the key this time) of the single environment's numeric info.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from physics import DEFAULT_PARAMS, Params, Table
from planner.game.agent import Agent
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.game.state import GameState, RulesConfig
from planner.gym.episodes import Episodes
from planner.gym.spaces import action_space, observation_space, observe
from planner.robot.reach import KinematicMode

STEP_INFO = ("foul", "opponent_strokes", "strokes", "winner")
RESET_INFO = ("rack_seed", "breaker", "opponent_strokes", "strokes", "winner", "racks_skipped", "racks_skipped_lost")
FLOAT_INFO = ("opening_reward",)  # the rest are integers


class EightBallVectorEnv(VectorEnv):
    """``num_envs`` games of the agent against one ``opponent``; arguments as
    ``EightBallEnv``."""

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 8, opponent: str | Agent = "model-human", table: str | Table = "8ft",
                 reach: str | KinematicMode | None = KinematicMode.WITHOUT_REPOSITIONING,
                 skill: PlayerSkill = ROBOT_DEFAULT, reward: str = "spec", w: float = 4.0,
                 rules: RulesConfig | None = None, params: Params = DEFAULT_PARAMS) -> None:
        self.num_envs = int(num_envs)
        self.episodes = Episodes(self.num_envs, opponent, table, reach, skill, reward, w, rules, params=params)
        self.table = self.episodes.table
        self.single_observation_space = observation_space(self.table)
        self.single_action_space = action_space(skill)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self.autoreset = np.zeros(self.num_envs, bool)

    def game(self, i: int) -> GameState:
        """Sub-environment ``i``'s game now."""
        return self.episodes.game(i)

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        breaker = (options or {}).get("breaker")
        infos = []
        for i, s in enumerate(seeds):
            if s is not None or self.episodes.episodes[i] is None:
                self.rngs[i] = seeding.np_random(s)[0]
            infos.append(self.episodes.reset(i, self.rngs[i], breaker))
        self.autoreset[:] = False
        return self._observations(), self._infos(infos, RESET_INFO + FLOAT_INFO)

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, bool)
        truncated = np.zeros(self.num_envs, bool)
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(self.autoreset):
            infos[i] = self.episodes.reset(int(i), self.rngs[i])
        live = [int(i) for i in np.flatnonzero(~self.autoreset)]
        if live:
            r, te, tr, step_infos = self.episodes.step(live, actions[live])
            rewards[live], terminated[live], truncated[live] = r, te, tr
            for i, info in zip(live, step_infos, strict=True):
                infos[i] = info
        self.autoreset = terminated | truncated
        keys = tuple(dict.fromkeys(STEP_INFO + RESET_INFO + FLOAT_INFO))
        return self._observations(), rewards, terminated, truncated, self._infos(infos, keys)

    def _observations(self):
        obs = [observe(self.episodes.game(i), self.table) for i in range(self.num_envs)]
        out = create_empty_array(self.single_observation_space, self.num_envs)
        return concatenate(self.single_observation_space, obs, out)

    def _infos(self, infos: list[dict], keys: tuple[str, ...]) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for key in keys:
            kind = np.float64 if key in FLOAT_INFO else np.int64
            out[key] = np.array([info.get(key, 0) for info in infos], kind)
            out[f"_{key}"] = np.array([key in info for info in infos])
        return out

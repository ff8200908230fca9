"""robopool as a Gymnasium environment: eight-ball against any robopool agent, with the
physics, the rules, the opponents and the robot's reach of this project.

    import gymnasium, planner.gym
    env = gymnasium.make("robopool/EightBall-v0", opponent="model-human", table="8ft",
                         reach="without-repositioning")
    envs = gymnasium.make_vec("robopool/EightBall-v0", num_envs=8)   # one simulate_batch per step

Importing this package registers the id (Gymnasium's convention for third-party
environments; ``gymnasium.make("planner.gym:robopool/EightBall-v0")`` imports it for you).
Modules: ``spaces`` (observation, action, their encodings), ``episodes`` (K games stepped
together), ``env`` (EightBallEnv), ``vector`` (EightBallVectorEnv).
"""

import gymnasium

from planner.gym.env import EightBallEnv
from planner.gym.episodes import OPPONENTS, REWARDS, make_opponent
from planner.gym.spaces import decode, encode, game_from_observation
from planner.gym.vector import EightBallVectorEnv

ENV_ID = "robopool/EightBall-v0"


def register_envs() -> None:
    """Register ``robopool/EightBall-v0`` with Gymnasium (once)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="planner.gym.env:EightBallEnv",
                           vector_entry_point="planner.gym.vector:EightBallVectorEnv")


register_envs()

__all__ = ["ENV_ID", "OPPONENTS", "REWARDS", "EightBallEnv", "EightBallVectorEnv", "decode", "encode",
           "game_from_observation", "make_opponent", "register_envs"]

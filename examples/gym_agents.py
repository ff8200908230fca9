"""A random agent and the planner agent through the same Gymnasium API, each playing a
few games of robopool/EightBall-v0 against the same opponent; prints their win rates.

    python examples/gym_agents.py [--games 10] [--opponent model-human] [--depth 1]

The planner agent sees only the observation: it rebuilds the game from it
(``game_from_observation``), plans with ``planner.search`` for the environment's reach,
and hands its stroke back as an action (``encode``).  Nothing is trained.
"""

from __future__ import annotations

import argparse
import time

import gymnasium

import planner.gym  # registers robopool/EightBall-v0
from planner.agents import RobotPlanner
from planner.gym import ENV_ID, encode, game_from_observation
from planner.search import PlanConfig
from planner.simulation import LocalBackend

REACH = "without-repositioning"


class RandomAgent:
    """Uniform actions from the action space."""

    def __init__(self, env: gymnasium.Env, seed: int) -> None:
        self.space = env.action_space
        self.space.seed(seed)

    def __call__(self, obs: dict, step: int):
        return self.space.sample()


class PlannerAgent:
    """robopool's planner at ``depth``, for the reach the environment enforces."""

    def __init__(self, env: gymnasium.Env, depth: int) -> None:
        self.table = env.unwrapped.table
        self.robot = RobotPlanner(PlanConfig(depth=depth, kinematic_mode=REACH), LocalBackend())

    def __call__(self, obs: dict, step: int):
        action = self.robot.act(game_from_observation(obs, self.table), seed=step)
        return encode(action, self.table)


def play(env: gymnasium.Env, agent, games: int) -> tuple[int, int, int, float]:
    """(wins, draws, racks, mean return) over ``games`` episodes, seeds 0 … games−1,
    breakers alternating.  ``racks`` adds to the episodes the racks the opponent finished
    before the agent's first stroke (skipped by reset): losses, or draws at the stroke cap."""
    wins = draws = racks = 0
    total = 0.0
    for g in range(games):
        obs, start = env.reset(seed=g, options={"breaker": g % 2})
        racks += 1 + start["racks_skipped"]
        draws += start["racks_skipped"] - start["racks_skipped_lost"]
        step, done = 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(agent(obs, step))
            total += reward
            step += 1
            done = terminated or truncated
        wins += info["winner"] == 0
        draws += truncated
    return wins, draws, racks, total / games


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=10)
    ap.add_argument("--opponent", default="model-human", choices=planner.gym.OPPONENTS)
    ap.add_argument("--depth", type=int, default=1, help="the planner agent's depth")
    args = ap.parse_args()
    env = gymnasium.make(ENV_ID, opponent=args.opponent, table="8ft", reach=REACH)
    for name, agent in (("random", RandomAgent(env, seed=0)), (f"planner (depth {args.depth})",
                                                                 PlannerAgent(env, args.depth))):
        started = time.perf_counter()
        wins, draws, racks, mean = play(env, agent, args.games)
        print(f"{name:<18} vs {args.opponent}: won {wins}/{racks} racks (draws {draws}; "
              f"{racks - args.games} finished by the opponent before the agent moved), "
              f"mean return {mean:+.1f}, {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()

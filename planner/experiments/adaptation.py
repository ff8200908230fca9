"""Games against one opponent with online adaptation (beyond the paper; its §VII names it
as future work): ``AdaptiveRobot`` plans with ``planner.human.online.OnlineHumanModel``'s
current model; the opponent agent is ``Watched`` so that model sees each of its pot
decisions and, at the next decision of either player, the outcome (``observed``); ``play_session``
plays a series of games with the model carried across them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from planner.agents import HumanLike, ModelHuman, RobotPlanner
from planner.game.agent import Action, Agent, Watched
from planner.game.runner import play_game
from planner.game.state import GameState
from planner.human.model import HumanModel
from planner.human.online import OnlineHumanModel
from planner.search import PlanConfig
from planner.simulation import SimulationBackend


def observed(agent: Agent, online: OnlineHumanModel) -> Watched:
    """``agent`` playing as itself, its pot decisions seen by ``online`` (each settled at
    the next decision)."""
    return Watched(agent, before=online.settle, after=online.watch)


@dataclass
class AdaptiveRobot:
    """The robot planning with ``online.model()`` as its human model."""

    config: PlanConfig
    backend: SimulationBackend
    online: OnlineHumanModel
    name: str = "adaptive-robot"

    @property
    def skill(self):
        return self.config.robot

    @property
    def reach(self):
        return self.config.kinematic_mode

    def act(self, game: GameState, seed: int) -> Action:
        self.online.settle(game)
        return RobotPlanner(replace(self.config, human=self.online.model()), self.backend, self.name).act(game, seed)


def play_session(robot_config: PlanConfig, human: HumanModel, backend, seeds: list[tuple[int, int]], *,
                 adapt: str = "none", prior: HumanModel | None = None, table=None,
                 opponent: str = "model-human") -> dict:
    """Games ``seeds`` ((rack seed, breaker) each) of the robot against one simulated human
    with ground truth ``human`` (``opponent``: "model-human", a ``ModelHuman``, or
    "human-like", a ``HumanLike``), the robot's model of the human carried across them.

    adapt: "none" (plan with ``prior``, default ``HumanModel()``), "gamma" (posterior
    over γh), "gamma+fp" (and fp).  Returns per game the winner and draw flags and, for
    adaptive robots, the model after each game.
    """
    if adapt not in ("none", "gamma", "gamma+fp"):
        raise ValueError(f"adapt must be 'none', 'gamma' or 'gamma+fp', got {adapt!r}")
    if opponent not in ("model-human", "human-like"):
        raise ValueError(f"opponent must be 'model-human' or 'human-like', got {opponent!r}")
    prior = prior or HumanModel()
    rival: Agent = (ModelHuman if opponent == "model-human" else HumanLike)(human, backend)
    if adapt == "none":
        online = None
        robot: Agent = RobotPlanner(replace(robot_config, human=prior), backend)
    else:
        online = OnlineHumanModel(prior, backend, adapt_fp=adapt == "gamma+fp")
        robot = AdaptiveRobot(robot_config, backend, online)
        rival = observed(rival, online)
    games = []
    for seed, breaker in seeds:
        rec = play_game((robot, rival), seed, table=table, breaker=breaker)
        row = {"seed": seed, "breaker": breaker, "winner": rec.winner, "draw": rec.draw, "strokes": len(rec.strokes)}
        if online is not None:
            m = online.model()
            row |= {"gamma": m.gamma, "fp": m.fp.to_dict(), "decisions": online.decisions}
        games.append(row)
    return {"games": games}

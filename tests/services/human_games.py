"""Strokes of a simulated person for the online-model tests: ``planner.agents.HumanLike``
(chooses by Q̃h with its γh, pots with the probability its ground-truth fp gives) playing
eight-ball against itself, every stroke but the breaks seen by one ``StrokeWatcher`` — the
observations a camera at its table would report."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from physics import Table
from planner.agents import HumanLike
from planner.game.agent import Action
from planner.game.runner import play_game
from planner.game.skill import PlayerSkill
from planner.game.state import GameState, RulesConfig
from planner.human.model import HumanModel
from planner.simulation import SimulationBackend
from services import schemas as s
from services.observations import StrokeWatcher

STROKE_CAP = 60


@dataclass
class Observed:
    """An agent whose strokes ``watcher`` sees; settled observations go to ``sink``."""

    agent: Any
    watcher: StrokeWatcher
    sink: list[s.ObservationIn]
    reach: None = None

    @property
    def name(self) -> str:
        return self.agent.name

    @property
    def skill(self) -> PlayerSkill:
        return self.agent.skill

    def settle(self, game: GameState) -> None:
        obs = self.watcher.settle(game)
        if obs is not None:
            self.sink.append(obs)

    def act(self, game: GameState, seed: int) -> Action:
        self.settle(game)
        action = self.agent.act(game, seed)
        self.watcher.watch(game, action)
        return action


def human_like_observations(truth: HumanModel, pots: int, backend: SimulationBackend,
                            prefix: str = "g") -> list[s.ObservationIn]:
    """The observations of whole games of ``truth``'s HumanLike against itself (games 0,
    1, ...) until at least ``pots`` of them are pots; deterministic."""
    sink: list[s.ObservationIn] = []
    human = HumanLike(truth, backend)
    game = 0
    while sum(o.target_ball is not None for o in sink) < pots:
        seen = Observed(human, StrokeWatcher(f"{prefix}{game}"), sink)
        record = play_game((seen, seen), game, Table.preset("8ft"), rules=RulesConfig(stroke_cap=STROKE_CAP))
        seen.settle(record.final)
        game += 1
    return sink

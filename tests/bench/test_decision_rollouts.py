"""bench/decision_rollouts.py: the first decision is the arm's, every later one the rest
agent's; identical beliefs change no decision; the played-out rates are rates."""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.decision_rollouts import FirstThen, rollouts
from physics import Stroke
from planner.agents import Greedy
from planner.game.agent import Action
from planner.human.model import HumanModel
from planner.human.personas import persona_model
from workers import LocalBackend


class Counting:
    """A rest agent that records how often it is asked."""

    name, reach = "rest", None

    def __init__(self) -> None:
        self.inner, self.calls = Greedy(), 0

    @property
    def skill(self):
        return self.inner.skill

    def act(self, game, seed):
        self.calls += 1
        return self.inner.act(game, seed)


def test_first_then_plays_its_action_once_then_delegates():
    first = Action(Stroke(0.3, 0.2))
    rest = Counting()
    agent = FirstThen(first, rest)
    assert agent.act(None, 0) is first and rest.calls == 0
    agent.act(_a_game(), 1)
    assert rest.calls == 1 and agent.skill == rest.skill and agent.reach is None


def _a_game():
    from bench.weakness_screen import tables

    return tables(1, 3)[0]


def _fits(tmp_path: Path, feature: HumanModel, geometric: HumanModel) -> Path:
    folder = tmp_path / "rail-shy"
    folder.mkdir()
    (folder / "fit.json").write_text(json.dumps({"model": feature.to_dict()}))
    (folder / "fit-geometric.json").write_text(json.dumps({"model": geometric.to_dict()}))
    return tmp_path


def test_identical_beliefs_change_no_decision(tmp_path):
    run = _fits(tmp_path, HumanModel(), HumanModel())
    out = rollouts("rail-shy", run, 3, 1, 4, LocalBackend())
    assert out["decisions"] == 3 and out["changed"] == 0 and "diff" not in out


def test_changed_decisions_are_played_out(tmp_path):
    run = _fits(tmp_path, persona_model("rail-shy"), HumanModel())
    out = rollouts("rail-shy", run, 8, 1, 1, LocalBackend())
    assert out["decisions"] == 8 and 1 <= out["changed"] <= 8  # the rail-shy belief moves some
    for key in ("win_feature", "win_geometric", "answer_feature", "answer_geometric"):
        assert 0.0 <= out[key] <= 1.0
    assert abs(out["diff"] - (out["win_feature"] - out["win_geometric"])) < 1e-3

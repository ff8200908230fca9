"""`robopool play --opponent` and `robopool sim-robot --opponent` take the personas by name."""

from __future__ import annotations

import json

import pytest

from planner.human.personas import PERSONAS
from services.cli import main as cli_main
from services.sim_robot import SimRobotConfig


def test_play_against_a_persona(capsys):
    assert cli_main(["play", "--opponent", "rail-shy", "--games", "1", "--depth", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["opponent"] == "rail-shy" and out["robot_wins"] + out["opponent_wins"] + out["draws"] == 1


def test_sim_robot_takes_a_persona_and_refuses_a_stranger():
    assert {SimRobotConfig(opponent=name).opponent for name in PERSONAS} == set(PERSONAS)
    with pytest.raises(ValueError, match="SimRobotConfig.opponent"):
        SimRobotConfig(opponent="shark")

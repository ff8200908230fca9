"""The weakness screen (bench/weakness_screen.py): believing the truth's own model changes
no decision and costs nothing; the tables it screens are mid-game, robot to move.  And
fig7p's report (bench/fig7_personas.py)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench import fig7_personas
from bench.weakness_screen import screen, screen_fitted, tables
from physics import CUE
from planner.experiments.options import PlanCost, StudyOptions
from planner.experiments.studies import run_study
from planner.game.state import Group
from planner.human.model import HumanModel
from planner.human.personas import persona_model
from planner.search import ActionSet
from workers import LocalBackend


def test_believing_the_default_model_changes_nothing():
    games = tables(3, 5)
    assert all(g.to_move == 0 and not g.is_break and g.groups == (Group.SOLIDS, Group.STRIPES)
               and g.balls.has(CUE) for g in games)
    out = screen(games, "without-constraints", "control", LocalBackend(), "human-like")
    assert out["decisions"] == 3 and out["changed_share"] == 0.0
    assert out["regret_mean"] == 0.0 and out["absent"] == 0


def test_the_fitted_screen_of_the_truth_itself_has_no_regret():
    """--fitted with the persona's truth as the feature fit: it decides as the truth does
    (no regret); the geometric fit never has less regret than the truth."""
    games = tables(3, 6)
    truth = persona_model("rail-shy")
    out = screen_fitted(games, "without-constraints", LocalBackend(), "rail-shy", truth, HumanModel())
    assert out["decisions"] == 3 and out["regret_feature"] == 0.0 and out["absent_feature"] == 0
    assert out["regret_geometric"] is None or out["regret_geometric"] >= 0.0
    assert 0.0 <= out["changed_share"] <= 1.0


def test_the_fig7p_report_reads_a_run_and_refuses_other_options(tmp_path):
    """bench/fig7_personas.py: the summary of a (here tiny, unfinished) run in the fig7h
    shape with the persona on every arm and comparison; rows of other options refused."""
    folder = tmp_path / "short-reach"
    feature, geometric = persona_model("short-reach"), HumanModel()
    for name, model in (("fit.json", feature), ("fit-geometric.json", geometric)):
        folder.mkdir(exist_ok=True)
        (folder / name).write_text(json.dumps({"model": model.to_dict()}))
    options = StudyOptions(games=4, opponent="short-reach", cost=PlanCost(actions=ActionSet.CONTROL),
                           planner_human=feature, geometric_human=geometric)
    run_study("fig7p", options, folder, LocalBackend, progress=False, stop_after=3, plot=False)
    out_file = tmp_path / "report.json"
    with pytest.raises(ValueError, match="not made with these options"):  # by default: the config of 91a18b8
        fig7_personas.main(["--run", str(tmp_path), "--games", "4", "--out", str(out_file)])
    today = ["--run", str(tmp_path), "--games", "4", "--out", str(out_file), "--run-config"]  # today's defaults
    fig7_personas.main(today)
    out = json.loads(out_file.read_text())
    assert out["complete"] == {"short-reach": False}
    assert out["personas"]["short-reach"]["tasks"] == {"total": 12, "finished": 3}
    assert [a["persona"] for a in out["arms"]] == ["short-reach"] * 3
    assert sum(a["games"] for a in out["arms"]) == 3
    assert {c["persona"] for c in out["comparisons"]} == {"short-reach"}
    (folder / "fit-geometric.json").write_text(json.dumps({"model": HumanModel(gamma=0.3).to_dict()}))
    with pytest.raises(ValueError, match="not made with these options"):
        fig7_personas.main(today)

"""The feature fit (planner.human.feature_fit) on strokes with a known truth: it finds a
planted weakness with its factor inside the interval, finds none in a player without one,
and the whole-model fit takes what it found; `robopool fit` names it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.experiments.synthetic_humans import synthetic_feature_strokes
from planner.human.data.strokes import write_strokes
from planner.human.feature_fit import CANDIDATES, fit_features
from planner.human.fit import fit_human_model
from planner.human.personas import persona_model
from services.cli import main as cli_main

PLANTED = {"rail-shy": ("cue ball on a cushion",), "short-reach": ("cue ball out of reach",),
           "cut-weak": ("cut beyond 45°", "cut of 30–45°")}


@pytest.mark.parametrize("name", ["rail-shy", "short-reach", "cut-weak"])
def test_a_planted_weakness_is_found_with_its_factor_inside_the_interval(name):
    truth = persona_model(name)
    fit = fit_features(synthetic_feature_strokes(np.random.default_rng(7), 1000, truth))
    assert sorted(fit.labels) == sorted(PLANTED[name])
    for found in fit.found:
        planted = next(w for w in truth.weaknesses if (w.feature, w.lo, w.hi) ==
                       (found.candidate.feature, found.candidate.lo, found.candidate.hi))
        assert found.ci95[0] < planted.factor < found.ci95[1]
        assert found.ci95[0] < found.factor < found.ci95[1]


@pytest.mark.parametrize("criterion", ["ebic", "bic", "cv"])
def test_a_player_without_a_weakness_has_none_found(criterion):
    fit = fit_features(synthetic_feature_strokes(np.random.default_rng(4), 1000, persona_model("human-like")),
                       criterion=criterion)
    assert fit.found == () and "no weakness" in fit.describe()[0]


def test_the_model_fit_takes_the_weakness_and_the_cli_names_it(tmp_path, capsys):
    log = synthetic_feature_strokes(np.random.default_rng(5), 800, persona_model("rail-shy"))
    fit = fit_human_model(strokes=log)
    assert [w.feature for w in fit.model.weaknesses] == ["cue_rail"]
    assert 0.3 < fit.model.weaknesses[0].factor < 0.7 and fit.features.fp == fit.model.fp
    assert fit_human_model(strokes=log, features=False).model.weaknesses == ()
    path = write_strokes(tmp_path / "strokes.jsonl", log)
    assert cli_main(["fit", "--strokes", str(path), "--out", str(tmp_path / "out"), "--no-gamma"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["weaknesses"][0].startswith("cue ball on a cushion: pot chance × 0.")
    saved = json.loads((tmp_path / "out" / "model.json").read_text())
    assert saved["model"]["weaknesses"][0]["feature"] == "cue_rail"


def test_candidates_are_distinct():
    assert len({(c.feature, c.lo, c.hi) for c in CANDIDATES}) == len(CANDIDATES)

"""``robopool shots STATE.json``: a hand-built position through the real CLI."""

from __future__ import annotations

import json
import math

import pytest

from physics import DEFAULT_PARAMS, Table
from planner.shots.difficulty import expert_difficulty, human_difficulty
from services.cli import main as cli_main

TABLE = Table.preset("8ft")
MX, MY = TABLE.geometry(DEFAULT_PARAMS.radius).mouths[4, :2]
# A straight shot at ball 1 into the top side pocket; ball 3 elsewhere; a stripe and the 8.
BALLS = {"0": [MX, MY - 0.8], "1": [MX, MY - 0.3], "3": [1.6, 0.3], "9": [0.5, 0.7], "8": [1.9, 0.8]}


def write(tmp_path, **extra):
    path = tmp_path / "state.json"
    path.write_text(json.dumps({"table": "8ft", "balls": BALLS, **extra}))
    return str(path)


def run_json(capsys, *args):
    assert cli_main(["shots", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_lists_the_players_shots_with_their_measures(tmp_path, capsys):
    out = run_json(capsys, write(tmp_path, groups=["solids", "stripes"], to_move=0))
    assert out["player"] == 0 and out["targets"] == [1, 3]
    assert {c["ball"] for c in out["candidates"]} <= {1, 3}
    (straight,) = [c for c in out["candidates"] if c["ball"] == 1 and c["pocket"] == 4]
    assert straight["cut"] == pytest.approx(0.0, abs=1e-12)
    assert straight["d1"] == pytest.approx(0.5, abs=1e-12) and straight["d2"] == pytest.approx(0.3, abs=1e-12)
    assert straight["kappa"] == pytest.approx(float(expert_difficulty(0.5, 0.3, 0.0)))
    assert straight["kappa_h"] == pytest.approx(float(human_difficulty(0.5, 0.3, 0.0)))
    assert straight["theta_l"] < straight["theta_m"] < straight["theta_u"]
    assert straight["theta_m"] == pytest.approx(math.pi / 2, abs=1e-9)  # symmetric: aimed dead straight
    assert straight["ps_robot"] > 0.99 and straight["ps_human"] > 0.99
    assert straight["admissible"] and straight["playable"]
    # Sorted by the robot's Ps; every candidate listed is playable unless --all.
    ps = [c["ps_robot"] for c in out["candidates"]]
    assert ps == sorted(ps, reverse=True)
    assert all(c["playable"] for c in out["candidates"])


def test_the_other_player_and_the_8(tmp_path, capsys):
    stripes = run_json(capsys, write(tmp_path, groups=["solids", "stripes"], to_move=1))
    assert stripes["targets"] == [9]
    assert {c["ball"] for c in stripes["candidates"]} <= {9}
    # Stripes cleared: the 8 is the target.
    balls = {k: v for k, v in BALLS.items() if k != "9"}
    path = tmp_path / "cleared.json"
    path.write_text(json.dumps({"table": "8ft", "balls": balls, "groups": ["solids", "stripes"], "to_move": 1}))
    cleared = run_json(capsys, str(path), "--all")
    assert cleared["targets"] == [8]
    assert {c["ball"] for c in cleared["candidates"]} == {8} and len(cleared["candidates"]) == 6


def test_text_output_and_pot_set(tmp_path, capsys):
    assert cli_main(["shots", write(tmp_path), "--pot-set"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("player 0 to move; targets 1, 3, 9")  # open table: no 8
    assert "θm°" in text and "Ps(10)" in text
    row = next(line for line in text.splitlines() if line.split()[:3] == ["1", "-", "4"])
    assert " 90.000 " in row  # θm in degrees at the edge


def test_bad_input_is_a_clear_error(tmp_path, capsys):
    assert cli_main(["shots", str(tmp_path / "missing.json")]) == 2
    assert "no such file" in capsys.readouterr().err
    path = tmp_path / "no_cue.json"
    path.write_text(json.dumps({"table": "8ft", "balls": {"1": [1.0, 0.5]}, "ball_in_hand": True}))
    assert cli_main(["shots", str(path)]) == 2
    assert "cue ball" in capsys.readouterr().err
    assert cli_main(["shots", write(tmp_path), "--threads", "0"]) == 2
    assert "--threads" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["shots", "plan"])
def test_an_impossible_table_is_refused_naming_the_ball(tmp_path, capsys, command):
    """Overlapping balls or a ball off the table: the same check as ``simulate`` and the
    REST API's 422, before anything is computed."""
    for balls, expected in (({"0": [0.5, 0.5], "8": [0.51, 0.5]}, "state.balls: balls 0 and 8 overlap"),
                            ({"0": [-3.0, 0.5], "8": [1.0, 0.5]}, "state.balls: ball 0")):
        path = tmp_path / "bad.json"
        path.write_text(json.dumps({"table": "8ft", "balls": balls}))
        assert cli_main([command, str(path)]) == 2
        assert expected in capsys.readouterr().err

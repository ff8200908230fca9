"""Human-data files (docs/human-data.md): round trips, the statistics of experiment 2, and
every kind of bad input named by file, line and field."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import trim_mean

from planner.experiments.synthetic_humans import (
    synthetic_experiment1,
    synthetic_experiment2,
    synthetic_strokes,
)
from planner.human.data.experiments import (
    Experiment2,
    Ranking,
    load_experiment1,
    load_experiment2,
    load_experiments,
    trimmed_mean,
    write_experiment1,
    write_experiment2,
)
from planner.human.data.scenario import Scenario
from planner.human.data.strokes import (
    Decision,
    StrokeLog,
    StrokeRecord,
    load_strokes,
    write_strokes,
)


def _lines(path: Path, rows: list) -> Path:
    path.write_text("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in rows), encoding="utf-8")
    return path


def test_experiment_round_trips(tmp_path):
    rng = np.random.default_rng(3)
    e1, answers = synthetic_experiment1(rng, n_pairs=6, n_participants=5)
    e2 = synthetic_experiment2(rng, n_participants=4)
    write_experiment1(tmp_path / "experiment1.jsonl", e1, answers)
    write_experiment2(tmp_path / "experiment2.jsonl", e2)
    r1, r2 = load_experiments(tmp_path)
    assert [(p.id, p.n_a, p.n_b, p.choice) for p in r1.pairs] == [(p.id, p.n_a, p.n_b, p.choice) for p in e1.pairs]
    np.testing.assert_allclose(r1.arrays()[0], e1.arrays()[0], atol=1e-6)
    assert r2.rankings == e2.rankings
    np.testing.assert_allclose(r2.arrays(), e2.arrays(), atol=1e-6)
    # dominant choices only
    write_experiment1(tmp_path / "dominant.jsonl", e1)
    assert [p.choice for p in load_experiment1(tmp_path / "dominant.jsonl").pairs] == [p.choice for p in e1.pairs]


def test_stroke_log_round_trip_with_decisions(tmp_path):
    log = synthetic_strokes(np.random.default_rng(1), 5)
    dec = Decision("8ft", {0: (0.5, 0.5), 3: (1.0, 0.6), 11: (1.5, 0.3)}, "solids", 3, 2)
    strokes = log.strokes[:-1] + (StrokeRecord(**{**log.strokes[-1].__dict__, "decision": dec, "game": "g1"}),)
    write_strokes(tmp_path / "s.jsonl", StrokeLog(strokes))
    back = load_strokes(tmp_path / "s.jsonl")
    assert [s.pocketed for s in back.strokes] == [s.pocketed for s in strokes]
    np.testing.assert_allclose(back.arrays()["d1"], log.arrays()["d1"], atol=1e-6)
    np.testing.assert_allclose(back.arrays()["aad"], log.arrays()["aad"], rtol=1e-6)
    assert back.strokes[-1].decision == dec  # positions are written exactly
    assert back.strokes[-1].game == "g1"


def test_absolute_and_relative_ranks_by_hand():
    # Four scenarios; sets of two and of four.  Position r of m maps to 1 + 3 (r − 1)/(m − 1).
    scen = tuple(Scenario(0.5, 0.5, 0.1 * k, id=f"s{k}") for k in range(4))
    rankings = (
        Ranking("P1", "A", ("s0", "s1")),
        Ranking("P2", "A", ("s1", "s0")),
        Ranking("P1", "B", ("s0", "s1", "s2", "s3")),
        Ranking("P2", "B", ("s0", "s2", "s1", "s3")),
    )
    e2 = Experiment2(scen, rankings)
    obs = e2.observations()
    np.testing.assert_allclose(obs[0], [1, 4, 1, 1])
    np.testing.assert_allclose(obs[1], [4, 1, 2, 3])
    np.testing.assert_allclose(e2.mean_ranks(), [1.75, 2.5, 2.5, 4.0])
    np.testing.assert_allclose(e2.relative_ranks(), [1, 2.5, 2.5, 4])
    # 25 % of four observations: one cut from each end
    np.testing.assert_allclose(e2.trimmed_ranks(), [1.0, 2.5, 2.5, 4.0])


@pytest.mark.parametrize("n", [1, 3, 4, 7, 12, 23])
def test_trimmed_mean_is_scipys(n):
    x = np.random.default_rng(n).normal(size=n)
    assert trimmed_mean(x) == pytest.approx(trim_mean(x, 0.25))


_PAIR = {"pair": "p1", "a": {"d1": 0.5, "d2": 0.6, "theta_c_deg": 10}, "b": {"d1": 0.9, "d2": 0.3, "theta_c": 0.2},
         "choice": "a"}
_SCEN = {"type": "scenario", "id": "s1", "d1": 0.4, "d2": 0.6, "theta_c_deg": 10}
_STROKE = {"player": "P1", "d1": 0.62, "d2": 0.41, "theta_c_deg": 17.5, "pocketed": True}
_DECISION = {"table": "8ft", "balls": {"0": [0.5, 0.5], "3": [1.0, 0.6], "11": [1.5, 0.3]}, "group": "solids",
             "ball": 3, "pocket": 2}


def _with(base: dict, **changes) -> dict:
    out = json.loads(json.dumps(base))
    for key, value in changes.items():
        target = out
        *path, last = key.split("__")
        for k in path:
            target = target[k]
        if value is _DROP:
            del target[last]
        else:
            target[last] = value
    return out


_DROP = object()

BAD_STROKES = [
    ([], 1, "(file)", "empty file"),
    (["{not json"], 1, "(json)", "malformed JSON"),
    (['{"player": "P1", "d1": NaN, "d2": 0.4, "theta_c": 0.1, "pocketed": true}'], 1, "(json)", "NaN"),
    ([_STROKE, "[1, 2]"], 2, "(json)", "expected a JSON object"),
    ([_with(_STROKE, d1=_DROP)], 1, "d1", "missing"),
    ([_with(_STROKE, d1="far")], 1, "d1", "must be a number"),
    ([_with(_STROKE, d2=-0.1)], 1, "d2", "distance must be in"),
    ([_with(_STROKE, d1=0.03)], 1, "d1", "distance must be in"),  # closer than two radii
    ([_with(_STROKE, d2=4.0)], 1, "d2", "distance must be in"),  # longer than any table
    ([_with(_STROKE, theta_c_deg=95)], 1, "theta_c_deg", "cut angle"),
    ([_with(_STROKE, theta_c=0.1)], 1, "theta_c_deg", "not both"),
    ([_with(_STROKE, theta_c_deg=_DROP)], 1, "theta_c", "missing"),
    ([_with(_STROKE, pocketed=1)], 1, "pocketed", "true or false"),
    ([_with(_STROKE, speed=2)], 1, "speed", "unknown field"),
    ([_with(_STROKE, player="")], 1, "player", "non-empty"),
    ([_with(_STROKE, id="x"), _with(_STROKE, id="x")], 2, "id", "duplicate"),
    ([_STROKE, _with(_STROKE, decision=_with(_DECISION, balls__16=[1.0, 1.0]))], 2, "decision.balls.16",
     "ball id"),
    ([_with(_STROKE, decision=_with(_DECISION, balls__3=[1.0, float("inf")]))], 1, "(json)", "Infinity"),
    ([_with(_STROKE, decision=_with(_DECISION, balls__3=[0.52, 0.5]))], 1, "decision.balls", "overlap"),
    ([_with(_STROKE, decision=_with(_DECISION, balls__3=[3.0, 0.5]))], 1, "decision.balls", "outside"),
    ([_with(_STROKE, decision=_with(_DECISION, balls__0=_DROP))], 1, "decision.balls", "cue ball"),
    ([_with(_STROKE, decision=_with(_DECISION, ball=11))], 1, "decision.ball", "not a legal target"),
    ([_with(_STROKE, decision=_with(_DECISION, ball=5))], 1, "decision.ball", "object ball in 'balls'"),
    ([_with(_STROKE, decision=_with(_DECISION, pocket=6))], 1, "decision.pocket", "pocket number"),
    ([_with(_STROKE, decision=_with(_DECISION, group="reds"))], 1, "decision.group", "must be one of"),
    ([_with(_STROKE, decision=_with(_DECISION, table="12ft"))], 1, "decision.table", ""),
]


@pytest.mark.parametrize(("rows", "line", "field", "problem"), BAD_STROKES)
def test_bad_stroke_logs_name_file_line_and_field(tmp_path, rows, line, field, problem):
    path = _lines(tmp_path / "strokes.jsonl", rows)
    with pytest.raises(ValueError) as err:
        load_strokes(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}:{line}: field '{field}':"), msg
    assert problem in msg


BAD_EXPERIMENT1 = [
    ([_with(_PAIR, a=_DROP)], "a", "missing"),
    ([_with(_PAIR, a__d2=0)], "a.d2", "distance"),
    ([_with(_PAIR, b__theta_c=2.0)], "b.theta_c", "cut angle"),
    ([_with(_PAIR, choice="c")], "choice", '"a" or "b"'),
    ([_with(_PAIR, choices={"P1": "a"})], "choice", "exactly one"),
    ([_with(_PAIR, choice=_DROP, choices={"P1": "x"})], "choices.P1", '"a" or "b"'),
    ([_PAIR, _PAIR], "pair", "duplicate"),
]


@pytest.mark.parametrize(("rows", "field", "problem"), BAD_EXPERIMENT1)
def test_bad_experiment1(tmp_path, rows, field, problem):
    path = _lines(tmp_path / "experiment1.jsonl", rows)
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}:{len(rows)}: field '{re.escape(field)}':.*{problem}"):
        load_experiment1(path)


def _ranking(order, participant="P1", set_id="A"):
    return {"type": "ranking", "participant": participant, "set": set_id, "easiest_to_hardest": order}


_S2 = _with(_SCEN, id="s2")
BAD_EXPERIMENT2 = [
    ([_SCEN, _S2, _ranking(["s1", "s9"])], 3, "easiest_to_hardest[1]", "unknown scenario"),
    ([_SCEN, _S2, _ranking(["s1", "s1"])], 3, "easiest_to_hardest", "more than once"),
    ([_SCEN, _S2, _ranking(["s1"])], 3, "easiest_to_hardest", "at least two"),
    ([_SCEN, _SCEN, _ranking(["s1", "s2"])], 2, "id", "duplicate scenario"),
    ([_SCEN, _S2, _ranking(["s1", "s2"]), _ranking(["s2", "s1"])], 4, "set", "already ranked"),
    ([_SCEN, _S2, _with(_SCEN, id="s3"), _ranking(["s1", "s2"]), _ranking(["s1", "s3"], "P2")], 5,
     "easiest_to_hardest", "members differ"),
    ([_SCEN, _S2, _with(_SCEN, id="s3"), _ranking(["s1", "s2"])], 3, "id", "never ranked"),
    ([_SCEN, {"type": "vote"}], 2, "type", "must be"),
    ([_SCEN], 1, "type", "no ranking lines"),
]


@pytest.mark.parametrize(("rows", "line", "field", "problem"), BAD_EXPERIMENT2)
def test_bad_experiment2(tmp_path, rows, line, field, problem):
    path = _lines(tmp_path / "experiment2.jsonl", rows)
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}:{line}: field '{re.escape(field)}':.*{problem}"):
        load_experiment2(path)


def test_missing_files_and_folders(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_strokes(tmp_path / "none.jsonl")
    with pytest.raises(ValueError, match="not a directory"):
        load_experiments(tmp_path / "none")
    with pytest.raises(ValueError, match="experiment1.jsonl:0: field '\\(file\\)': no such file"):
        load_experiments(tmp_path)


def test_degree_and_radian_fields_agree(tmp_path):
    a = _lines(tmp_path / "a.jsonl", [_with(_STROKE, theta_c_deg=30, aad_deg=2)])
    b = _lines(tmp_path / "b.jsonl", [_with(_STROKE, theta_c_deg=_DROP, theta_c=math.radians(30),
                                             aad=math.radians(2))])
    sa, sb = load_strokes(a).strokes[0], load_strokes(b).strokes[0]
    assert sa.theta_c == pytest.approx(sb.theta_c) and sa.aad == pytest.approx(sb.aad)


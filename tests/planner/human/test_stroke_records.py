"""Stroke records carry the stroke, the cue ball and the stroke's features: written and
read back unchanged, built from played games by the one features module, and a log from
before they were kept still loads (without them)."""

from __future__ import annotations

import json
import math

import pytest

from physics import CUE, Table, TableState
from planner.human.data.strokes import (
    RECORD_FEATURES,
    StrokeLog,
    StrokeRecord,
    load_strokes,
    record_fields,
    write_strokes,
)
from planner.shots.features import played_shot_features

TABLE = Table.preset("8ft")
STATE = TableState.from_positions({CUE: (0.6, 0.4), 1: (1.3, 0.7), 9: (1.8, 0.2)})

OLD_FORMAT = [  # lines as the log looked before strokes and features were recorded
    {"player": "P1", "d1": 0.62, "d2": 0.41, "theta_c_deg": 17.5, "aad_deg": 1.9, "pocketed": True},
    {"player": "P1", "id": "s2", "d1": 0.9, "d2": 0.3, "theta_c_deg": 30.0, "pocketed": False,
     "decision": {"table": "8ft", "balls": {"0": [0.6, 0.4], "1": [1.3, 0.7]}, "group": "solids", "ball": 1,
                  "pocket": 3}},
]


def _record() -> StrokeRecord:
    f = played_shot_features(TABLE, STATE, 1, 3, 0.45, 0.7)
    return StrokeRecord(player="P1", pocketed=True, id="r1", **record_fields(f, (0.45, 0.7, 0.1, -0.2)))


def test_an_old_format_log_loads_without_strokes_or_features(tmp_path):
    path = tmp_path / "old.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in OLD_FORMAT))
    log = load_strokes(path)
    assert len(log.strokes) == 2 and log.strokes[0].d1 == 0.62
    assert all(s.stroke is None and s.cue is None and s.features is None for s in log.strokes)
    assert not log.has_features
    with pytest.raises(ValueError, match="features"):
        log.features()


def test_a_record_with_its_features_round_trips(tmp_path):
    rec = _record()
    assert set(rec.features) == set(RECORD_FEATURES) and rec.cue == (0.6, 0.4)
    path = write_strokes(tmp_path / "new.jsonl", StrokeLog((rec,)))
    line = json.loads(path.read_text())
    assert line["stroke"]["angle_deg"] == pytest.approx(math.degrees(0.45)) and "approach_deg" in line["features"]
    back = load_strokes(path).strokes[0]
    assert back.stroke == pytest.approx(rec.stroke) and back.cue == rec.cue
    assert back.features == pytest.approx(dict(rec.features))
    f = load_strokes(path).features()
    assert f.row(0) == pytest.approx(played_shot_features(TABLE, STATE, 1, 3, 0.45, 0.7).row(0))


@pytest.mark.parametrize("patch, field", [
    ({"stroke": {"angle_deg": 3, "impulse": -1}}, "stroke.impulse"),
    ({"cue": [0.1]}, "cue"),
    ({"features": {"cue_back": 0.1}}, "features.cue_rail"),
])
def test_bad_stroke_fields_are_named(tmp_path, patch, field):
    row = json.loads(write_strokes(tmp_path / "a.jsonl", StrokeLog((_record(),))).read_text())
    (tmp_path / "b.jsonl").write_text(json.dumps(row | patch) + "\n")
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        load_strokes(tmp_path / "b.jsonl")

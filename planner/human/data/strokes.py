"""A player's stroke log (SPEC §7; paper §IV-2): one record per stroke — the shot's d1,
d2, θc, whether it was pocketed, and optionally the decision (table, balls, group, the
chosen ball and pocket) the γh fit needs, the stroke itself (angle, impulse, tip offsets),
the cue ball's position and the stroke's features (``planner.shots.features``: what the
feature fit needs); the log's loader and writer.  Records written before the stroke and
its features were kept load as before (those fields None)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from physics import EIGHT, N_BALLS, Table, TableState, validate_state
from planner.game.state import Group
from planner.human.data.jsonl import (
    GROUPS,
    N_POCKETS,
    Where,
    angle,
    check_keys,
    number,
    read_jsonl,
    text,
    write_lines,
)
from planner.human.data.scenario import SCENARIO_FIELDS, Scenario, read_scenario, scenario_dict
from planner.shots.features import FEATURES, StrokeFeatures


@dataclass(frozen=True)
class Decision:
    """The table as the player chose a stroke (after placing the cue ball when they had
    ball in hand), the player's group then ("open", "solids" or "stripes"), and the
    chosen object ball and pocket."""

    table: str
    balls: Mapping[int, tuple[float, float]]
    group: str
    ball: int
    pocket: int


#: The features a record keeps besides its d1, d2 and θc (``planner.shots.features``).
RECORD_FEATURES = tuple(f for f in FEATURES if f not in ("d1", "d2", "cut"))
_ANGLE_FEATURES = ("approach",)  # radians inside, degrees in the files ("approach_deg")
_FLAG_FEATURES = ("side_pocket",)  # 0/1 inside, true/false in the files


@dataclass(frozen=True)
class StrokeRecord:
    """One recorded stroke.  ``stroke``: (angle rad, impulse N·s, side, top) as played
    (aimed); ``cue``: the cue ball (x, y) m as struck; ``features``: the values of
    ``RECORD_FEATURES`` (SI units, radians).  Each None where not recorded."""

    player: str
    d1: float
    d2: float
    theta_c: float
    pocketed: bool
    aad: float | None = None
    id: str | None = None
    game: str | None = None
    decision: Decision | None = None
    stroke: tuple[float, float, float, float] | None = None
    cue: tuple[float, float] | None = None
    features: Mapping[str, float] | None = None


def record_fields(features: StrokeFeatures, stroke) -> dict[str, Any]:
    """The StrokeRecord fields of one stroke (row 0 of ``features``) played as ``stroke``
    (angle, impulse, side, top): d1, d2, theta_c, stroke, cue and features."""
    row = features.row(0)
    return {"d1": row["d1"], "d2": row["d2"], "theta_c": row["cut"],
            "stroke": tuple(float(v) for v in stroke), "cue": (float(features.cue_xy[0, 0]), float(features.cue_xy[0, 1])),
            "features": {name: row[name] for name in RECORD_FEATURES}}


@dataclass(frozen=True)
class StrokeLog:
    strokes: tuple[StrokeRecord, ...]
    source: str = "<memory>"

    @property
    def players(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s.player for s in self.strokes))

    def for_player(self, player: str) -> StrokeLog:
        chosen = tuple(s for s in self.strokes if s.player == player)
        if not chosen:
            raise ValueError(f"{self.source}: no strokes of player {player!r} (players: {list(self.players)})")
        return StrokeLog(chosen, self.source)

    def arrays(self) -> dict[str, np.ndarray]:
        """Columns: d1, d2, theta_c, aad (NaN where not recorded), all (n,) float64, and
        pocketed (n,) bool."""
        return {
            "d1": np.array([s.d1 for s in self.strokes], dtype=np.float64),
            "d2": np.array([s.d2 for s in self.strokes], dtype=np.float64),
            "theta_c": np.array([s.theta_c for s in self.strokes], dtype=np.float64),
            "aad": np.array([np.nan if s.aad is None else s.aad for s in self.strokes], dtype=np.float64),
            "pocketed": np.array([s.pocketed for s in self.strokes], dtype=bool),
        }

    @property
    def has_features(self) -> bool:
        """Every record carries its stroke's features (a log from before they were kept does not)."""
        return bool(self.strokes) and all(s.features is not None and s.cue is not None for s in self.strokes)

    def features(self) -> StrokeFeatures:
        """The strokes' features, one row per record; ValueError naming the first record
        without them."""
        for i, s in enumerate(self.strokes):
            if s.features is None or s.cue is None:
                raise ValueError(f"{self.source}: stroke {s.id or i + 1}: field 'features': not recorded "
                                 "(a log from before the stroke's features were kept)")
        rows = [dict(s.features) | {"d1": s.d1, "d2": s.d2, "cut": s.theta_c} for s in self.strokes]
        return StrokeFeatures.from_rows([s.cue for s in self.strokes], rows)


def _decision(where: Where, obj: Any) -> Decision:
    prefix = "decision."
    if not isinstance(obj, dict):
        raise where.error("decision", "must be an object with table, balls, ball, pocket")
    check_keys(where, obj, ("table", "balls", "group", "ball", "pocket"), prefix)
    name = obj.get("table", "8ft")
    try:
        table = Table.preset(name) if isinstance(name, str) else None
    except ValueError as err:
        raise where.error(prefix + "table", str(err)) from None
    if table is None:
        raise where.error(prefix + "table", f"must be a table preset name such as \"8ft\", got {json.dumps(name)}")
    balls_obj = obj.get("balls")
    if not isinstance(balls_obj, dict) or not balls_obj:
        raise where.error(prefix + "balls", "must be an object mapping ball id to [x, y] in metres")
    balls: dict[int, tuple[float, float]] = {}
    for key, xy in balls_obj.items():
        fname = f"{prefix}balls.{key}"
        if not (key.isdigit() and 0 <= int(key) < N_BALLS):
            raise where.error(fname, f"ball id must be 0…{N_BALLS - 1}")
        ok = isinstance(xy, list) and len(xy) == 2 and all(isinstance(v, int | float) and not isinstance(v, bool) for v in xy)
        if not ok or not all(math.isfinite(v) for v in xy):
            raise where.error(fname, f"must be [x, y], finite numbers in metres, got {json.dumps(xy)}")
        balls[int(key)] = (float(xy[0]), float(xy[1]))
    if 0 not in balls:
        raise where.error(prefix + "balls", "the cue ball (id 0) must be on the table")
    try:
        validate_state(table, TableState.from_positions(balls))
    except ValueError as err:
        raise where.error(prefix + "balls", f"impossible position on the {table.name} table: {err}") from None
    group_name = obj.get("group")
    if group_name not in GROUPS:
        raise where.error(prefix + "group", f"must be one of {', '.join(GROUPS)}, got {json.dumps(group_name)}")
    ball = obj.get("ball")
    if isinstance(ball, bool) or not isinstance(ball, int) or ball not in balls or ball == 0:
        raise where.error(prefix + "ball", f"must be the id of an object ball in 'balls', got {json.dumps(ball)}")
    group = GROUPS[group_name]
    own = [b for b in group.balls if b in balls] if group != Group.OPEN else [b for b in balls if b not in (0, EIGHT)]
    legal = own or [EIGHT]
    if ball not in legal:
        raise where.error(prefix + "ball", f"ball {ball} is not a legal target for group {group_name!r} "
                          f"on this table (legal: {legal})")
    pocket = obj.get("pocket")
    if isinstance(pocket, bool) or not isinstance(pocket, int) or not 0 <= pocket < N_POCKETS:
        raise where.error(prefix + "pocket", f"must be a pocket number 0…{N_POCKETS - 1}, got {json.dumps(pocket)}")
    return Decision(table=table.name, balls=balls, group=group_name, ball=ball, pocket=pocket)


def _stroke(where: Where, obj: Any) -> tuple[float, float, float, float]:
    if not isinstance(obj, dict):
        raise where.error("stroke", "must be an object with angle_deg, impulse, side, top")
    check_keys(where, obj, ("angle", "angle_deg", "impulse", "side", "top"), "stroke.")
    angle_rad = angle(where, obj, "angle", "stroke.", required=True)
    impulse = number(where, obj, "impulse", "stroke.")
    if impulse <= 0:
        raise where.error("stroke.impulse", f"must be > 0 N·s, got {impulse}")
    side = number(where, obj, "side", "stroke.") if "side" in obj else 0.0
    top = number(where, obj, "top", "stroke.") if "top" in obj else 0.0
    return angle_rad, impulse, side, top


def _xy(where: Where, obj: Any, name: str) -> tuple[float, float]:
    ok = isinstance(obj, list) and len(obj) == 2 and all(isinstance(v, int | float) and not isinstance(v, bool) for v in obj)
    if not ok or not all(math.isfinite(v) for v in obj):
        raise where.error(name, f"must be [x, y], finite numbers in metres, got {json.dumps(obj)}")
    return float(obj[0]), float(obj[1])


def _features(where: Where, obj: Any) -> dict[str, float]:
    if not isinstance(obj, dict):
        raise where.error("features", f"must be an object with {', '.join(RECORD_FEATURES)}")
    keys = [f + "_deg" if f in _ANGLE_FEATURES else f for f in RECORD_FEATURES]
    check_keys(where, obj, keys, "features.")
    out = {}
    for f in RECORD_FEATURES:
        if f in _FLAG_FEATURES:
            if not isinstance(obj.get(f), bool):
                raise where.error(f"features.{f}", f"must be true or false, got {json.dumps(obj.get(f))}")
            out[f] = float(obj[f])
        elif f in _ANGLE_FEATURES:
            out[f] = angle(where, obj, f, "features.", required=True)
        else:
            out[f] = number(where, obj, f, "features.")
    return out


def _features_dict(features: Mapping[str, float]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in RECORD_FEATURES:
        if f in _FLAG_FEATURES:
            out[f] = bool(features[f])
        elif f in _ANGLE_FEATURES:
            out[f + "_deg"] = math.degrees(features[f])
        else:
            out[f] = features[f]
    return out


def load_strokes(path: str | Path) -> StrokeLog:
    """Read a stroke log.  Each line one recorded direct stroke::

        {"player": "P1", "d1": 0.62, "d2": 0.41, "theta_c_deg": 17.5, "aad_deg": 1.9,
         "pocketed": true}

    optional ``"id"`` (unique), ``"game"``, and ``"decision"``: the table before the stroke
    and the choice made, ``{"table": "8ft", "balls": {"0": [x, y], "3": [x, y], ...},
    "group": "solids", "ball": 3, "pocket": 2}``; ``"stroke"``: the stroke as played,
    ``{"angle_deg": 12.0, "impulse": 0.9, "side": 0.0, "top": 0.2}`` (tip offsets in ball
    radii); ``"cue"``: the cue ball ``[x, y]`` in metres; ``"features"``: the stroke's
    features (``RECORD_FEATURES``: ``{"cue_back": 0.4, "cue_rail": 0.1, "object_rail":
    0.3, "side_pocket": false, "approach_deg": 20.0, "speed": 2.1}``, metres, m/s).
    """
    strokes = []
    ids: dict[str, int] = {}
    for where, obj in read_jsonl(path):
        check_keys(where, obj, ("player", "id", "game", "pocketed", "decision", "stroke", "cue", "features")
                   + SCENARIO_FIELDS)
        player = text(where, obj, "player")
        sid = text(where, obj, "id", required=False)
        if sid is not None:
            if sid in ids:
                raise where.error("id", f"duplicate stroke id {sid!r} (first on line {ids[sid]})")
            ids[sid] = where.line
        game = text(where, obj, "game", required=False)
        scenario = read_scenario(where, obj)
        if "pocketed" not in obj:
            raise where.error("pocketed", "missing")
        if not isinstance(obj["pocketed"], bool):
            raise where.error("pocketed", f"must be true or false, got {json.dumps(obj['pocketed'])}")
        decision = _decision(where, obj["decision"]) if "decision" in obj else None
        strokes.append(
            StrokeRecord(
                player=player, d1=scenario.d1, d2=scenario.d2, theta_c=scenario.theta_c,
                pocketed=obj["pocketed"], aad=scenario.aad, id=sid, game=game, decision=decision,
                stroke=_stroke(where, obj["stroke"]) if "stroke" in obj else None,
                cue=_xy(where, obj["cue"], "cue") if "cue" in obj else None,
                features=_features(where, obj["features"]) if "features" in obj else None,
            )
        )
    return StrokeLog(tuple(strokes), str(path))


def write_strokes(path: str | Path, log: StrokeLog) -> Path:
    rows = []
    for s in log.strokes:
        row: dict[str, Any] = {"player": s.player}
        if s.id is not None:
            row["id"] = s.id
        if s.game is not None:
            row["game"] = s.game
        row |= scenario_dict(Scenario(s.d1, s.d2, s.theta_c, s.aad))
        row["pocketed"] = bool(s.pocketed)
        if s.decision is not None:
            dec = s.decision
            row["decision"] = {
                "table": dec.table,
                "balls": {str(b): [x, y] for b, (x, y) in sorted(dec.balls.items())},
                "group": dec.group,
                "ball": dec.ball,
                "pocket": dec.pocket,
            }
        if s.stroke is not None:
            a, imp, side, top = s.stroke
            row["stroke"] = {"angle_deg": math.degrees(a), "impulse": imp, "side": side, "top": top}
        if s.cue is not None:
            row["cue"] = [s.cue[0], s.cue[1]]
        if s.features is not None:
            row["features"] = _features_dict(s.features)
        rows.append(row)
    return write_lines(path, rows)

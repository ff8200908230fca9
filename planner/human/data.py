"""Data files of the human model (SPEC §7; paper §IV): the two psychological experiments
and a player's stroke log.  The formats are documented, with examples, in
``docs/human-data.md``; this module is the one place that reads and writes them.

All three are JSON Lines: one JSON object per line, blank lines ignored.  Distances in
metres; angles in radians (``theta_c``, ``aad``) or degrees (``theta_c_deg``, ``aad_deg``),
exactly one of the two.  Loaders are strict: every problem raises ``ValueError`` with the
message ``"<file>:<line>: field '<field>': <problem>"``.

Conventions: larger κ means easier; a ranking lists scenarios easiest first, so rank 1 is
the easiest and rank N the hardest.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import rankdata

from physics import DEFAULT_PARAMS, EIGHT, Table, TableState
from physics.state import validate_state
from planner.game.state import Group

EXPERIMENT1_FILE = "experiment1.jsonl"
EXPERIMENT2_FILE = "experiment2.jsonl"
TRIM_PROPORTION = 0.25
N_POCKETS = 6
N_BALLS = 16
GROUPS = {"open": Group.OPEN, "solids": Group.SOLIDS, "stripes": Group.STRIPES}
#: No recorded distance can exceed the diagonal of the largest table preset, m.
MAX_DISTANCE = math.hypot(Table.preset("9ft").length, Table.preset("9ft").width)
#: Centres of two balls are never closer than this, m.
MIN_D1 = 2.0 * DEFAULT_PARAMS.radius


# --------------------------------------------------------------------------- records


@dataclass(frozen=True)
class Scenario:
    """One shot as a participant sees it: d1 cue–object, d2 object–pocket (m), θc cut angle
    (rad, in [0, π/2)), aad the allowed angular deviation θu − θl (rad) when known."""

    d1: float
    d2: float
    theta_c: float
    aad: float | None = None
    id: str | None = None


@dataclass(frozen=True)
class PairChoice:
    """Experiment 1: which of two balls (``a`` or ``b``) looks easier to pocket.

    ``n_a``/``n_b`` count the participants choosing each; ``choice`` is the dominant answer
    (``None`` when the vote is tied: the pair then has no dominant decision).
    """

    id: str
    a: Scenario
    b: Scenario
    n_a: int
    n_b: int

    @property
    def choice(self) -> str | None:
        if self.n_a == self.n_b:
            return None
        return "a" if self.n_a > self.n_b else "b"


@dataclass(frozen=True)
class Experiment1:
    pairs: tuple[PairChoice, ...]
    source: str = "<memory>"

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(scenarios_a, scenarios_b, choice): (J, 3) arrays of [d1, d2, θc] and a (J,) int
        array, +1 when ``a`` is the dominant choice, −1 for ``b``, 0 for a tied vote."""
        a = np.array([[p.a.d1, p.a.d2, p.a.theta_c] for p in self.pairs], dtype=np.float64)
        b = np.array([[p.b.d1, p.b.d2, p.b.theta_c] for p in self.pairs], dtype=np.float64)
        choice = np.array([{"a": 1, "b": -1, None: 0}[p.choice] for p in self.pairs], dtype=np.int64)
        return a.reshape(-1, 3), b.reshape(-1, 3), choice


@dataclass(frozen=True)
class Ranking:
    """Experiment 2: one participant's arrangement of one set, easiest first."""

    participant: str
    set_id: str
    easiest_to_hardest: tuple[str, ...]


@dataclass(frozen=True)
class Experiment2:
    """Scenarios (each with an id) and the participants' rankings of sets of them.

    Each ranking of a set of m scenarios gives every member an absolute-rank observation
    on the scale [1, N] (N = number of scenarios): position r (1 = easiest) maps to
    b = 1 + (N − 1)(r − 1)/(m − 1).  From these (paper §IV-1):

    - β_k: the mean of scenario k's observations; β_k,25 their 25 %-trimmed mean
      (``scipy.stats.trim_mean(obs, 0.25)``: a quarter cut from each end).
    - α_k: the relative rank, 1…N, of scenario k when sorted by β_k (ties share the mean
      rank).
    """

    scenarios: tuple[Scenario, ...]
    rankings: tuple[Ranking, ...]
    source: str = "<memory>"

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.scenarios)

    def arrays(self) -> np.ndarray:
        """(N, 3) array of [d1, d2, θc] in scenario order."""
        return np.array([[s.d1, s.d2, s.theta_c] for s in self.scenarios], dtype=np.float64)

    def sets(self) -> dict[str, tuple[int, ...]]:
        """Set id -> scenario indices (in first-seen order)."""
        index = {sid: k for k, sid in enumerate(self.ids)}
        out: dict[str, tuple[int, ...]] = {}
        for r in self.rankings:
            out.setdefault(r.set_id, tuple(index[s] for s in r.easiest_to_hardest))
        return out

    def observations(self) -> list[np.ndarray]:
        """Per scenario, the absolute-rank observations b (see the class docstring)."""
        n = len(self.scenarios)
        index = {sid: k for k, sid in enumerate(self.ids)}
        obs: list[list[float]] = [[] for _ in range(n)]
        for r in self.rankings:
            m = len(r.easiest_to_hardest)
            for pos, sid in enumerate(r.easiest_to_hardest):
                obs[index[sid]].append(1.0 + (n - 1) * pos / (m - 1))
        return [np.array(o) for o in obs]

    def mean_ranks(self) -> np.ndarray:
        """β_k, (N,)."""
        return np.array([o.mean() for o in self.observations()])

    def trimmed_ranks(self, proportion: float = TRIM_PROPORTION) -> np.ndarray:
        """β_k,25 (or another trim proportion per end), (N,)."""
        return np.array([trimmed_mean(o, proportion) for o in self.observations()])

    def relative_ranks(self) -> np.ndarray:
        """α_k ∈ {1, …, N} (mean rank on ties), (N,)."""
        return average_ranks(self.mean_ranks())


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


@dataclass(frozen=True)
class StrokeRecord:
    player: str
    d1: float
    d2: float
    theta_c: float
    pocketed: bool
    aad: float | None = None
    id: str | None = None
    game: str | None = None
    decision: Decision | None = None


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


# --------------------------------------------------------------------------- statistics


def trimmed_mean(values: Sequence[float] | np.ndarray, proportion: float = TRIM_PROPORTION) -> float:
    """Mean after cutting ⌊proportion · n⌋ of the smallest and as many of the largest values
    (the definition of ``scipy.stats.trim_mean``)."""
    x = np.sort(np.asarray(values, dtype=np.float64).ravel())
    if x.size == 0:
        raise ValueError("trimmed_mean: no values")
    if not 0.0 <= proportion < 0.5:
        raise ValueError(f"trimmed_mean: proportion must be in [0, 0.5), got {proportion}")
    cut = int(proportion * x.size)
    return float(x[cut : x.size - cut].mean())


def average_ranks(values: np.ndarray) -> np.ndarray:
    """Ranks 1…n of ``values`` along the last axis, ascending, ties sharing their mean rank."""
    return rankdata(np.asarray(values, dtype=np.float64), method="average", axis=-1)


# --------------------------------------------------------------------------- parsing


class _Where:
    """File and line of the record being read, to name them in errors."""

    def __init__(self, path: str, line: int) -> None:
        self.path, self.line = path, line

    def error(self, fieldname: str, problem: str) -> ValueError:
        return ValueError(f"{self.path}:{self.line}: field '{fieldname}': {problem}")


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} is not allowed")


def _read_jsonl(path: str | Path) -> list[tuple[_Where, dict[str, Any]]]:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{p}:0: field '(file)': no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{p}:0: field '(file)': cannot read ({err})") from None
    records = []
    for n, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        where = _Where(str(p), n)
        try:
            obj = json.loads(raw, parse_constant=_reject_constant)
        except json.JSONDecodeError as err:
            raise where.error("(json)", f"malformed JSON at column {err.colno}: {err.msg}") from None
        except ValueError as err:
            raise where.error("(json)", str(err)) from None
        if not isinstance(obj, dict):
            raise where.error("(json)", f"expected a JSON object, got {type(obj).__name__}")
        records.append((where, obj))
    if not records:
        raise ValueError(f"{p}:1: field '(file)': empty file, expected one JSON object per line")
    return records


def _check_keys(where: _Where, obj: Mapping[str, Any], allowed: Iterable[str], prefix: str = "") -> None:
    allowed = set(allowed)
    for key in obj:
        if key not in allowed:
            raise where.error(prefix + key, f"unknown field (allowed: {', '.join(sorted(allowed))})")


def _number(where: _Where, obj: Mapping[str, Any], key: str, prefix: str = "") -> float:
    name = prefix + key
    if key not in obj:
        raise where.error(name, "missing")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(name, f"must be a number, got {json.dumps(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise where.error(name, f"must be finite, got {value}")
    return value


def _text(where: _Where, obj: Mapping[str, Any], key: str, prefix: str = "", required: bool = True) -> str | None:
    name = prefix + key
    if key not in obj:
        if required:
            raise where.error(name, "missing")
        return None
    value = obj[key]
    if not isinstance(value, str) or not value.strip():
        raise where.error(name, f"must be a non-empty string, got {json.dumps(value)}")
    return value


def _angle(where: _Where, obj: Mapping[str, Any], key: str, prefix: str, required: bool) -> float | None:
    """Read ``key`` (radians) or ``key_deg`` (degrees), exactly one."""
    deg_key = key + "_deg"
    has_rad, has_deg = key in obj, deg_key in obj
    if has_rad and has_deg:
        raise where.error(prefix + deg_key, f"give '{prefix}{key}' (radians) or '{prefix}{deg_key}' (degrees), not both")
    if not (has_rad or has_deg):
        if required:
            raise where.error(prefix + key, f"missing (give '{prefix}{key}' in radians or '{prefix}{deg_key}' in degrees)")
        return None
    if has_rad:
        return _number(where, obj, key, prefix)
    return math.radians(_number(where, obj, deg_key, prefix))


_SCENARIO_FIELDS = ("d1", "d2", "theta_c", "theta_c_deg", "aad", "aad_deg")


def _scenario(where: _Where, obj: Mapping[str, Any], prefix: str = "", sid: str | None = None) -> Scenario:
    d1 = _number(where, obj, "d1", prefix)
    d2 = _number(where, obj, "d2", prefix)
    for key, value, low in (("d1", d1, MIN_D1), ("d2", d2, 0.0)):
        if not low < value <= MAX_DISTANCE:
            raise where.error(prefix + key, f"distance must be in ({low:.4g}, {MAX_DISTANCE:.4g}] m, got {value}")
    theta = _angle(where, obj, "theta_c", prefix, required=True)
    if not 0.0 <= theta < math.pi / 2:
        name = prefix + ("theta_c" if "theta_c" in obj else "theta_c_deg")
        raise where.error(name, f"cut angle must be in [0, 90) degrees, got {math.degrees(theta):.6g} degrees")
    aad = _angle(where, obj, "aad", prefix, required=False)
    if aad is not None and not 0.0 <= aad < math.pi:
        name = prefix + ("aad" if "aad" in obj else "aad_deg")
        raise where.error(name, f"allowed angular deviation must be in [0, 180) degrees, got {math.degrees(aad):.6g}")
    return Scenario(d1=d1, d2=d2, theta_c=theta, aad=aad, id=sid)


def load_experiment1(path: str | Path) -> Experiment1:
    """Read an experiment-1 file (pairwise choices).  Each line::

        {"pair": "p01", "a": {"d1": 0.52, "d2": 0.81, "theta_c_deg": 20},
         "b": {"d1": 1.1, "d2": 0.35, "theta_c_deg": 5}, "choice": "a"}

    with either ``"choice"`` (the dominant answer, ``"a"`` or ``"b"``) or ``"choices"``
    (participant id -> ``"a"``/``"b"``).  Pair ids are unique.
    """
    pairs = []
    seen: dict[str, int] = {}
    for where, obj in _read_jsonl(path):
        _check_keys(where, obj, ("pair", "a", "b", "choice", "choices"))
        pid = _text(where, obj, "pair")
        if pid in seen:
            raise where.error("pair", f"duplicate pair id {pid!r} (first on line {seen[pid]})")
        seen[pid] = where.line
        sides = {}
        for side in ("a", "b"):
            if side not in obj:
                raise where.error(side, "missing (a scenario object with d1, d2, theta_c)")
            if not isinstance(obj[side], dict):
                raise where.error(side, "must be an object with d1, d2, theta_c")
            _check_keys(where, obj[side], _SCENARIO_FIELDS, prefix=f"{side}.")
            sides[side] = _scenario(where, obj[side], prefix=f"{side}.")
        has_one, has_many = "choice" in obj, "choices" in obj
        if has_one == has_many:
            raise where.error("choice", "give exactly one of 'choice' (dominant answer) or 'choices' (per participant)")
        if has_one:
            if obj["choice"] not in ("a", "b"):
                raise where.error("choice", f"must be \"a\" or \"b\", got {json.dumps(obj['choice'])}")
            n_a, n_b = (1, 0) if obj["choice"] == "a" else (0, 1)
        else:
            choices = obj["choices"]
            if not isinstance(choices, dict) or not choices:
                raise where.error("choices", "must be a non-empty object: participant id -> \"a\" or \"b\"")
            for participant, answer in choices.items():
                if not participant.strip():
                    raise where.error("choices", "participant ids must be non-empty")
                if answer not in ("a", "b"):
                    raise where.error(f"choices.{participant}", f"must be \"a\" or \"b\", got {json.dumps(answer)}")
            n_a = sum(1 for v in choices.values() if v == "a")
            n_b = len(choices) - n_a
        pairs.append(PairChoice(id=pid, a=sides["a"], b=sides["b"], n_a=n_a, n_b=n_b))
    return Experiment1(tuple(pairs), str(path))


def load_experiment2(path: str | Path) -> Experiment2:
    """Read an experiment-2 file (rankings).  Two kinds of line::

        {"type": "scenario", "id": "s01", "d1": 0.4, "d2": 0.6, "theta_c_deg": 10}
        {"type": "ranking", "participant": "P01", "set": "A",
         "easiest_to_hardest": ["s03", "s01", "s07", "s12", "s05", "s09"]}

    Ids are consistent: scenario ids unique, rankings name only defined scenarios, each at
    most once; every ranking of a set has the same members; a participant ranks a set once;
    every scenario is ranked at least once; at least two scenarios per ranking.
    """
    scenarios: list[Scenario] = []
    scenario_line: dict[str, int] = {}
    ranking_lines: list[tuple[_Where, dict[str, Any]]] = []
    for where, obj in _read_jsonl(path):
        kind = obj.get("type")
        if kind == "scenario":
            _check_keys(where, obj, ("type", "id") + _SCENARIO_FIELDS)
            sid = _text(where, obj, "id")
            if sid in scenario_line:
                raise where.error("id", f"duplicate scenario id {sid!r} (first on line {scenario_line[sid]})")
            scenario_line[sid] = where.line
            scenarios.append(_scenario(where, obj, sid=sid))
        elif kind == "ranking":
            _check_keys(where, obj, ("type", "participant", "set", "easiest_to_hardest"))
            ranking_lines.append((where, obj))
        else:
            raise where.error("type", f"must be \"scenario\" or \"ranking\", got {json.dumps(kind)}")
    if not scenarios:
        raise ValueError(f"{path}:1: field 'type': no scenario lines")
    if not ranking_lines:
        raise ValueError(f"{path}:1: field 'type': no ranking lines")
    rankings = []
    members: dict[str, tuple[frozenset[str], int]] = {}
    ranked_by: dict[tuple[str, str], int] = {}
    for where, obj in ranking_lines:
        participant = _text(where, obj, "participant")
        set_id = _text(where, obj, "set")
        order = obj.get("easiest_to_hardest")
        if not isinstance(order, list) or len(order) < 2:
            raise where.error("easiest_to_hardest", "must be a list of at least two scenario ids")
        for i, sid in enumerate(order):
            if not isinstance(sid, str) or sid not in scenario_line:
                raise where.error(f"easiest_to_hardest[{i}]", f"unknown scenario id {json.dumps(sid)}")
        if len(set(order)) != len(order):
            dup = next(s for s in order if order.count(s) > 1)
            raise where.error("easiest_to_hardest", f"scenario {dup!r} listed more than once")
        key = (participant, set_id)
        if key in ranked_by:
            raise where.error("set", f"participant {participant!r} already ranked set {set_id!r} on line {ranked_by[key]}")
        ranked_by[key] = where.line
        these = frozenset(order)
        if set_id in members and members[set_id][0] != these:
            raise where.error(
                "easiest_to_hardest", f"members differ from set {set_id!r} as ranked on line {members[set_id][1]}"
            )
        members.setdefault(set_id, (these, where.line))
        rankings.append(Ranking(participant, set_id, tuple(order)))
    ranked = set().union(*(m for m, _ in members.values()))
    for s in scenarios:
        if s.id not in ranked:
            raise ValueError(f"{path}:{scenario_line[s.id]}: field 'id': scenario {s.id!r} is never ranked")
    return Experiment2(tuple(scenarios), tuple(rankings), str(path))


def _decision(where: _Where, obj: Any) -> Decision:
    prefix = "decision."
    if not isinstance(obj, dict):
        raise where.error("decision", "must be an object with table, balls, ball, pocket")
    _check_keys(where, obj, ("table", "balls", "group", "ball", "pocket"), prefix)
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


def load_strokes(path: str | Path) -> StrokeLog:
    """Read a stroke log.  Each line one recorded direct stroke::

        {"player": "P1", "d1": 0.62, "d2": 0.41, "theta_c_deg": 17.5, "aad_deg": 1.9,
         "pocketed": true}

    optional ``"id"`` (unique), ``"game"``, and ``"decision"``: the table before the stroke
    and the choice made, ``{"table": "8ft", "balls": {"0": [x, y], "3": [x, y], ...},
    "group": "solids", "ball": 3, "pocket": 2}``.
    """
    strokes = []
    ids: dict[str, int] = {}
    for where, obj in _read_jsonl(path):
        _check_keys(where, obj, ("player", "id", "game", "pocketed", "decision") + _SCENARIO_FIELDS)
        player = _text(where, obj, "player")
        sid = _text(where, obj, "id", required=False)
        if sid is not None:
            if sid in ids:
                raise where.error("id", f"duplicate stroke id {sid!r} (first on line {ids[sid]})")
            ids[sid] = where.line
        game = _text(where, obj, "game", required=False)
        scenario = _scenario(where, obj)
        if "pocketed" not in obj:
            raise where.error("pocketed", "missing")
        if not isinstance(obj["pocketed"], bool):
            raise where.error("pocketed", f"must be true or false, got {json.dumps(obj['pocketed'])}")
        decision = _decision(where, obj["decision"]) if "decision" in obj else None
        strokes.append(
            StrokeRecord(
                player=player, d1=scenario.d1, d2=scenario.d2, theta_c=scenario.theta_c,
                pocketed=obj["pocketed"], aad=scenario.aad, id=sid, game=game, decision=decision,
            )
        )
    return StrokeLog(tuple(strokes), str(path))


def load_experiments(directory: str | Path) -> tuple[Experiment1, Experiment2]:
    """Both experiment files from a folder: ``experiment1.jsonl`` and ``experiment2.jsonl``."""
    d = Path(directory)
    if not d.is_dir():
        raise ValueError(f"{d}:0: field '(directory)': not a directory")
    return load_experiment1(d / EXPERIMENT1_FILE), load_experiment2(d / EXPERIMENT2_FILE)


# --------------------------------------------------------------------------- writing


def _scenario_dict(s: Scenario, with_id: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {"id": s.id} if with_id else {}
    out |= {"d1": s.d1, "d2": s.d2, "theta_c_deg": math.degrees(s.theta_c)}
    if s.aad is not None:
        out["aad_deg"] = math.degrees(s.aad)
    return out


def _write_lines(path: str | Path, rows: Iterable[dict[str, Any]]) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("".join(json.dumps(r, allow_nan=False) + "\n" for r in rows), encoding="utf-8")
    return p


def write_experiment1(path: str | Path, exp: Experiment1, choices: Mapping[str, Mapping[str, str]] | None = None) -> Path:
    """Write experiment 1; with ``choices`` (pair id -> participant -> "a"/"b") the
    per-participant answers, else each pair's dominant choice."""
    rows = []
    for p in exp.pairs:
        row: dict[str, Any] = {"pair": p.id, "a": _scenario_dict(p.a), "b": _scenario_dict(p.b)}
        if choices is not None:
            row["choices"] = dict(choices[p.id])
        elif p.choice is None:
            raise ValueError(f"pair {p.id!r}: tied vote, write it with per-participant choices")
        else:
            row["choice"] = p.choice
        rows.append(row)
    return _write_lines(path, rows)


def write_experiment2(path: str | Path, exp: Experiment2) -> Path:
    rows = [{"type": "scenario"} | _scenario_dict(s, with_id=True) for s in exp.scenarios]
    rows += [
        {"type": "ranking", "participant": r.participant, "set": r.set_id, "easiest_to_hardest": list(r.easiest_to_hardest)}
        for r in exp.rankings
    ]
    return _write_lines(path, rows)


def write_strokes(path: str | Path, log: StrokeLog) -> Path:
    rows = []
    for s in log.strokes:
        row: dict[str, Any] = {"player": s.player}
        if s.id is not None:
            row["id"] = s.id
        if s.game is not None:
            row["game"] = s.game
        row |= _scenario_dict(Scenario(s.d1, s.d2, s.theta_c, s.aad))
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
        rows.append(row)
    return _write_lines(path, rows)

"""The two psychological experiments' files (SPEC §7; paper §IV-1): scenarios, pair
choices (experiment 1) and rankings (experiment 2), their loaders and writers, and the
trimmed means and average ranks the κh fit compares against."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import rankdata

from planner.human.data.jsonl import (
    Where,
    check_keys,
    read_jsonl,
    text,
    write_lines,
)
from planner.human.data.scenario import SCENARIO_FIELDS, Scenario, read_scenario, scenario_dict

EXPERIMENT1_FILE = "experiment1.jsonl"
EXPERIMENT2_FILE = "experiment2.jsonl"
TRIM_PROPORTION = 0.25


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


def load_experiment1(path: str | Path) -> Experiment1:
    """Read an experiment-1 file (pairwise choices).  Each line::

        {"pair": "p01", "a": {"d1": 0.52, "d2": 0.81, "theta_c_deg": 20},
         "b": {"d1": 1.1, "d2": 0.35, "theta_c_deg": 5}, "choice": "a"}

    with either ``"choice"`` (the dominant answer, ``"a"`` or ``"b"``) or ``"choices"``
    (participant id -> ``"a"``/``"b"``).  Pair ids are unique.
    """
    pairs = []
    seen: dict[str, int] = {}
    for where, obj in read_jsonl(path):
        check_keys(where, obj, ("pair", "a", "b", "choice", "choices"))
        pid = text(where, obj, "pair")
        if pid in seen:
            raise where.error("pair", f"duplicate pair id {pid!r} (first on line {seen[pid]})")
        seen[pid] = where.line
        sides = {}
        for side in ("a", "b"):
            if side not in obj:
                raise where.error(side, "missing (a scenario object with d1, d2, theta_c)")
            if not isinstance(obj[side], dict):
                raise where.error(side, "must be an object with d1, d2, theta_c")
            check_keys(where, obj[side], SCENARIO_FIELDS, prefix=f"{side}.")
            sides[side] = read_scenario(where, obj[side], prefix=f"{side}.")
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
    ranking_lines: list[tuple[Where, dict[str, Any]]] = []
    for where, obj in read_jsonl(path):
        kind = obj.get("type")
        if kind == "scenario":
            check_keys(where, obj, ("type", "id") + SCENARIO_FIELDS)
            sid = text(where, obj, "id")
            if sid in scenario_line:
                raise where.error("id", f"duplicate scenario id {sid!r} (first on line {scenario_line[sid]})")
            scenario_line[sid] = where.line
            scenarios.append(read_scenario(where, obj, sid=sid))
        elif kind == "ranking":
            check_keys(where, obj, ("type", "participant", "set", "easiest_to_hardest"))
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
        participant = text(where, obj, "participant")
        set_id = text(where, obj, "set")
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


def load_experiments(directory: str | Path) -> tuple[Experiment1, Experiment2]:
    """Both experiment files from a folder: ``experiment1.jsonl`` and ``experiment2.jsonl``."""
    d = Path(directory)
    if not d.is_dir():
        raise ValueError(f"{d}:0: field '(directory)': not a directory")
    return load_experiment1(d / EXPERIMENT1_FILE), load_experiment2(d / EXPERIMENT2_FILE)


def write_experiment1(path: str | Path, exp: Experiment1, choices: Mapping[str, Mapping[str, str]] | None = None) -> Path:
    """Write experiment 1; with ``choices`` (pair id -> participant -> "a"/"b") the
    per-participant answers, else each pair's dominant choice."""
    rows = []
    for p in exp.pairs:
        row: dict[str, Any] = {"pair": p.id, "a": scenario_dict(p.a), "b": scenario_dict(p.b)}
        if choices is not None:
            row["choices"] = dict(choices[p.id])
        elif p.choice is None:
            raise ValueError(f"pair {p.id!r}: tied vote, write it with per-participant choices")
        else:
            row["choice"] = p.choice
        rows.append(row)
    return write_lines(path, rows)


def write_experiment2(path: str | Path, exp: Experiment2) -> Path:
    rows = [{"type": "scenario"} | scenario_dict(s, with_id=True) for s in exp.scenarios]
    rows += [
        {"type": "ranking", "participant": r.participant, "set": r.set_id, "easiest_to_hardest": list(r.easiest_to_hardest)}
        for r in exp.rankings
    ]
    return write_lines(path, rows)

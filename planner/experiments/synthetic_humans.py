"""Synthetic human data with known parameters (SPEC §7), so the fits of
``planner.human.fit`` can be tested without a lab.

- A simulated population perceives a shot's ease as κ + ε: κ a chosen form of (12) with
  chosen coefficients, ε ~ N(0, (noise · std κ)²) drawn per participant and scenario
  (a participant sees a scenario the same way in every set), std taken over the
  experiment's scenarios.  This is the Thurstone observer the fit assumes.
- A player pockets a stroke with probability fp(κh) (``PocketProbabilityMap``).

- ``synthetic_games``: whole games between two simulated humans of one known model (γh,
  fp, κh, σ; ``planner.agents.ModelHuman``) — a dyad of equal skill, as the paper's third
  experiment — logged as a stroke log whose records carry their decisions.

Scenarios are drawn on an 8 ft table: d1, d2 ∈ [0.1, 1.5] m, θc ∈ [0, 70°] by default,
stratified (Latin hypercube) so a small sample spans the ranges.  Every generator takes
a seeded ``numpy.random.Generator``; the writers are ``planner.human.data``'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physics import DEFAULT_PARAMS, Params, Stroke, Table, TableState
from planner.agents import Action, ModelHuman
from planner.game.rules import Foul
from planner.game.runner import GameRecord, play_game
from planner.game.state import GameState, Group, RulesConfig, place_cue_ball
from planner.human.data.experiments import (
    EXPERIMENT1_FILE,
    EXPERIMENT2_FILE,
    Experiment1,
    Experiment2,
    PairChoice,
    Ranking,
    write_experiment1,
    write_experiment2,
)
from planner.human.data.scenario import Scenario
from planner.human.data.strokes import (
    Decision,
    StrokeLog,
    StrokeRecord,
    record_fields,
    write_strokes,
)
from planner.human.kappa_fit import EQ15_PARAMS, kappa
from planner.human.model import HumanModel
from planner.shots.difficulty import expert_difficulty
from planner.shots.features import played_shot_features, stroke_features
from planner.shots.probability import PLAYER_ONE, PocketProbabilityMap

D_RANGE = (0.1, 1.5)
THETA_MAX = math.radians(70.0)
#: Half-width of the window an object ball must pass to drop (mouth minus a radius), m.
POCKET_HALF_WIDTH = 0.035


def random_scenarios(
    rng: np.random.Generator, n: int, *, d_range: tuple[float, float] = D_RANGE, theta_max: float = THETA_MAX
) -> np.ndarray:
    """(n, 3) shots [d1, d2, θc] (m, m, rad), Latin-hypercube stratified over the box."""
    if n < 1:
        raise ValueError(f"n must be ≥ 1, got {n}")
    lo, hi = d_range
    if not 0 < lo < hi:
        raise ValueError(f"d_range must satisfy 0 < lo < hi, got {d_range}")
    if not 0 < theta_max < math.pi / 2:
        raise ValueError(f"theta_max must be in (0, π/2), got {theta_max}")
    u = (np.stack([rng.permutation(n) for _ in range(3)], axis=1) + rng.random((n, 3))) / n
    return np.column_stack([lo + u[:, 0] * (hi - lo), lo + u[:, 1] * (hi - lo), u[:, 2] * theta_max])


def scenario_aad(d1, d2, theta_c, radius: float = DEFAULT_PARAMS.radius,
                  half_width: float = POCKET_HALF_WIDTH) -> np.ndarray:
    """A rough allowed angular deviation (rad) from d1, d2 and θc alone, for synthetic logs
    (``planner.shots.simulated_aad`` computes the real one from a table): the object ball may leave
    within ±atan(w/d2) of the pocket line, and its direction turns d1/(2R cos θc) times
    as fast as the cue's aim, so AAD ≈ 4R cos θc · atan(w/d2) / d1."""
    d1, d2, th = (np.asarray(v, dtype=np.float64) for v in (d1, d2, theta_c))
    return 4.0 * radius * np.cos(th) * np.arctan(half_width / d2) / d1


def _perceived(rng: np.random.Generator, k: np.ndarray, n_participants: int, noise: float) -> np.ndarray:
    """(P, K) perceived ease: κ plus per-participant, per-scenario Gaussian noise."""
    return k[None, :] + noise * k.std() * rng.standard_normal((n_participants, k.size))


def synthetic_experiment1(
    rng: np.random.Generator,
    *,
    form: str = "kappa5",
    params: Mapping[str, float] = EQ15_PARAMS,
    n_pairs: int = 18,
    n_participants: int = 25,
    noise: float = 0.2,
    max_expert_ratio: float = 2.0,
) -> tuple[Experiment1, dict[str, dict[str, str]]]:
    """Experiment 1: ``n_pairs`` pairs of shots of similar expert difficulty (κ (8) within a
    factor ``max_expert_ratio``, as the paper's pairs of similar AAD), each judged by every
    participant: the ball with the larger perceived ease is chosen.

    Returns the experiment and the per-participant answers (pair -> participant -> "a"/"b").
    """
    if n_pairs < 1 or n_participants < 1:
        raise ValueError("n_pairs and n_participants must be ≥ 1")
    a_rows: list[np.ndarray] = []
    b_rows: list[np.ndarray] = []
    while len(a_rows) < n_pairs:
        cand = random_scenarios(rng, 2 * n_pairs)
        ka = expert_difficulty(*cand[:n_pairs].T)
        kb = expert_difficulty(*cand[n_pairs:].T)
        for i in np.flatnonzero(np.abs(np.log(ka / kb)) < math.log(max_expert_ratio)):
            if len(a_rows) < n_pairs:
                a_rows.append(cand[i])
                b_rows.append(cand[n_pairs + i])
    a, b = np.array(a_rows), np.array(b_rows)
    k = kappa(form, params, *np.concatenate([a, b]).T)
    seen = _perceived(rng, k, n_participants, noise)
    pairs, answers = [], {}
    for j in range(n_pairs):
        pid = f"p{j + 1:02d}"
        picks = np.where(seen[:, j] > seen[:, n_pairs + j], "a", "b")
        answers[pid] = {f"P{i + 1:02d}": str(c) for i, c in enumerate(picks)}
        n_a = int((picks == "a").sum())
        pairs.append(PairChoice(pid, Scenario(*a[j]), Scenario(*b[j]), n_a=n_a, n_b=n_participants - n_a))
    return Experiment1(tuple(pairs), "<synthetic>"), answers


def covering_sets(n_scenarios: int, set_size: int) -> list[tuple[int, ...]]:
    """Sets of ``set_size`` of ``n_scenarios`` that together contain every pair: cut the
    scenarios into groups of set_size/2 and take the union of each two groups (for 12 and
    6, the paper's six sets of six)."""
    if set_size < 2 or set_size % 2 or n_scenarios % (set_size // 2) or n_scenarios < set_size:
        raise ValueError(
            f"need an even set_size ≥ 2 whose half divides n_scenarios ≥ set_size, got {n_scenarios}, {set_size}"
        )
    half = set_size // 2
    groups = [tuple(range(i, i + half)) for i in range(0, n_scenarios, half)]
    return [groups[i] + groups[j] for i in range(len(groups)) for j in range(i + 1, len(groups))]


def synthetic_experiment2(
    rng: np.random.Generator,
    *,
    form: str = "kappa5",
    params: Mapping[str, float] = EQ15_PARAMS,
    n_scenarios: int = 12,
    set_size: int = 6,
    n_participants: int = 23,
    noise: float = 0.2,
) -> Experiment2:
    """Experiment 2: ``n_scenarios`` shots in the sets of ``covering_sets`` (scenarios
    shuffled into them); every participant orders every set by perceived ease."""
    shots = random_scenarios(rng, n_scenarios)
    ids = [f"s{k + 1:02d}" for k in range(n_scenarios)]
    k = kappa(form, params, *shots.T)
    seen = _perceived(rng, k, n_participants, noise)
    perm = rng.permutation(n_scenarios)
    sets = [tuple(int(perm[i]) for i in s) for s in covering_sets(n_scenarios, set_size)]
    rankings = []
    for p in range(n_participants):
        for g, members in enumerate(sets):
            order = sorted(members, key=lambda m: -seen[p, m])
            rankings.append(Ranking(f"P{p + 1:02d}", chr(ord("A") + g), tuple(ids[m] for m in order)))
    scenarios = tuple(Scenario(*shots[i], id=ids[i]) for i in range(n_scenarios))
    return Experiment2(scenarios, tuple(rankings), "<synthetic>")


def synthetic_strokes(
    rng: np.random.Generator,
    n: int,
    *,
    fp: PocketProbabilityMap = PLAYER_ONE,
    form: str = "kappa5",
    params: Mapping[str, float] = EQ15_PARAMS,
    player: str = "P1",
    with_aad: bool = True,
    d_range: tuple[float, float] = D_RANGE,
    theta_max: float = THETA_MAX,
) -> StrokeLog:
    """``n`` recorded strokes of one player whose true Ph = fp(κh), κh the given form;
    pocketed ~ Bernoulli(Ph); AAD from ``scenario_aad``."""
    shots = random_scenarios(rng, n, d_range=d_range, theta_max=theta_max)
    hit = rng.random(n) < fp(kappa(form, params, *shots.T))
    aad = scenario_aad(*shots.T) if with_aad else np.full(n, np.nan)
    strokes = tuple(
        StrokeRecord(player=player, d1=float(d1), d2=float(d2), theta_c=float(th), pocketed=bool(h),
                     aad=float(a) if with_aad else None, id=f"{player}-{i + 1:05d}")
        for i, ((d1, d2, th), h, a) in enumerate(zip(shots, hit, aad, strict=True))
    )
    return StrokeLog(strokes, "<synthetic>")


def write_synthetic_dataset(
    directory: str | Path,
    seed: int,
    *,
    n_strokes: int = 2000,
    fp: PocketProbabilityMap = PLAYER_ONE,
    form: str = "kappa5",
    params: Mapping[str, float] = EQ15_PARAMS,
    noise: float = 0.2,
) -> dict[str, Path]:
    """Write ``experiment1.jsonl`` (per-participant answers), ``experiment2.jsonl`` and
    ``strokes.jsonl`` into ``directory``; returns their paths by name."""
    rng = np.random.default_rng(seed)
    d = Path(directory)
    exp1, answers = synthetic_experiment1(rng, form=form, params=params, noise=noise)
    exp2 = synthetic_experiment2(rng, form=form, params=params, noise=noise)
    log = synthetic_strokes(rng, n_strokes, fp=fp, form=form, params=params)
    return {
        "experiment1": write_experiment1(d / EXPERIMENT1_FILE, exp1, answers),
        "experiment2": write_experiment2(d / EXPERIMENT2_FILE, exp2),
        "strokes": write_strokes(d / "strokes.jsonl", log),
    }


def game_strokes(record: GameRecord, player: str, params: Params = DEFAULT_PARAMS,
                 last: int | None = None) -> list[StrokeRecord]:
    """The pot decisions of a played game as stroke records (both seats as ``player``):
    d1, d2, θc of the chosen direct shot, ``pocketed`` when the chosen ball left the table
    on a stroke without foul, the decision (table after any ball-in-hand placement, the
    shooter's group, ball, pocket), the planned stroke, the cue ball and the stroke's
    features.  Only strokes numbered below ``last``."""
    table = record.final.table
    out = []
    for i, rec in enumerate(record.strokes):
        if rec.ball is None or rec.pocket is None or rec.executed is None or (last is not None and rec.number >= last):
            continue
        balls = dict(rec.state_before)
        if rec.placement is not None:
            balls[0] = rec.placement
        state = TableState.from_positions(balls)
        stroke = rec.planned if rec.planned is not None else rec.executed
        features = played_shot_features(table, state, rec.ball, rec.pocket, stroke[0], stroke[1], params)
        if features is None:
            continue
        nxt = record.strokes[i + 1] if i + 1 < len(record.strokes) else None
        stays = rec.ball in nxt.state_before if nxt is not None else record.final.balls.has(rec.ball)
        group = Group(rec.groups_before[rec.player])
        out.append(StrokeRecord(
            player=player, pocketed=bool(rec.verdict.foul == Foul.NONE and not stays),
            id=f"g{record.seed}-s{rec.number}", game=str(record.seed),
            decision=Decision(table.name, balls, group.name.lower(), rec.ball, rec.pocket),
            **record_fields(features, stroke),
        ))
    return out


@dataclass
class LapsingHuman:
    """A ``ModelHuman`` that, with probability ``lapse`` per pot decision, plays a pot
    drawn uniformly from the ones it weighs instead of its Q̃h choice: real players do
    not follow any model every time.  Seeded by the decision seed."""

    human: ModelHuman
    lapse: float = 0.0
    name: str = "lapsing-human"
    reach: None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.lapse <= 1.0:
            raise ValueError(f"lapse must lie in [0, 1], got {self.lapse!r}")

    @property
    def skill(self):
        return self.human.skill

    def act(self, game: GameState, seed: int) -> Action:
        action = self.human.act(game, seed)
        rng = np.random.default_rng(seed)
        if action.ball is None or rng.random() >= self.lapse:
            return action
        placed = place_cue_ball(game, action.placement, self.human.params) if action.placement else game
        pots, _ = self.human.chooser.options(placed)
        k = int(rng.integers(len(pots)))
        return Action(Stroke(*(float(v) for v in pots.strokes[k])), action.placement, int(pots.ball[k]),
                      int(pots.pocket[k]))


def synthetic_games(
    model: HumanModel,
    n_games: int,
    seed: int,
    backend,
    *,
    player: str = "H",
    lapse: float = 0.0,
    stroke_cap: int = 12,
    table: Table | None = None,
    params: Params = DEFAULT_PARAMS,
) -> StrokeLog:
    """``n_games`` games between two ``LapsingHuman``s with ``model`` and ``lapse`` (game
    k: rack seed ``seed + k``, breaker k mod 2), cut to draws at ``stroke_cap`` strokes to
    keep them cheap; the decisions of strokes before the last one (whose choice the cap
    distorts: a human at the cap sees no next turn) are logged as ``player``'s strokes."""
    if n_games < 1:
        raise ValueError(f"n_games must be ≥ 1, got {n_games}")
    rules = RulesConfig(stroke_cap=stroke_cap)
    humans = tuple(LapsingHuman(ModelHuman(model, backend, params), lapse, name=f"{player}-{side}") for side in "ab")
    strokes: list[StrokeRecord] = []
    for k in range(n_games):
        record = play_game(humans, seed + k, table=table, breaker=k % 2, rules=rules, params=params)
        strokes += game_strokes(record, player, params, last=stroke_cap - 1)
    return StrokeLog(tuple(strokes), "<synthetic games>")


def synthetic_feature_strokes(rng: np.random.Generator, n: int, truth: HumanModel, *, player: str = "P1",
                              table: Table | None = None, params: Params = DEFAULT_PARAMS) -> StrokeLog:
    """``n`` recorded strokes of a player whose true Ph is ``truth``'s, weaknesses included
    (a persona's: ``planner.human.personas.persona_model``): cue and object balls uniform
    on the table, the stroke angle uniform, impulse in [0.2, 0.8] N·s, any pocket, and
    d1, d2, θc drawn as ``random_scenarios``; pocketed ~ Bernoulli(Ph).  Records carry
    the stroke, the cue ball and the features (the feature fit's data, without games)."""
    table = table or Table.preset("8ft")
    margin = params.radius
    shots = random_scenarios(rng, n)
    cue, obj = (np.column_stack([rng.uniform(margin, table.length - margin, n),
                                 rng.uniform(margin, table.width - margin, n)]) for _ in range(2))
    angle, impulse = rng.uniform(-math.pi, math.pi, n), rng.uniform(0.2, 0.8, n)
    f = stroke_features(table, cue, angle, impulse, obj, rng.integers(0, 6, n), *shots.T, params)
    hit = rng.random(n) < truth.weighed(truth.pocket_probability(*shots.T), f)
    return StrokeLog(tuple(
        StrokeRecord(player, pocketed=bool(hit[i]), id=f"{player}-{i + 1:05d}",
                     **record_fields(f.take([i]), (angle[i], impulse[i], 0.0, 0.0)))
        for i in range(n)), "<synthetic>")

"""The paper's evaluation in simulation (SPEC §10; paper §VI, Figs. 6, 7, 8, 10), and two
studies beyond it.

Game studies put the robot planner (player 0) against an opponent for N games per arm.
Game i of every arm is played on the rack of seed ``seed + i // 2`` with player ``i % 2``
breaking (half the games with each starting player, as the paper's "1200 games evaluated
twice"), and the game's execution noise and decision seeds are keyed by that seed: the arms
are paired, game i of arm A and of arm B differ only by the arm.

- ``fig7``: the human decision model in the planner (opponent mode ``minimax``: human
  leaves and nodes judged by Ph = fp(κh)) against none (``rational``: Ps (11) with the
  human's σθ), for each of the kinematic runs without repositioning / with repositioning /
  without constraints; robot depth ``depth`` (default 1).
- ``fig8``: planning depths 0 … ``max_depth`` for the runs ``deceived`` (the planner ignores
  the robot's reach, execution enforces it) and ``without-repositioning`` (the planner
  knows it); human model on.
- ``fig10``: share of successful robot strokes (a pot without a foul) at depth 0 and depth
  ``max_depth``, human model on, run ``with-repositioning`` (the paper's robot).
- ``greedy``: the planner head to head with the ``Greedy`` baseline (same skill, no
  reach limits), and both against the model human.
- ``modes``: the ``minimax`` against the ``predictive`` opponent mode at depth
  ``max_depth`` (below depth 2 no human node is expanded and the two are the same plan).
- ``fig6``: N random table states (a rack broken and 0–3 random legal strokes); the
  robot's decision at depths 0, 1, … ``max_depth``; once ignoring (``without-constraints``,
  ``rational``) and once including (``without-repositioning``, ``minimax``) the robot's
  reach and the human model.  Agreement is counted on the chosen shot (kind, target ball,
  pocket, ball-in-hand spot; the intensity is ignored as at depth 0 it is arbitrary) and
  on the exact stroke.

``PlanCost`` scales the tree (samples, candidates, intensities, …) for every arm alike;
the defaults are ``PlanConfig``'s (about 300 simulations per node).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from itertools import combinations
from pathlib import Path

import numpy as np

from physics import Table
from planner.agents import Greedy, ModelHuman, RandomLegal, RobotPlanner
from planner.experiments.runner import Task, code_stamp, run_tasks
from planner.experiments.stats import (
    binomial_half,
    indicators,
    paired_test,
    proportion,
    significance,
    ttest,
)
from planner.game.rules import Foul
from planner.game.runner import decision_seed, execute, play_game
from planner.game.skill import ROBOT_DEFAULT
from planner.game.state import GameState, new_game
from planner.human.model import HumanModel
from planner.robot.reach import KinematicMode
from planner.search import PlanConfig, PlanResult, plan

# The paper's Fig. 10 (robot hardware): successful strokes at depth 0 and depth 2.
PAPER_FIG10 = {"depth 0": (25, 89), "depth 2": (34, 67)}
RANDOM_STROKES_MAX = 3  # fig6: random legal strokes after the break
STATE_ATTEMPTS = 50  # fig6: re-racks tried when the random strokes end the game
STATE_SEED_OFFSET = 1_000_003  # fig6: rack seed of attempt a is seed + a · this


@dataclass(frozen=True)
class PlanCost:
    """The size of the robot's tree, the same in every arm (PlanConfig's defaults)."""

    samples: int = PlanConfig.samples
    candidates: int = PlanConfig.candidates
    intensities: tuple[float, ...] = PlanConfig.intensities
    safeties: int = PlanConfig.safeties
    placements: int = PlanConfig.placements
    node_budget: int = PlanConfig.node_budget  # samples raised at nodes with few actions

    def config(self, **kwargs) -> PlanConfig:
        """A PlanConfig of this size (validated there); kwargs set the rest."""
        return PlanConfig(samples=self.samples, candidates=self.candidates, intensities=tuple(self.intensities),
                          safeties=self.safeties, placements=self.placements, node_budget=self.node_budget,
                          **kwargs)

    def to_dict(self) -> dict:
        return {"samples": self.samples, "candidates": self.candidates, "intensities": list(self.intensities),
                "safeties": self.safeties, "placements": self.placements, "node_budget": self.node_budget}


@dataclass(frozen=True)
class StudyOptions:
    """games: games per arm (fig6: table states), None = the study's default; deep_games:
    games of the arms planning at depth ≥ 2 (None = games); depth: the robot's depth in
    fig7 and greedy; max_depth: the deepest search of fig6, fig8, fig10 and modes; seed:
    the first rack seed; table: the table preset; planner_human: the planner's model of
    the human in every arm that plays the model human (None: the default ``HumanModel``,
    e.g. a fitted one from ``human_fit.load_model``; the simulated opponent is unchanged).
    Its γh discounts the human's turns in every mode, so the ``rational`` ("no human
    model") arms take a fitted γh too; its fp and κh reach only ``minimax``/``predictive``;
    arms: run only these arms of a game study (None: all)."""

    games: int | None = None
    deep_games: int | None = None
    depth: int = 1
    max_depth: int = 2
    seed: int = 1
    table: str = "8ft"
    cost: PlanCost = field(default_factory=PlanCost)
    planner_human: HumanModel | None = None
    arms: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for name, low in (("games", 1), ("deep_games", 1)):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, int) and value >= low):
                raise ValueError(f"StudyOptions.{name} must be an integer ≥ {low}, got {value!r}")
        for name in ("depth", "max_depth"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 0 <= value <= 3):
                raise ValueError(f"StudyOptions.{name} must be an integer in 0..3, got {value!r}")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"StudyOptions.seed must be an integer ≥ 0, got {self.seed!r}")
        Table.preset(self.table)
        if self.planner_human is not None and not isinstance(self.planner_human, HumanModel):
            raise ValueError(f"StudyOptions.planner_human must be a HumanModel, got {self.planner_human!r}")
        if self.arms is not None and not (isinstance(self.arms, tuple) and self.arms
                                          and all(isinstance(a, str) and a for a in self.arms)):
            raise ValueError(f"StudyOptions.arms must be a non-empty tuple of arm names, got {self.arms!r}")

    def config(self, **kwargs) -> PlanConfig:
        """An arm's PlanConfig: the tree size of ``cost``, the planner's human model
        ``planner_human`` unless the arm sets ``human`` itself, and kwargs."""
        if self.planner_human is not None:
            kwargs.setdefault("human", self.planner_human)
        return self.cost.config(**kwargs)

    def to_dict(self) -> dict:
        out = {"games": self.games, "deep_games": self.deep_games, "depth": self.depth,
               "max_depth": self.max_depth, "seed": self.seed, "table": self.table, "cost": self.cost.to_dict()}
        if self.planner_human is not None:
            out["planner_human"] = self.planner_human.to_dict()
        if self.arms is not None:
            out["arms"] = list(self.arms)
        return out


# ---------------------------------------------------------------------------------------------
# Games


@dataclass(frozen=True)
class Arm:
    """One condition of a game study.  robot: the planner's config for player 0 (None:
    the ``Greedy`` baseline plays player 0); opponent: "model-human" or "greedy";
    symmetric: the players are equally skilled, so the win rate is tested against 1/2."""

    name: str
    label: str
    robot: PlanConfig | None
    opponent: str = "model-human"
    symmetric: bool = False

    def __post_init__(self) -> None:
        if self.opponent not in ("model-human", "greedy"):
            raise ValueError(f"Arm.opponent must be 'model-human' or 'greedy', got {self.opponent!r}")

    @property
    def depth(self) -> int:
        return 0 if self.robot is None else self.robot.depth

    def agents(self, backend) -> tuple:
        me = Greedy() if self.robot is None else RobotPlanner(self.robot, backend)
        other = ModelHuman(HumanModel(), backend) if self.opponent == "model-human" else Greedy()
        return me, other


@dataclass(frozen=True)
class GameTask:
    """Game ``seed``/``breaker`` of ``arm`` on the ``table`` preset; the row holds the
    outcome and the robot's (player 0's) stroke counts, the break excluded."""

    arm: Arm
    seed: int
    breaker: int
    table: str

    def run(self, backend) -> dict:
        started = time.perf_counter()
        rec = play_game(self.arm.agents(backend), self.seed, Table.preset(self.table), breaker=self.breaker)
        mine = [s for s in rec.strokes if s.player == 0 and s.number > 0]
        successful, strokes = rec.successful_share(0)
        return {
            "seed": self.seed, "breaker": self.breaker, "winner": rec.winner, "draw": rec.draw,
            "strokes": len(rec.strokes), "robot_strokes": strokes, "robot_successful": successful,
            "robot_fouls": sum(s.verdict.foul != Foul.NONE for s in mine),
            "robot_unreachable": sum(s.verdict.foul == Foul.UNREACHABLE for s in mine),
            "seconds": time.perf_counter() - started,
        }


def game_seed(options: StudyOptions, index: int) -> tuple[int, int]:
    """(rack seed, breaker) of game ``index`` in every arm: pairs of games on one rack."""
    return options.seed + index // 2, index % 2


def _games_of(arm: Arm, options: StudyOptions, default: int) -> int:
    games = options.games if options.games is not None else default
    if arm.depth >= 2 and options.deep_games is not None:
        return options.deep_games
    return games


def game_tasks(arms: list[Arm], options: StudyOptions, default_games: int) -> list[Task]:
    """Every arm's games, interleaved by game index so a partial run stays balanced."""
    counts = {a.name: _games_of(a, options, default_games) for a in arms}
    tasks = []
    for i in range(max(counts.values())):
        seed, breaker = game_seed(options, i)
        for arm in arms:
            if i < counts[arm.name]:
                tasks.append(Task(f"{arm.name}/{i}", arm.name, i, GameTask(arm, seed, breaker, options.table)))
    return tasks


def _wins(rows: list[dict]) -> np.ndarray:
    return np.array([r["winner"] == 0 for r in rows], dtype=np.int64)


def arm_summary(arm: Arm, rows: list[dict]) -> dict:
    """Win and stroke statistics of one arm's finished games (rows sorted by index)."""
    n = len(rows)
    wins = int(_wins(rows).sum())
    draws = sum(bool(r["draw"]) for r in rows)
    strokes = sum(r["robot_strokes"] for r in rows)
    out = {
        "name": arm.name, "label": arm.label, "depth": arm.depth, "games": n,
        "robot_wins": wins, "opponent_wins": n - wins - draws, "draws": draws,
        "win": proportion(wins, n),
        "robot_starts_wins": int(sum(r["winner"] == 0 for r in rows if r["breaker"] == 0)),
        "opponent_starts_wins": int(sum(r["winner"] == 0 for r in rows if r["breaker"] == 1)),
        "robot_strokes": strokes,
        "successful_strokes": proportion(sum(r["robot_successful"] for r in rows), strokes),
        "robot_fouls": sum(r["robot_fouls"] for r in rows),
        "robot_unreachable": sum(r["robot_unreachable"] for r in rows),
        "strokes_per_game": sum(r["strokes"] for r in rows) / n if n else None,
        "config": None if arm.robot is None else _config_dict(arm.robot), "opponent": arm.opponent,
    }
    if arm.symmetric:
        decided = n - draws
        out["p_vs_half"] = binomial_half(wins, decided)
    return out


def _config_dict(cfg: PlanConfig) -> dict:
    return {"depth": cfg.depth, "opponent_mode": cfg.opponent_mode, "kinematic_mode": cfg.kinematic_mode.value,
            "samples": cfg.samples, "candidates": cfg.candidates, "intensities": list(cfg.intensities),
            "safeties": cfg.safeties, "placements": cfg.placements, "node_budget": cfg.node_budget, "w": cfg.w,
            "human": cfg.human.to_dict()}


def compare_arms(a: str, b: str, rows_a: list[dict], rows_b: list[dict], primary: bool) -> dict:
    """Robot wins of arm a against arm b: the paper's two-sample t-test on the per-game win
    indicators, and McNemar's exact test on the games both arms played (same seeds)."""
    t = ttest(_wins(rows_a), _wins(rows_b))
    common = sorted({r["index"] for r in rows_a} & {r["index"] for r in rows_b})
    wa = {r["index"]: r["winner"] == 0 for r in rows_a}
    wb = {r["index"]: r["winner"] == 0 for r in rows_b}
    paired = paired_test([wa[i] for i in common], [wb[i] for i in common])
    return {"a": a, "b": b, "primary": primary, **t, "significance": significance(t["p"]),
            "paired_games": len(common), "paired_a_only": paired["a_only"], "paired_b_only": paired["b_only"],
            "paired_p": paired["p"]}


@dataclass(frozen=True)
class GameStudy:
    name: str
    title: str
    default_games: int
    arms: Callable[[StudyOptions], list[Arm]]
    primary: Callable[[list[Arm]], list[tuple[str, str]]]  # the comparisons the study is about
    paper: str  # the paper's finding
    kind: str = "games"

    def selected(self, options: StudyOptions) -> list[Arm]:
        """The study's arms, or those ``options.arms`` names (in the study's order)."""
        arms = self.arms(options)
        if options.arms is None:
            return arms
        names = [a.name for a in arms]
        unknown = [a for a in options.arms if a not in names]
        if unknown:
            raise ValueError(f"arms: {self.name} has no arm {', '.join(map(repr, unknown))}; its arms: {', '.join(names)}")
        return [a for a in arms if a.name in options.arms]

    def tasks(self, options: StudyOptions) -> list[Task]:
        return game_tasks(self.selected(options), options, self.default_games)

    def summarise(self, rows: dict[str, dict], options: StudyOptions) -> dict:
        arms = self.selected(options)
        by_arm = {a.name: sorted((r for r in rows.values() if r["group"] == a.name), key=lambda r: r["index"])
                  for a in arms}
        primary = set(self.primary(self.arms(options)))  # stated on all arms, used where both ran
        comparisons = []
        for a, b in combinations([a.name for a in arms], 2):
            if (b, a) in primary:  # the pair as the study states it
                a, b = b, a
            comparisons.append(compare_arms(a, b, by_arm[a], by_arm[b], (a, b) in primary))
        comparisons.sort(key=lambda c: not c["primary"])
        out = {"study": self.name, "title": self.title, "paper": self.paper, "options": options.to_dict(),
               "arms": [arm_summary(a, by_arm[a.name]) for a in arms], "comparisons": comparisons}
        if self.name == "fig10":
            out["strokes"] = _stroke_tests(out["arms"]) if len(arms) == 2 else None  # depth 0 vs max_depth
        return out


def _stroke_tests(arms: list[dict]) -> dict:
    """Fig. 10: t-test of the successful-stroke indicators, ours and the paper's counts."""
    ours = [indicators(a["successful_strokes"]["k"], a["successful_strokes"]["n"]) for a in arms]
    (k0, n0), (k2, n2) = PAPER_FIG10["depth 0"], PAPER_FIG10["depth 2"]
    return {
        "ours": {"a": arms[-1]["name"], "b": arms[0]["name"], **ttest(ours[-1], ours[0])},
        "paper": {"depth 0": proportion(k0, n0), "depth 2": proportion(k2, n2),
                  **ttest(indicators(k2, n2), indicators(k0, n0))},
    }


def _fig7_arms(o: StudyOptions) -> list[Arm]:
    arms = []
    for kin in ("without-repositioning", "with-repositioning", "without-constraints"):
        for mode, what in (("minimax", "human model"), ("rational", "no human model")):
            arms.append(Arm(f"{kin}/{mode}", f"{kin.replace('-', ' ')}, {what}",
                            o.config(depth=o.depth, opponent_mode=mode, kinematic_mode=kin)))
    return arms


def _pairs_by_kin(arms: list[Arm]) -> list[tuple[str, str]]:
    """(human model, no human model) of each kinematic run."""
    return [(arms[i].name, arms[i + 1].name) for i in range(0, len(arms), 2)]


def _fig8_arms(o: StudyOptions) -> list[Arm]:
    arms = []
    for depth in range(o.max_depth + 1):
        for kin, label in (("deceived", "deceived repositioning"), ("without-repositioning", "without repositioning")):
            arms.append(Arm(f"{kin}/d{depth}", f"{label}, depth {depth}",
                            o.config(depth=depth, opponent_mode="minimax", kinematic_mode=kin)))
    return arms


def _fig8_primary(arms: list[Arm]) -> list[tuple[str, str]]:
    """Reach known vs deceived at each depth, and each run's depth d + 1 against d."""
    names = [a.name for a in arms]
    pairs = [(names[i + 1], names[i]) for i in range(0, len(names), 2)]
    for kin in ("deceived", "without-repositioning"):
        mine = [n for n in names if n.startswith(kin + "/")]
        pairs += [(mine[j + 1], mine[j]) for j in range(len(mine) - 1)]
    return pairs


def _deep_first(arms: list[Arm]) -> list[tuple[str, str]]:
    return [(arms[-1].name, arms[0].name)]


def _fig10_arms(o: StudyOptions) -> list[Arm]:
    return [Arm(f"d{d}", f"depth {d}, human model",
                o.config(depth=d, opponent_mode="minimax", kinematic_mode="with-repositioning"))
            for d in sorted({0, o.max_depth})]


def _greedy_arms(o: StudyOptions) -> list[Arm]:
    """The planner knows the greedy opponent's noise (its own) and discounts nothing."""
    against_greedy = o.config(depth=o.depth, opponent_mode="rational", kinematic_mode="without-constraints",
                                   human=HumanModel(gamma=1.0, skill=ROBOT_DEFAULT))
    against_human = o.config(depth=o.depth, opponent_mode="minimax", kinematic_mode="without-constraints")
    return [
        Arm("planner-vs-greedy", f"planner (depth {o.depth}) vs greedy", against_greedy, "greedy", symmetric=True),
        Arm("planner-vs-human", f"planner (depth {o.depth}) vs model human", against_human),
        Arm("greedy-vs-human", "greedy vs model human", None),
    ]


def _modes_arms(o: StudyOptions) -> list[Arm]:
    d = o.max_depth
    return [Arm(f"{mode}/d{d}", f"{mode}, depth {d}",
                o.config(depth=d, opponent_mode=mode, kinematic_mode="without-repositioning"))
            for mode in ("minimax", "predictive")]


def _first_pair(arms: list[Arm]) -> list[tuple[str, str]]:
    return [(arms[0].name, arms[1].name)]


# ---------------------------------------------------------------------------------------------
# Fig. 6: decisions at several depths on random table states


def random_state(table: Table, seed: int, max_strokes: int = RANDOM_STROKES_MAX) -> GameState:
    """A table state from play: the rack of ``seed`` broken, then 0 … ``max_strokes``
    random legal strokes (``RandomLegal``, its noise keyed by the seed).  If the game ends
    on the way, the next rack (seed + a · STATE_SEED_OFFSET) is tried."""
    for attempt in range(STATE_ATTEMPTS):
        rack_seed = seed + attempt * STATE_SEED_OFFSET
        rng = np.random.default_rng([seed, attempt])
        game = new_game(table, rack_seed, breaker=int(rng.integers(2)))
        agent = RandomLegal()
        for number in range(1 + int(rng.integers(max_strokes + 1))):
            action = agent.act(game, decision_seed(rack_seed, number))
            game, _, _ = execute(game, action, agent, rack_seed, number)
            if game.over:
                break
        if not game.over:
            return game
    raise ValueError(f"random_state: every game from seed {seed} ended within the random strokes")


def decision(result: PlanResult) -> dict:
    """The robot's decision as compared across depths."""
    b = result.best
    return {"kind": b.kind, "ball": b.ball, "pocket": b.pocket,
            "placement": None if b.placement is None else list(b.placement),
            "angle": b.stroke.angle, "impulse": b.stroke.impulse, "q": b.q, "ps": b.ps,
            "simulations": result.stats.simulations}


def shot_key(d: dict) -> tuple:
    """The chosen shot: kind, target ball, pocket and ball-in-hand spot."""
    return (d["kind"], d["ball"], d["pocket"], None if d["placement"] is None else tuple(d["placement"]))


def stroke_key(d: dict) -> tuple:
    """The exact chosen stroke (shot and intensity)."""
    return (*shot_key(d), d["angle"], d["impulse"])


@dataclass(frozen=True)
class StateTask:
    """Plan the random state of ``seed`` at every config of ``configs`` (one per depth)."""

    seed: int
    table: str
    configs: tuple[PlanConfig, ...]

    def run(self, backend) -> dict:
        game = random_state(Table.preset(self.table), self.seed)
        out = []
        for cfg in self.configs:
            started = time.perf_counter()
            d = decision(plan(game, replace(cfg, seed=self.seed), backend))
            d["depth"], d["seconds"] = cfg.depth, time.perf_counter() - started
            out.append(d)
        return {"seed": self.seed, "ball_in_hand": game.ball_in_hand, "open_table": game.groups[0] == 0,
                "balls": int(np.sum(~np.isnan(game.balls.positions[:, 0]))), "decisions": out}


FIG6_SCENARIOS = {
    "ignoring": ("without-constraints", "rational", "ignoring reach and human model"),
    "including": ("without-repositioning", "minimax", "including reach and human model"),
}


def agreement(keys: list[list[tuple]]) -> dict:
    """Agreement of the decisions of three depths over states.

    ``keys[s]`` holds the three depths' decision keys of state s.  ``venn``: each distinct
    decision of a state counts once in the region of the depths that chose it ("110" =
    depths 0 and 1, not 2; matplotlib-venn's region codes); ``patterns``: states by which
    depths agree; ``pairs``: states where depths i and j agree."""
    venn = {code: 0 for code in ("100", "010", "110", "001", "101", "011", "111")}
    patterns = {"all": 0, "01": 0, "02": 0, "12": 0, "none": 0}
    pairs = {"01": 0, "02": 0, "12": 0}
    for k in keys:
        if len(k) != 3:
            raise ValueError(f"agreement: need three decisions per state, got {len(k)}")
        for key in set(k):
            venn["".join("1" if k[d] == key else "0" for d in range(3))] += 1
        same = {f"{i}{j}": k[i] == k[j] for i, j in ((0, 1), (0, 2), (1, 2))}
        for p, v in same.items():
            pairs[p] += v
        if all(same.values()):
            patterns["all"] += 1
        elif any(same.values()):
            patterns[next(p for p, v in same.items() if v)] += 1
        else:
            patterns["none"] += 1
    return {"venn": venn, "patterns": patterns, "pairs": pairs}


@dataclass(frozen=True)
class StateStudy:
    name: str = "fig6"
    title: str = "Fig. 6: agreement of the robot's decision across planning depths"
    default_games: int = 200
    paper: str = ("200 random states: most decisions agree across depths 0–2 (105 states ignoring, 77 "
                  "including reach and human model); depth changes the decision in about 20 % of the states.")
    kind: str = "states"

    def _configs(self, options: StudyOptions, scenario: str) -> tuple[PlanConfig, ...]:
        kin, mode, _ = FIG6_SCENARIOS[scenario]
        return tuple(options.config(depth=d, opponent_mode=mode, kinematic_mode=KinematicMode(kin))
                     for d in range(options.max_depth + 1))

    def tasks(self, options: StudyOptions) -> list[Task]:
        if options.arms is not None:
            raise ValueError("arms: fig6 has scenarios, not arms; run it whole")
        n = options.games if options.games is not None else self.default_games
        tasks = []
        for i in range(n):
            for scenario in FIG6_SCENARIOS:
                tasks.append(Task(f"{scenario}/{i}", scenario, i,
                                  StateTask(options.seed + i, options.table, self._configs(options, scenario))))
        return tasks

    def summarise(self, rows: dict[str, dict], options: StudyOptions) -> dict:
        scenarios = {}
        for scenario, (kin, mode, label) in FIG6_SCENARIOS.items():
            mine = sorted((r for r in rows.values() if r["group"] == scenario), key=lambda r: r["index"])
            entry = {"label": label, "kinematic_mode": kin, "opponent_mode": mode, "states": len(mine),
                     "depths": list(range(options.max_depth + 1)),
                     "ball_in_hand": sum(r["ball_in_hand"] for r in mine),
                     "fouls": sum(r["decisions"][0]["kind"] == "foul" for r in mine)}
            if options.max_depth == 2:
                entry["shot"] = agreement([[shot_key(d) for d in r["decisions"]] for r in mine])
                entry["stroke"] = agreement([[stroke_key(d) for d in r["decisions"]] for r in mine])
            else:
                entry["shot_pairs"] = {f"{i}{j}": sum(shot_key(r["decisions"][i]) == shot_key(r["decisions"][j])
                                                      for r in mine)
                                       for i, j in combinations(range(options.max_depth + 1), 2)}
            scenarios[scenario] = entry
        return {"study": self.name, "title": self.title, "paper": self.paper, "options": options.to_dict(),
                "scenarios": scenarios}


GAME_STUDIES = {
    "fig7": GameStudy(
        "fig7", "Fig. 7: robot wins with and without the human decision model", 400, _fig7_arms, _pairs_by_kin,
        "2400 games per arm: the human model improves the robot's win rate significantly in all three runs."),
    "fig8": GameStudy(
        "fig8", "Fig. 8: robot wins by planning depth, reach known or ignored by the planner", 400, _fig8_arms,
        _fig8_primary,
        "Depth 1 beats depth 0 significantly; planning with the reach ('without repositioning') wins about "
        "20–25 % more than 'deceived repositioning'."),
    "fig10": GameStudy(
        "fig10", "Fig. 10: share of successful robot strokes, depth 0 vs deep, human model", 40, _fig10_arms,
        _deep_first,
        "Robot hardware: 25 of 89 strokes successful at depth 0, 34 of 67 at depth 2 with the human model "
        "(significant, two-sample t-test)."),
    "greedy": GameStudy(
        "greedy", "Beyond the paper: the planner against the greedy baseline", 400, _greedy_arms,
        lambda arms: [(arms[1].name, arms[2].name)],
        "Not in the paper."),
    "modes": GameStudy(
        "modes", "Beyond the paper: minimax vs predictive opponent mode", 100, _modes_arms, _first_pair,
        "Not in the paper (SPEC §8 Decision: the predictive mode)."),
}

STUDIES: dict[str, GameStudy | StateStudy] = {"fig6": StateStudy(), **GAME_STUDIES}


def study(name: str) -> GameStudy | StateStudy:
    if name not in STUDIES:
        raise ValueError(f"study must be one of {sorted(STUDIES)}, got {name!r}")
    return STUDIES[name]


CHECKPOINT = "checkpoint.jsonl"


def run_study(
    name: str,
    options: StudyOptions,
    out_dir: str | Path,
    backend_factory: Callable,
    jobs: int = 1,
    resume: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
    backend=None,
    plot: bool = True,
) -> dict:
    """Run (or continue, ``resume``) study ``name``; write ``<out_dir>/<name>/``
    checkpoint.jsonl, summary.json and <name>.png; return the summary.

    The summary's "complete" says whether every task finished (False after
    ``stop_after``); "run" holds this invocation's wall time and task count, apart from
    the results, which depend only on the options.
    """
    spec = study(name)
    if name == "fig10" and options.max_depth < 1:
        raise ValueError("fig10 compares depth 0 with --max-depth, which must be ≥ 1")
    folder = Path(out_dir) / name
    checkpoint = folder / CHECKPOINT
    if checkpoint.exists() and not resume:
        raise ValueError(f"{checkpoint} exists: pass --resume to continue that study, or choose another --out")
    tasks = spec.tasks(options)
    code = code_stamp()
    report = run_tasks(tasks, checkpoint, backend_factory, jobs=jobs, label=name, progress=progress, code=code,
                       stop_after=stop_after, backend=backend)
    summary = spec.summarise(report.rows, options)
    summary["code"] = code
    summary["complete"] = report.complete
    summary["tasks"] = {"total": len(tasks), "finished": len(report.rows), "failed": len(report.errors)}
    summary["errors"] = report.errors
    summary["run"] = {"new_tasks": report.new, "wall_seconds": report.seconds, "jobs": jobs, **timing(report.rows)}
    if plot:
        from planner.experiments.plots import plot_summary

        summary["figure"] = plot_summary(summary, folder / f"{name}.png").name
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def timing(rows: dict[str, dict]) -> dict:
    """Seconds the finished tasks took where they ran (all runs of a resumed study): the
    total, per task and per group (arm or scenario), and for fig6 per depth."""
    def seconds(row: dict) -> float:
        return sum(d["seconds"] for d in row["decisions"]) if "decisions" in row else row["seconds"]

    total = sum(seconds(r) for r in rows.values())
    groups: dict[str, list[float]] = {}
    for r in rows.values():
        groups.setdefault(r["group"], []).append(seconds(r))
    out = {"task_seconds_total": total,
           "tasks_per_minute_per_process": 60 * len(rows) / total if total else None,
           "seconds_per_task": {g: float(np.mean(v)) for g, v in groups.items()}}
    deep = [r["decisions"] for r in rows.values() if "decisions" in r]
    if deep:
        out["seconds_per_depth"] = [float(np.mean([d[k]["seconds"] for d in deep])) for k in range(len(deep[0]))]
    return out


__all__ = [
    "GAME_STUDIES",
    "PAPER_FIG10",
    "STUDIES",
    "Arm",
    "GameStudy",
    "GameTask",
    "PlanCost",
    "StateStudy",
    "StateTask",
    "StudyOptions",
    "agreement",
    "arm_summary",
    "compare_arms",
    "decision",
    "game_seed",
    "game_tasks",
    "random_state",
    "run_study",
    "shot_key",
    "stroke_key",
    "study",
]

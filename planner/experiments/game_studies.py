"""The game studies (SPEC §10; paper Figs. 7, 8, 10, and two beyond it): arms of a robot
against an opponent, N paired games per arm, and their summaries and comparisons — see
``planner.experiments.studies`` for what each study asks."""


from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from physics import CUE, Table
from planner.agents import Greedy, ModelHuman, RobotPlanner, persona
from planner.experiments.options import PAPER_FIG10, StudyOptions
from planner.experiments.runner import Task
from planner.experiments.stats import (
    binomial_half,
    indicators,
    paired_test,
    proportion,
    significance,
    ttest,
)
from planner.game.rules import Foul
from planner.game.runner import play_game
from planner.game.skill import ROBOT_DEFAULT
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS, persona_model
from planner.search import PlanConfig

OPPONENTS = ("model-human", *PERSONAS, "greedy")


@dataclass(frozen=True)
class Arm:
    """One condition of a game study.  robot: the planner's config for player 0 (None:
    the ``Greedy`` baseline plays player 0); opponent: "model-human", "human-like" (SPEC
    §10's opponent, ground truth ``truth``, default the paper's player one), another persona
    (``planner.human.personas``: the human-like one with a planted weakness on ``truth``) or "greedy";
    symmetric: the players are equally skilled, so the win rate is tested against 1/2."""

    name: str
    label: str
    robot: PlanConfig | None
    opponent: str = "model-human"
    symmetric: bool = False
    truth: HumanModel | None = None

    def __post_init__(self) -> None:
        if self.opponent not in OPPONENTS:
            raise ValueError(f"Arm.opponent must be one of {OPPONENTS}, got {self.opponent!r}")

    @property
    def depth(self) -> int:
        return 0 if self.robot is None else self.robot.depth

    def agents(self, backend) -> tuple:
        me = Greedy() if self.robot is None else RobotPlanner(self.robot, backend)
        if self.opponent == "greedy":
            return me, Greedy()
        truth = self.truth or HumanModel()
        return me, (ModelHuman(truth, backend) if self.opponent == "model-human" else persona(self.opponent, backend,
                                                                                                truth=truth))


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
        opening = rec.strokes[0].verdict
        before = [b for b in rec.strokes[0].state_before if b != CUE]
        after = (rec.strokes[1].state_before if len(rec.strokes) > 1 else
                 {b: None for b in range(1, 16) if rec.final.balls.has(b)})
        return {
            "break": {"legal": opening.foul == Foul.NONE, "foul": opening.foul.name.lower(),
                      "pocketed": len(before) - len([b for b in after if b != CUE])},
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
        "breaks": _break_summary(rows),
    }
    if arm.symmetric:
        decided = n - draws
        out["p_vs_half"] = binomial_half(wins, decided)
    return out


def _break_summary(rows: list[dict]) -> dict | None:
    """Break outcomes per breaker (robot = player 0, opponent = player 1): legal breaks,
    illegal ones (no pot, too few balls to a cushion) and scratches, of the rows that
    recorded them."""
    rows = [r for r in rows if "break" in r]
    if not rows:
        return None
    out = {}
    for who, breaker in (("robot", 0), ("opponent", 1)):
        mine = [r["break"] for r in rows if r["breaker"] == breaker]
        out[who] = {"breaks": len(mine), "legal": proportion(sum(b["legal"] for b in mine), len(mine)),
                    "illegal": sum(b["foul"] == "no_rail" for b in mine),
                    "scratch": sum(b["foul"] == "scratch" for b in mine),
                    "balls_pocketed": sum(b["pocketed"] for b in mine)}
    return out


def _config_dict(cfg: PlanConfig) -> dict:
    return {"depth": cfg.depth, "opponent_mode": cfg.opponent_mode, "kinematic_mode": cfg.kinematic_mode.value,
            "samples": cfg.samples, "candidates": cfg.candidates, "intensities": list(cfg.intensities),
            "safeties": cfg.safeties, "placements": cfg.placements, "node_budget": cfg.budget, "w": cfg.w,
            "human": cfg.human.to_dict(), "human_sigma_theta_deg": math.degrees(cfg.human.skill.sigma_theta),
            "human_noise": cfg.human_noise.value}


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
        if self.name == "fig7p":
            for c in comparisons:
                c["persona"] = arms[0].opponent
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


def _fig7h_arms(o: StudyOptions) -> list[Arm]:
    """Fig. 7 against the human-like opponent with fair arms (SPEC §10): the human model
    fitted to its strokes (``planner_human``: minimax, human samples matched to its fp),
    none (``rational``: Ps (11) with one σθ fitted to the same strokes, ``rational_sigma``;
    the fitted γh still discounts its turns), and the truth (its own ground truth)."""
    fitted = o.planner_human or HumanModel()
    baseline = replace(fitted, skill=replace(fitted.skill, sigma_theta=o.rational_sigma or fitted.skill.sigma_theta))
    truth = o.opponent_model or HumanModel()
    arms = []
    for kin in ("without-repositioning", "with-repositioning", "without-constraints"):
        for arm, what, cfg in (
            ("model", "fitted human model", o.cost.config(depth=o.depth, opponent_mode="minimax", kinematic_mode=kin,
                                                          human=fitted)),
            ("rational", "no human model (fitted σθ)", o.cost.config(
                depth=o.depth, opponent_mode="rational", kinematic_mode=kin, human=baseline, human_noise="skill")),
            ("truth", "the opponent's own model", o.cost.config(depth=o.depth, opponent_mode="minimax",
                                                                kinematic_mode=kin, human=truth)),
        ):
            arms.append(Arm(f"{kin}/{arm}", f"{kin.replace('-', ' ')}, {what}", cfg, "human-like", truth=truth))
    return arms


def _fig7h_primary(arms: list[Arm]) -> list[tuple[str, str]]:
    """Per kinematic run: fitted model vs none, and the truth vs none."""
    return [pair for i in range(0, len(arms), 3)
            for pair in ((arms[i].name, arms[i + 1].name), (arms[i + 2].name, arms[i + 1].name))]


FIG7P_DEFAULT = "rail-shy"  # the persona whose planted-weakness screen is largest (docs/results/persona-screen.json)


def _fig7p_arms(o: StudyOptions) -> list[Arm]:
    """Fig. 7 per persona (issue 27): the robot with its reach (with repositioning) against
    persona ``o.opponent`` (default rail-shy), believing the feature model fitted to the
    persona's strokes (``planner_human``: fp and the weaknesses the fit selected), the
    geometric model fitted to the same strokes (``geometric_human``: fp alone; default the
    feature model without its weaknesses), or the persona's truth.  Every arm plans in
    ``minimax`` mode: the arms differ only in the belief."""
    name = FIG7P_DEFAULT if o.opponent == "model-human" else o.opponent
    truth = persona_model(name, o.opponent_model)
    feature = o.planner_human or truth
    geometric = o.geometric_human or replace(feature, weaknesses=())
    kin = "with-repositioning"
    return [Arm(f"{name}/{arm}", f"against {name}, {what}",
                o.cost.config(depth=o.depth, opponent_mode="minimax", kinematic_mode=kin, human=human), name,
                truth=o.opponent_model)
            for arm, what, human in (("feature", "feature model fitted", feature),
                                     ("geometric", "geometric model fitted", geometric),
                                     ("truth", "the persona's own model", truth))]


def _fig7p_primary(arms: list[Arm]) -> list[tuple[str, str]]:
    """The feature model against the geometric one, and the truth against the geometric one."""
    return [(arms[0].name, arms[1].name), (arms[2].name, arms[1].name)]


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
    """Minimax against predictive at ``max_depth``, against ``o.opponent`` (the human-like
    one with ``o.opponent_model`` as its truth)."""
    d = o.max_depth
    against = "" if o.opponent == "model-human" else f", against the {o.opponent} opponent"
    return [Arm(f"{mode}/d{d}", f"{mode}, depth {d}{against}",
                o.config(depth=d, opponent_mode=mode, kinematic_mode="without-repositioning"),
                o.opponent, truth=o.opponent_model)
            for mode in ("minimax", "predictive")]


def _first_pair(arms: list[Arm]) -> list[tuple[str, str]]:
    return [(arms[0].name, arms[1].name)]


GAME_STUDIES = {
    "fig7": GameStudy(
        "fig7", "Fig. 7: robot wins with and without the human decision model", 400, _fig7_arms, _pairs_by_kin,
        "2400 games per arm: the human model improves the robot's win rate significantly in all three runs."),
    "fig7h": GameStudy(
        "fig7h", "Fig. 7 against a human-like opponent: fitted human model, none, and the truth", 400,
        _fig7h_arms, _fig7h_primary,
        "2400 games per arm: the human model improves the robot's win rate significantly in all three runs."),
    "fig7p": GameStudy(
        "fig7p", "Fig. 7 per persona: the feature model fitted, the geometric model fitted, and the truth", 400,
        _fig7p_arms, _fig7p_primary,
        "Not in the paper: its Fig. 7 (2400 games per arm) found the human model significant in all three runs."),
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

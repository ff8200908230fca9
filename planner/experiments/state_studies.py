"""The state study (SPEC §10; paper Fig. 6): random table states and the robot's decision at
every depth, once ignoring and once including its reach and the human model, with the
agreement of the decisions across depths."""


from __future__ import annotations

import time
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from physics import Table
from planner.agents import RandomLegal
from planner.experiments.options import (
    RANDOM_STROKES_MAX,
    STATE_ATTEMPTS,
    STATE_SEED_OFFSET,
    StudyOptions,
)
from planner.experiments.runner import Task
from planner.game.runner import decision_seed, execute
from planner.game.state import GameState, new_game
from planner.robot.reach import KinematicMode
from planner.search import PlanConfig, PlanResult, plan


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
            game, _, _, _ = execute(game, action, agent, rack_seed, number)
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

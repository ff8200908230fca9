"""bench/perception.py's end-to-end judging: the Q regret of a chosen pot under the true
plan, the strokes played on the true table, the control's moved balls and the summary."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.perception import _control_game, executed_outcomes, plans_summary, q_regret
from physics import Stroke, Table
from planner.search import PlanConfig, PlanResult, Suggestion, TreeStats
from services.io import game_from_file

TABLE = Table.preset("8ft")
STATS = TreeStats(nodes=1, simulations=0, batches=0, seconds=0.0, depth=1)


def pot(q: float, ball: int, pocket: int, angle: float, impulse: float = 0.3, top: float = 0.0) -> Suggestion:
    return Suggestion(Stroke(angle=angle, impulse=impulse, top=top), q, 0.5, ball, pocket, "pot")


def result(*suggestions: Suggestion, foul: bool = False) -> PlanResult:
    return PlanResult(suggestions, STATS, player=0, foul=foul)


def test_the_q_regret_of_a_chosen_pot_is_the_true_plan_s_q_of_the_same_pot_below_its_best():
    truth = result(pot(0.9, 3, 1, 0.10), pot(0.7, 5, 2, 1.00), pot(0.6, 5, 2, 1.01, impulse=0.39),
                   pot(0.5, 5, 2, 1.00, top=0.35))
    assert q_regret(truth, truth) == 0.0
    assert math.isclose(q_regret(truth, result(pot(0.8, 5, 2, 1.002))), 0.2)  # the nearest impulse, then angle
    assert math.isclose(q_regret(truth, result(pot(0.8, 5, 2, 1.0, impulse=0.4))), 0.3)
    assert math.isclose(q_regret(truth, result(pot(0.8, 5, 2, 1.0, top=0.35))), 0.4)  # spin must match
    assert q_regret(truth, result(pot(0.8, 6, 2, 1.0))) is None  # the true plan has no such pot
    safety = Suggestion(Stroke(angle=0.5, impulse=0.3), 0.4, 0.0, None, None, "safety")
    assert q_regret(truth, result(safety)) is None
    no_stroke = Suggestion(Stroke(angle=0.0, impulse=0.05), -1.0, 0.0, None, None, "foul")
    assert q_regret(result(no_stroke, foul=True), result(no_stroke, foul=True)) == 0.0
    assert q_regret(truth, result(no_stroke, foul=True)) is None


def test_a_stroke_played_on_the_true_table_gives_shares_the_same_each_time():
    game = game_from_file({"table": "8ft", "balls": {"0": [0.6, 0.56], "1": [1.6, 0.56], "9": [1.9, 0.9]}})
    config = PlanConfig(depth=1)
    straight = result(pot(0.5, 1, 4, 0.0, impulse=0.35))
    a = executed_outcomes(game, straight, config, seed=7, n=12)
    assert a == executed_outcomes(game, straight, config, seed=7, n=12)  # common random numbers
    assert all(0.0 <= v <= 1.0 for v in a.values()) and a["pots"] + a["fouls"] <= 1.0
    away = result(pot(0.5, 1, 4, math.pi, impulse=0.35))  # the cue ball away from every ball: no contact, a foul
    assert executed_outcomes(game, away, config, seed=7, n=12)["fouls"] == 1.0
    none = result(Suggestion(Stroke(angle=0.0, impulse=0.05), -1.0, 0.0, None, None, "foul"), foul=True)
    assert executed_outcomes(game, none, config, seed=7, n=4) == {"pots": 0.0, "fouls": 1.0, "wins": 0.0, "losses": 0.0}


def test_the_control_moves_every_ball_by_one_of_the_errors_and_keeps_them_apart():
    true = {"0": [0.6, 0.56], "1": [1.6, 0.56], "2": [1.6 + 0.0572, 0.56], "9": [1.9, 0.9]}  # 1 and 2 frozen
    errors = np.array([0.3, 0.8, 1.5])
    game = _control_game(TABLE, true, errors, np.random.default_rng(4))
    for b, xy in true.items():
        moved = float(np.hypot(*(game.balls.positions[int(b)] - xy))) * 1000
        assert min(abs(moved - errors)) < 1e-9
    d = np.hypot(*(game.balls.positions[1] - game.balls.positions[2]))
    assert d >= 2 * 0.028575


def test_the_summary_pairs_the_detected_plans_with_the_control_s():
    def row(seed, same_d, same_c, pr_d, pr_c, fouls_d=0.0):
        side = {"kind": "pot", "same_shot": True, "q_regret": 0.0, "pots": 0.5, "fouls": 0.0}
        return {"seed": seed, "true": {"kind": "pot", "pots": 0.6, "fouls": 0.1},
                "detected": side | {"same_stroke": same_d, "pot_regret": pr_d, "fouls": fouls_d},
                "control": side | {"same_stroke": same_c, "pot_regret": pr_c, "fouls": 0.1}}

    out = plans_summary([row(0, True, True, 0.0, 0.0), row(1, False, True, 0.2, 0.0, 0.3), row(2, True, False, 0.1, 0.1)])
    assert out["detected"]["same_stroke"] == 2 and out["control"]["same_stroke"] == 2
    assert math.isclose(out["detected"]["more_fouls"]["mean"], (-0.1 + 0.2 - 0.1) / 3, abs_tol=1e-4)
    assert math.isclose(out["detected_minus_control"]["pot_regret"]["mean"], 0.2 / 3, abs_tol=1e-4)
    assert out["detected_minus_control"]["same_stroke"]["mean"] == 0.0

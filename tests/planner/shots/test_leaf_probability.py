"""The leaves weigh the human model's weaknesses (planner.shots.actions.leaf_probability):
the geometric best without any; the best × the stance factor with weaknesses of the cue
ball's position only (the same maximum as shot by shot); shot by shot over the whole grid
with weaknesses of the stroke — never above the geometric best when every factor is < 1."""

from __future__ import annotations

import numpy as np

from physics import Stroke, Table, break_stroke, rack, simulate
from planner.game.skill import HUMAN_DEFAULT
from planner.human.personas import persona_model
from planner.shots.actions import best_probability, leaf_probability
from planner.shots.grid import GridGeometry, shot_grid
from planner.shots.judge import Judge, JudgeKind

TABLE = Table.preset("8ft")
GEOM = GridGeometry.build(TABLE)


def _tables(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(4)
    out = []
    for seed in range(n):
        state = simulate(TABLE, rack(TABLE, 500 + seed), break_stroke(TABLE, rack(TABLE, 500 + seed))).final
        state = simulate(TABLE, state, Stroke(float(rng.uniform(-np.pi, np.pi)), 0.3)).final
        if state.has(0):
            out.append(state.positions)
    pos = np.stack(out)
    return pos, np.full(len(pos), sum(1 << b for b in range(1, 16) if b != 8), np.int64)


def _judge(name: str) -> Judge:
    return Judge(JudgeKind.HUMAN, HUMAN_DEFAULT, persona_model(name))


def test_the_leaves_weigh_each_weakness_where_it_applies():
    pos, masks = _tables(12)
    plain = best_probability(_judge("human-like"), GEOM, pos, masks)
    np.testing.assert_array_equal(leaf_probability(_judge("human-like"), GEOM, TABLE, pos, masks), plain)
    shy = _judge("rail-shy")
    assert not shy.model.per_shot
    grid = shot_grid(GEOM, pos, masks, np.zeros(len(pos), bool))
    by_shot = shy.model.grid_probability(grid, TABLE, pos).max(axis=(1, 2))
    np.testing.assert_allclose(leaf_probability(shy, GEOM, TABLE, pos, masks), by_shot, rtol=0, atol=1e-12)
    for name in ("cut-weak", "short-reach"):
        judge = _judge(name)
        assert judge.model.per_shot
        weighed = leaf_probability(judge, GEOM, TABLE, pos, masks)
        assert np.all(weighed <= plain + 1e-12)
    assert np.any(leaf_probability(_judge("cut-weak"), GEOM, TABLE, pos, masks) < plain - 1e-3)

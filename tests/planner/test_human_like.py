"""The human-like opponent (planner.agents.HumanLike, SPEC §10): it chooses like the model
human, aims its pot at the centre of the shot's simulated AAD, and carries the noise σ*
under which its pot probability there is its ground-truth fp(κh) — checked by executing
the action many times through the physics."""

from __future__ import annotations

import numpy as np
import pytest

from physics import Table, TableState, simulate_batch
from planner.agents import HumanLike, ModelHuman
from planner.game.skill import noisy_strokes
from planner.game.state import GameState, Group
from planner.human.model import HumanModel
from planner.shots.candidates import candidate_shots
from planner.shots.probability import pocket_probability
from planner.shots.simulated_aad import pot_mask, simulated_aad
from workers import LocalBackend

TABLE = Table.preset("8ft")
BALLS = {0: (0.9, 0.55), 3: (1.45, 0.75), 5: (0.5, 0.2), 11: (1.9, 0.3), 12: (1.2, 0.95), 8: (1.7, 0.45)}


def _game() -> GameState:
    return GameState(balls=TableState.from_positions(BALLS), groups=(Group.STRIPES, Group.SOLIDS), to_move=1,
                     ball_in_hand=False, strokes=8, is_break=False, winner=None, draw=False, table=TABLE)


@pytest.mark.parametrize("truth", [HumanModel(), HumanModel(gamma=0.0)])
def test_the_matched_noise_pots_at_the_true_fp(truth):
    backend = LocalBackend()
    g = _game()
    chosen = ModelHuman(truth, backend).act(g, seed=1)
    action = HumanLike(truth, backend).act(g, seed=1)
    assert (action.ball, action.pocket) == (chosen.ball, chosen.pocket)  # the same choice
    cands = candidate_shots(TABLE, g.balls, [action.ball])
    row = int(np.flatnonzero(cands.pocket == action.pocket)[0])
    aad = simulated_aad(TABLE, g.balls, cands, impulse=action.stroke.impulse, rows=[row])
    target = float(truth.pocket_probability(cands.d1[row], cands.d2[row], cands.cut_angle[row]))
    assert action.stroke.angle == pytest.approx(aad.theta_m[row], abs=1e-12)
    sigma = action.skill.sigma_theta
    assert pocket_probability(aad.theta_l[row], aad.theta_u[row], aad.theta_m[row], sigma) == pytest.approx(target)
    assert action.skill.sigma_p == truth.skill.sigma_p  # impulse noise as the skill says
    # executed through the physics, the pot rate is that probability (binomial 4 σ)
    n = 2000
    normals = np.random.default_rng(7).standard_normal((n, 4))
    executed = noisy_strokes(np.repeat(action.stroke.as_array()[None], n, axis=0), action.skill, normals)
    batch = simulate_batch(TABLE, g.balls, executed)
    rate = pot_mask(batch, np.full(n, action.ball), np.full(n, action.pocket), np.full(n, action.ball)).mean()
    assert abs(rate - target) < 4 * np.sqrt(target * (1 - target) / n) + 0.02


def test_break_and_safeties_keep_the_skill():
    backend = LocalBackend()
    from planner.game.state import new_game

    brk = HumanLike(HumanModel(), backend).act(new_game(TABLE, 2), seed=0)
    assert brk.skill is None and brk.ball is None

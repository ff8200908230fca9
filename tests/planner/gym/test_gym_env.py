"""planner.gym: the environment passes Gymnasium's checker, is reproducible from a seed,
observes without NaN, rewards per SPEC §8 and, vectorised, plays the single
environment's games with one simulate_batch call per step."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import planner.gym
import planner.gym.episodes as episodes_module
from physics import CUE, MAX_OFFSET, Stroke, Table, TableState
from planner.agents import Greedy
from planner.game.agent import Action
from planner.game.skill import ROBOT_DEFAULT
from planner.game.state import GameState, Group, new_game
from planner.gym import ENV_ID, EightBallEnv, decode, encode, game_from_observation

TABLE = Table.preset("8ft")


def fixed_actions(n: int, seed: int = 0) -> np.ndarray:
    space = planner.gym.spaces.action_space(ROBOT_DEFAULT)
    space.seed(seed)
    return np.stack([space.sample() for _ in range(n)])


def play(env, actions, seed):
    obs, _ = env.reset(seed=seed, options={"breaker": 0})
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return out, rewards, info


def test_the_checker_passes_with_and_without_rendering():
    check_env(EightBallEnv(opponent="greedy"), skip_render_check=True)
    env = EightBallEnv(opponent="random", render_mode="rgb_array")
    check_env(env)
    env.reset(seed=1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_make_takes_opponent_table_and_reach():
    env = gymnasium.make(ENV_ID, opponent="greedy", table="7ft", reach="without-constraints")
    assert env.unwrapped.table == Table.preset("7ft")
    assert env.unwrapped.episodes.player.reach.value == "without-constraints"
    assert env.observation_space["balls"].high[0, 0] == pytest.approx(Table.preset("7ft").length + 0.1)
    with pytest.raises(ValueError, match="unknown opponent"):
        EightBallEnv(opponent="nobody")


def test_a_seed_gives_the_same_game_and_other_seeds_other_games():
    actions = fixed_actions(12)
    a_obs, a_rew, _ = play(EightBallEnv(opponent="greedy"), actions, seed=7)
    b_obs, b_rew, _ = play(EightBallEnv(opponent="greedy"), actions, seed=7)
    assert a_rew == b_rew
    for x, y in zip(a_obs, b_obs, strict=True):
        np.testing.assert_array_equal(x["balls"], y["balls"])
    c_obs, _, _ = play(EightBallEnv(opponent="greedy"), actions, seed=8)
    assert not np.array_equal(a_obs[0]["balls"], c_obs[0]["balls"])


def test_observations_are_nan_free_with_a_presence_mask():
    env = EightBallEnv(opponent="greedy")
    obs, _ = env.reset(seed=3)
    for a in fixed_actions(20, seed=3):
        game = env.game
        assert env.observation_space.contains(obs)
        assert np.isfinite(obs["balls"]).all()
        present = ~np.isnan(game.balls.positions[:, 0])
        np.testing.assert_array_equal(obs["present"].astype(bool), present)
        np.testing.assert_array_equal(obs["balls"][present], game.balls.positions[present])
        assert (obs["balls"][~present] == 0).all()
        assert tuple(obs["groups"]) == (int(game.groups[0]), int(game.groups[1]))
        assert obs["ball_in_hand"] == int(game.ball_in_hand)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            assert obs["to_move"] == 1
            break
        assert obs["to_move"] == 0 and env.game.to_move == 0


def test_the_observation_rebuilds_the_game_the_agent_faces():
    env = EightBallEnv(opponent="greedy")
    obs, _ = env.reset(seed=4)
    rebuilt = game_from_observation(obs, env.table)
    assert rebuilt.balls == env.game.balls and rebuilt.groups == env.game.groups
    assert rebuilt.ball_in_hand == env.game.ball_in_hand and rebuilt.is_break == env.game.is_break


def test_decode_clips_offsets_and_places_the_cue_ball_legally():
    balls = TableState.from_positions({1: (1.0, 0.5), 8: (1.5, 0.5)})
    game = GameState(balls=balls, groups=(Group.OPEN, Group.OPEN), to_move=0, ball_in_hand=True, strokes=3,
                     is_break=False, winner=None, draw=False, table=TABLE)
    spot = (1.0 / TABLE.length, 0.5 / TABLE.width)  # on ball 1
    act = decode(np.array([0.3, 9.0, 0.7, 0.7, *spot]), game, ROBOT_DEFAULT)
    assert act.stroke.impulse == ROBOT_DEFAULT.p_max
    assert math.hypot(act.stroke.side, act.stroke.top) <= MAX_OFFSET
    assert act.stroke.side == pytest.approx(act.stroke.top)
    assert math.dist(act.placement, (1.0, 0.5)) >= 2 * 0.028575 - 1e-9
    free = decode(np.array([0.3, 0.2, 0.0, 0.0, 0.25, 0.5]), game, ROBOT_DEFAULT)
    assert free.placement == pytest.approx((0.25 * TABLE.length, 0.5 * TABLE.width))
    back = encode(Action(Stroke(0.3, 0.2), free.placement), TABLE)
    np.testing.assert_allclose(back, [0.3, 0.2, 0.0, 0.0, 0.25, 0.5], rtol=1e-6)
    no_hand = decode(np.array([0.3, 0.2, 0.0, 0.0, 0.25, 0.5]), game.replace(ball_in_hand=False,
                     balls=balls.with_ball(CUE, (0.4, 0.4))), ROBOT_DEFAULT)
    assert no_hand.placement is None


def test_the_win_weight_w_is_the_only_difference_a_win_makes():
    """Same seed and actions with w = 4 and w = 0: the returns differ by ±4 exactly when
    the game is won or lost, and win-only rewards sum to the outcome."""
    actions = fixed_actions(200, seed=1)
    kw = {"opponent": "greedy", "reach": "without-constraints"}
    _, r4, info = play(EightBallEnv(**kw, w=4.0), actions, seed=2)
    _, r0, _ = play(EightBallEnv(**kw, w=0.0), actions, seed=2)
    _, rw, _ = play(EightBallEnv(**kw, reward="win"), actions, seed=2)
    assert info["winner"] in (0, 1)
    outcome = 1 if info["winner"] == 0 else -1
    assert sum(r4) - sum(r0) == pytest.approx(4.0 * outcome)
    assert rw[:-1] == [0.0] * (len(rw) - 1) and rw[-1] == outcome
    assert all(float(r).is_integer() for r in r0)


def test_any_agent_is_an_opponent():
    env = EightBallEnv(opponent=Greedy(name="mine"))
    _obs, info = env.reset(seed=5, options={"breaker": 1})
    assert info["breaker"] == 1 and info["opponent_strokes"] >= 1
    assert env.episodes.opponent.name == "mine"


def test_the_vector_env_plays_the_single_envs_games_in_one_batch(monkeypatch):
    k, seed = 3, 20
    calls = []
    real = episodes_module.simulate_batch

    def counted(table, starts, strokes, *args, **kwargs):
        calls.append(len(strokes))
        return real(table, starts, strokes, *args, **kwargs)

    monkeypatch.setattr(episodes_module, "simulate_batch", counted)
    kw = {"opponent": "greedy", "reach": "without-constraints"}  # every stroke reaches the table
    envs = gymnasium.make_vec(ENV_ID, num_envs=k, **kw)
    singles = [EightBallEnv(**kw) for _ in range(k)]
    obs, _ = envs.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    for i in range(k):
        np.testing.assert_array_equal(obs["balls"][i], single_obs[i]["balls"])
    actions = fixed_actions(6 * k, seed=9).reshape(6, k, -1)
    for step in range(6):
        calls.clear()
        obs, rew, term, trunc, _ = envs.step(actions[step])
        assert calls[0] == k  # the agents' strokes: one call
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(actions[step][i])
            np.testing.assert_array_equal(obs["balls"][i], o["balls"])
            assert rew[i] == r and term[i] == te and trunc[i] == tr
        if (term | trunc).any():
            break
    envs.close()


def test_the_human_like_opponent_plays_reproducibly_by_name():
    """The studies' opponent by name; its per-shot noise is the one executed (same seed,
    same game — the matched σ* travels with its action)."""
    actions = fixed_actions(6)
    a_obs, a_rew, _ = play(EightBallEnv(opponent="human-like"), actions, seed=3)
    b_obs, b_rew, _ = play(EightBallEnv(opponent="human-like"), actions, seed=3)
    assert a_rew == b_rew and len(a_obs) == len(b_obs)
    for x, y in zip(a_obs, b_obs, strict=True):
        np.testing.assert_array_equal(x["balls"], y["balls"])


def test_the_opponent_s_opening_strokes_are_paid_at_the_first_step():
    """The opponent breaks and pots before the agent's first stroke: reset reports that
    reward and the first step pays it, once (the same game without it differs by exactly
    that at the first step and not after)."""
    kw = {"opponent": "model-human", "reach": "without-constraints", "w": 0.0}  # a human's full break
    actions = fixed_actions(3, seed=4)
    for seed in range(40):
        paid = EightBallEnv(**kw)
        _, info = paid.reset(seed=seed, options={"breaker": 1})
        if info["opening_reward"] != 0:
            break
    else:
        pytest.fail("no rack in 40 where the opponent pots before the agent moves")
    unpaid = EightBallEnv(**kw)
    unpaid.reset(seed=seed, options={"breaker": 1})
    unpaid.episodes.episodes[0].opening = 0.0
    for k, a in enumerate(actions):
        _, r_paid, te, tr, _ = paid.step(a)
        _, r_unpaid, _, _, _ = unpaid.step(a)
        assert r_paid - r_unpaid == (info["opening_reward"] if k == 0 else 0.0)
        if te or tr:
            break


def test_racks_the_opponent_finishes_first_are_counted_not_hidden():
    """With a stroke cap of 2 an opponent's break that keeps the turn ends the rack in a
    draw before the agent moves: reset skips it and says so; with a cap of 1 no rack ever
    reaches the agent, and reset gives up with a clear error instead of looping."""
    from planner.game.state import RulesConfig

    env = EightBallEnv(opponent="model-human", rules=RulesConfig(stroke_cap=2))
    infos = []
    for seed in range(30):
        infos.append(env.reset(seed=seed, options={"breaker": 1})[1])
        assert not env.game.over and env.game.to_move == 0
    assert sum(i["racks_skipped"] for i in infos) > 0 and all(i["racks_skipped_lost"] == 0 for i in infos)
    stuck = EightBallEnv(opponent="random", rules=RulesConfig(stroke_cap=1))
    with pytest.raises(RuntimeError, match="before the agent's first stroke"):
        stuck.reset(seed=0, options={"breaker": 1})


def test_a_larger_ball_is_placed_where_it_fits():
    """Ball in hand with the env's own (larger) ball: an in-space placement against the
    cushion is moved to a spot where that ball may stand, and the stroke is played."""
    from physics import Params, validate_state

    big = Params(radius=0.030)
    balls = TableState.from_positions({1: (1.0, 0.5), 8: (1.5, 0.5)})
    game = GameState(balls=balls, groups=(Group.OPEN, Group.OPEN), to_move=0, ball_in_hand=True, strokes=3,
                     is_break=False, winner=None, draw=False, table=TABLE)
    act = decode(np.array([0.3, 0.2, 0.0, 0.0, 0.0295 / TABLE.length, 0.5]), game, ROBOT_DEFAULT, big)
    validate_state(TABLE, balls.with_ball(CUE, act.placement), big)


def test_the_vector_env_reports_an_auto_reset_s_info():
    """Next-step autoreset: the step that resets a finished sub-environment carries that
    reset's info (rack seed, breaker), masked in."""
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, opponent="greedy", reach="without-constraints")
    envs.reset(seed=1)
    actions = fixed_actions(400, seed=2).reshape(200, 2, -1)
    done = np.zeros(2, bool)
    for step in range(200):
        obs, _, term, trunc, infos = envs.step(actions[step])
        if done.any():
            i = int(np.flatnonzero(done)[0])
            assert infos["_rack_seed"][i] and infos["_breaker"][i] and not infos["_foul"][i]
            assert infos["_foul"][1 - i] != infos["_rack_seed"][1 - i]  # the other one stepped
            if infos["breaker"][i] == 0:  # the agent breaks: the table is the reported rack
                racked = new_game(TABLE, int(infos["rack_seed"][i])).balls.positions
                np.testing.assert_array_equal(obs["balls"][i], np.nan_to_num(racked))
            break
        done = term | trunc
    else:
        pytest.fail("no episode ended in 200 steps")
    envs.close()

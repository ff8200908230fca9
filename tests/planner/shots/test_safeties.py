"""Safeties legal by construction (planner.shots.safeties) and the control action set:
every safety offered is legal when played as planned; the screened ones stay legal under
fresh noise; a ball hidden behind others is reached by a kick; the root offers spin."""

from __future__ import annotations

import numpy as np
import pytest

from physics import CUE, Stroke, Table, TableState, break_stroke, rack, simulate, simulate_batch
from planner.game.rules import Foul, judge_batch
from planner.game.skill import ROBOT_DEFAULT, noisy_strokes
from planner.game.state import GameState, Group
from planner.robot.reach import DEFAULT_PROFILE
from planner.search import PlanConfig, plan
from planner.shots.judge import Judge, JudgeKind
from planner.shots.safeties import MIN_LEGAL, legal_safeties_many
from workers import LocalBackend

TABLE = Table.preset("8ft")
ROBOT = Judge(JudgeKind.ROBOT, ROBOT_DEFAULT)
CONSTRAINED = Judge(JudgeKind.ROBOT, ROBOT_DEFAULT, constrained=True, profile=DEFAULT_PROFILE)


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


def _game(balls: TableState) -> GameState:
    return GameState(balls=balls, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False,
                     strokes=3, is_break=False, winner=None, draw=False, table=TABLE)


def _games(n: int) -> list[GameState]:
    """Broken racks after one random stroke (cue ball on the table)."""
    rng = np.random.default_rng(3)
    games = []
    seed = 0
    while len(games) < n:
        s = rack(TABLE, seed)
        seed += 1
        broken = simulate(TABLE, s, break_stroke(TABLE, s)).final
        shot = simulate(TABLE, broken, Stroke(float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(0.1, 0.5))))
        if shot.final.has(CUE):
            games.append(_game(shot.final))
    return games


def _fouls(game: GameState, strokes: np.ndarray) -> np.ndarray:
    batch = simulate_batch(TABLE, game.balls, strokes)
    return judge_batch(game, batch).foul


@pytest.mark.parametrize("judge", [ROBOT, CONSTRAINED], ids=["anywhere", "constrained"])
def test_every_safety_is_legal_as_planned(backend, judge):
    games = _games(8)
    found = legal_safeties_many(TABLE, games, judge, 12, backend)
    assert sum(len(a) for a in found) > 20
    for game, acts in zip(games, found):
        if len(acts):
            assert (_fouls(game, acts.strokes) == Foul.NONE).all()
            assert (acts.ball == -1).all() and (acts.prob == 0).all()


def test_screened_safeties_stay_legal_under_fresh_noise(backend):
    """Screened at the root (4 noisy plays each), the safeties are legal in about
    ``MIN_LEGAL`` or more of 20 plays with noise the screen never drew."""
    games = _games(6)
    found = legal_safeties_many(TABLE, games, ROBOT, 6, backend, screen=4, seed=1)
    rng = np.random.default_rng(5)
    rates = []
    for game, acts in zip(games, found):
        for row in acts.strokes:
            executed = noisy_strokes(np.repeat(row[None], 20, 0), ROBOT_DEFAULT, rng.standard_normal((20, 4)))
            rates.append(float(np.mean(_fouls(game, executed) == Foul.NONE)))
    assert len(rates) >= 12
    assert np.mean(rates) >= MIN_LEGAL - 0.1


def test_a_hidden_ball_is_reached_by_a_kick(backend):
    """The only solid sits behind a wall of stripes: no direct path; the safeties offered
    are kicks off a cushion (or the fan), and each meets the solid first."""
    balls = {0: (0.5, 0.55), 1: (1.7, 0.55), 9: (1.2, 0.45), 10: (1.2, 0.52), 11: (1.2, 0.59), 12: (1.2, 0.66),
             13: (1.2, 0.38), 8: (2.0, 1.0)}
    game = _game(TableState.from_positions(balls))
    acts = legal_safeties_many(TABLE, [game], ROBOT, 6, backend)[0]
    assert len(acts) > 0
    batch = simulate_batch(TABLE, game.balls, acts.strokes)
    assert (batch.first_contact == 1).all()


def test_the_root_offers_spin_and_halves(backend):
    g = _games(1)[0]
    cfg = PlanConfig(depth=1, kinematic_mode="without-constraints", seed=2, suggestions=200)
    result = plan(g, cfg, backend)
    tops = {round(s.stroke.top, 3) for s in result.suggestions if s.kind == "pot"}
    assert len(result.suggestions) <= cfg.halving_keep
    assert tops <= {0.0, *cfg.spins} and len(tops) >= 2
    paper = plan(g, PlanConfig(depth=1, kinematic_mode="without-constraints", seed=2, suggestions=200,
                               actions="paper"), backend)
    assert {s.stroke.top for s in paper.suggestions} == {0.0}


def test_a_ball_out_of_the_robots_reach_is_kicked_at(backend):
    """The solid's direct line is clear but the constrained robot cannot play along it:
    it is offered kicks off a cushion within its reach (at the kick speeds), each legal as
    planned and meeting the solid first — not only the blind fan."""
    from planner.robot.reach import admissible
    from planner.shots.safeties import KICK_SPEEDS, candidates

    balls = TableState.from_positions({0: (1.009, 0.8), 8: (0.423, 1.006), 4: (0.314, 1.075)})
    game = _game(balls)
    cue, ball = np.array([1.009, 0.8]), np.array([0.314, 1.075])
    direct = np.arctan2(*(ball - cue)[::-1])
    assert not admissible(TABLE, balls, np.array([direct]), DEFAULT_PROFILE)[0]
    strokes, owner = candidates(TABLE, game, CONSTRAINED)
    assert len(strokes) >= 6 and (owner == 4).all()
    assert set(np.round(strokes[:, 1], 6)) <= set(np.round(CONSTRAINED.skill.clip_impulse(np.array(KICK_SPEEDS)), 6))
    assert admissible(TABLE, balls, strokes[:, 0], DEFAULT_PROFILE).all()
    acts = legal_safeties_many(TABLE, [game], CONSTRAINED, 12, backend)[0]
    batch = simulate_batch(TABLE, balls, acts.strokes)
    assert (batch.first_contact == 4).sum() >= 3


def _bounces_to(start, angle, target, lines, tol=1e-7, most=3):
    """Follow a ray from ``start`` at ``angle`` with ideal reflections off the cushion lines
    ``lines`` ((axis, coordinate) …); the number of bounces before it passes through
    ``target`` (None: not within ``most``)."""
    p, d = np.array(start, float), np.array([np.cos(angle), np.sin(angle)])
    for bounces in range(most + 1):
        hits = [((c - p[a]) / d[a], a) for a, c in lines if abs(d[a]) > 1e-12 and (c - p[a]) / d[a] > 1e-9]
        t_wall, axis = min(hits)
        rel = np.asarray(target) - p
        t_ball = float(rel @ d)
        if 0 < t_ball <= t_wall and abs(rel[0] * d[1] - rel[1] * d[0]) < tol:
            return bounces
        p = p + t_wall * d
        d[axis] = -d[axis]
    return None


def test_kicks_reflect_into_the_ball_off_one_or_two_cushions():
    """On an open table every centre-ball kick (thickness 0) followed with ideal reflections
    passes through the ball's centre after one bounce (four cushions) or two (the four
    corners): eight paths, each at every kick thickness."""
    from planner.shots.safeties import KICK_THICKNESS, _kick_rails, _kicks

    R = 0.028575
    rng = np.random.default_rng(8)
    lines = _kick_rails(TABLE, R)
    for _ in range(20):
        pos = np.full((16, 2), np.nan)
        pos[0] = rng.uniform([0.3, 0.3], [TABLE.length - 0.3, TABLE.width - 0.3])
        pos[3] = rng.uniform([0.3, 0.3], [TABLE.length - 0.3, TABLE.width - 0.3])
        angles = _kicks(TABLE, pos[0], pos, 3, R, (0.0,))
        assert len(angles) == 8
        assert sorted(_bounces_to(pos[0], a, pos[3], lines) for a in angles) == [1] * 4 + [2] * 4
        assert len(_kicks(TABLE, pos[0], pos, 3, R, KICK_THICKNESS)) == 8 * len(KICK_THICKNESS)
        blocker = pos.copy()  # a ball on the straight line to the first image blocks that path only
        first = np.array([pos[3, 0], 2 * R - pos[3, 1]])
        blocker[9] = pos[0] + 0.5 * (np.array([pos[0, 0] + (first[0] - pos[0, 0]) * (R - pos[0, 1]) / (first[1] - pos[0, 1]), R]) - pos[0])
        assert len(_kicks(TABLE, pos[0], blocker, 3, R, (0.0,))) < 8


def _legal_share(game: GameState, stroke: np.ndarray, plays: int = 40, seed: int = 9) -> float:
    rng = np.random.default_rng(seed)
    executed = noisy_strokes(np.repeat(stroke[None], plays, 0), ROBOT_DEFAULT, rng.standard_normal((plays, 4)))
    return float(np.mean(_fouls(game, executed) == Foul.NONE))


def test_verified_drops_the_safeties_longer_play_finds_fouling(backend):
    """Two screened safeties both "legal in 2 of 2": one is a stroke into open cloth (it
    never reaches a ball).  Eight more plays each pool to 2/10 for it and 10/10 for the
    real one: it is dropped, and the player still plays legally; alone, it stays (nothing
    better) and the player has no legal stroke."""
    from planner.shots.actions import KIND_SAFETY, Actions
    from planner.shots.safeties import plays_legally, verified

    game = _game(TableState.from_positions({0: (1.0, 0.55), 1: (1.3, 0.55), 8: (2.0, 1.0)}))
    strokes = np.array([[0.0, 0.4, 0.0, 0.0], [np.pi, 0.02, 0.0, 0.0]])
    acts = Actions(strokes, np.full(2, -1), np.full(2, -1), np.zeros(2), np.full(2, KIND_SAFETY, np.int8),
                   np.zeros(2, np.int64), legal=np.ones(2))
    out = verified(TABLE, [game], acts, ROBOT, backend, screen=2, seed=4, plays=8)
    assert len(out) == 1 and out.strokes[0, 0] == 0.0 and out.legal[0] == 1.0
    assert out.simulations == 16 and plays_legally(out)
    alone = verified(TABLE, [game], acts.take(np.array([1])), ROBOT, backend, screen=2, seed=4, plays=8)
    assert len(alone) == 1 and alone.legal[0] == pytest.approx(0.2)
    assert not plays_legally(alone)
    unscreened = Actions(strokes[1:], np.full(1, -1), np.full(1, -1), np.zeros(1), np.full(1, KIND_SAFETY, np.int8),
                         np.zeros(1, np.int64))
    assert plays_legally(unscreened)  # no screen measured it: legal as planned, as the tree's inner nodes take it


@pytest.mark.parametrize("seed", [1, 2])
def test_the_robot_moves_the_cue_ball_where_it_has_no_legal_stroke(backend, seed):
    """With repositioning: on the 8, a stripe near a corner, the cue ball where the robot
    reaches only strokes that foul (no pot; every safety verified below ``MIN_LEGAL``).
    The plan moves the cue ball, and the stroke it chooses there is legal in at least 90 %
    of 40 noisy plays."""
    from planner.game.runner import reach
    from planner.agents import Action
    from planner.search.expand import _verified
    from planner.search.tree import SearchContext
    from planner.shots.safeties import plays_legally

    balls = TableState.from_positions({0: (1.7344, 0.2865), 9: (0.1623, 0.0302), 8: (0.1473, 0.9814)})
    game = _game(balls)
    cfg = PlanConfig(depth=1, kinematic_mode="with-repositioning", seed=seed)
    ctx = SearchContext(game, cfg, backend, None)
    here = legal_safeties_many(TABLE, [game], CONSTRAINED, cfg.root_safeties, backend, screen=cfg.safety_screen,
                               seed=seed)[0]
    assert not plays_legally(_verified(ctx, [game], here, CONSTRAINED))
    result = plan(game, cfg, backend)
    assert result.repositioned is not None
    best = result.best
    moved, reachable, _ = reach(game, Action(best.stroke, None, best.ball, best.pocket, result, result.repositioned),
                                cfg.kinematic_mode, cfg.profile, cfg.params)
    assert reachable
    assert _legal_share(moved, best.stroke.as_array()) >= 0.9


def test_a_hooked_cue_ball_is_moved_where_it_sees_a_ball(backend):
    """With repositioning, both solids far down the table behind the 8 and the robot's
    reach pointing at them only through balls: from no spot the angles of ``reposition``
    give does it have a legal safety (the blind fan fouled every time there).  The plan
    moves the cue ball to a spot from which a solid's line is clear, and its stroke is
    legal in at least 80 % of 40 noisy plays."""
    from planner.agents import Action
    from planner.game.runner import reach

    balls = TableState.from_positions({
        0: (1.8413, 0.5640), 2: (0.1687, 0.0370), 4: (0.1353, 0.0928), 8: (0.4355, 0.0457), 9: (2.0074, 0.2577),
        10: (1.3932, 0.7570), 11: (1.7787, 0.4965), 14: (1.9174, 0.1520), 15: (1.5599, 0.3962)})
    game = _game(balls)
    cfg = PlanConfig(depth=1, kinematic_mode="with-repositioning", seed=3)
    result = plan(game, cfg, backend)
    assert result.repositioned is not None
    best = result.best
    moved, reachable, _ = reach(game, Action(best.stroke, None, best.ball, best.pocket, result, result.repositioned),
                                cfg.kinematic_mode, cfg.profile, cfg.params)
    assert reachable and _legal_share(moved, best.stroke.as_array()) >= 0.8

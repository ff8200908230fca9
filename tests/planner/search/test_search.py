"""The planner (SPEC §8): constructed positions with a known right answer, hand-computed
trees, determinism, tree sizes, anytime budgets, bad configuration."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from physics import DEFAULT_PARAMS, Table, TableState, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.game.state import GameState, Group
from planner.search import PlanConfig, plan
from planner.shots.actions import best_probability
from planner.shots.grid import GridGeometry
from planner.shots.judge import Judge
from workers import LocalBackend

TABLE = Table.preset("8ft")
FREE = "without-constraints"
EXACT = PlayerSkill(sigma_theta=0.0, sigma_p=0.0, gamma=1.0, p_min=0.05, p_max=0.6)


def game(balls, groups=(Group.SOLIDS, Group.STRIPES), to_move=0, ball_in_hand=False) -> GameState:
    return GameState(balls=TableState.from_positions(balls), groups=groups, to_move=to_move,
                     ball_in_hand=ball_in_hand, strokes=10, is_break=False, winner=None, draw=False, table=TABLE)


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


# Ball 1 is a dead-straight pot into corner 0 (Ps = 1), after which the cue ball is left
# in the corner (or scratches at a firm stroke); ball 2 is a slightly harder pot into the
# side pocket 4 (Ps ≈ 0.99) that leaves the cue ball in the open with a better next shot.
POSITION_PLAY = {0: (0.55, 0.55), 1: (0.25, 0.25), 2: (0.95, 0.95), 9: (1.9, 0.3), 10: (2.0, 0.9), 8: (1.6, 0.55)}


def test_depth0_prefers_the_easy_pot(backend):
    easy_hard = {0: (0.6, 0.6), 1: (0.3, 0.3), 2: (1.9, 0.95), 9: (1.2, 0.2), 8: (1.5, 0.6)}
    result = plan(game(easy_hard), PlanConfig(depth=0, kinematic_mode=FREE), backend)
    assert result.best.kind == "pot" and result.best.ball == 1
    ps = {s.ball: s.ps for s in result.suggestions if s.kind == "pot"}
    assert ps[1] > ps.get(2, 0.0)
    assert result.stats.batches == 0  # no tree: only the root's simulated AAD ran


def test_depth1_plays_for_position_depth0_does_not(backend):
    g = game(POSITION_PLAY)
    d0 = plan(g, PlanConfig(depth=0, kinematic_mode=FREE, seed=1), backend)
    assert d0.best.ball == 1  # the easier pot now
    for seed in (1, 2, 3):  # not a lucky draw of the noise
        d1 = plan(g, PlanConfig(depth=1, kinematic_mode=FREE, seed=seed), backend)
        assert d1.best.ball == 2 and d1.best.pocket == 4  # the pot that leaves a shot
    ps = {(s.ball, s.pocket): s.ps for s in d0.suggestions}
    assert ps[1, 0] > ps[2, 4] > 0.95
    # the reason: the next shot after each pot, played as planned
    judge = Judge("robot", ROBOT_DEFAULT)
    geom = GridGeometry.build(TABLE)
    nxt = {}
    for s in sorted((s for s in d0.suggestions if s.kind == "pot"), key=lambda s: s.stroke.impulse):
        if s.ball in nxt:
            continue
        after, verdict = apply_shot(g, simulate(TABLE, g.balls, s.stroke))
        assert verdict.legal_pot
        nxt[s.ball] = best_probability(judge, geom, after.balls.positions[None], np.array([after.target_mask()]))[0]
    assert nxt[2] > nxt[1]


# A noiseless robot, one solid (straight pot) and the 8 open afterwards: every value is
# known by hand.  R = 1 for the solid; then the 8 is the only target, Ps = 1 (σ = 0), Rn = w.
LAST_SOLID = {0: (0.6, 0.6), 1: (0.35, 0.35), 9: (1.9, 1.0), 8: (1.6, 0.3)}


@pytest.mark.parametrize("gamma, w", [(1.0, 4.0), (0.5, 4.0), (1.0, 10.0)])
def test_hand_computed_tree_depth1(backend, gamma, w):
    robot = dataclasses.replace(EXACT, gamma=gamma)
    cfg = PlanConfig(depth=1, kinematic_mode=FREE, robot=robot, w=w, candidates=1, intensities=(1.0,),
                     samples=3, safeties=0, root_simulated_aad=False, node_budget=0, actions="paper")
    result = plan(game(LAST_SOLID), cfg, backend)
    assert len(result.suggestions) == 1 and result.best.ball == 1
    assert result.q == pytest.approx(1.0 + gamma * w * 1.0, abs=1e-12)
    assert result.stats.simulations == 3


def test_hand_computed_tree_depth2(backend):
    """Depth 2: pot the solid (R = 1), then pot the 8 (R = w, the game is won, a terminal
    state worth 0): Q = 1 + γ (w + γ · 0)."""
    cfg = PlanConfig(depth=2, kinematic_mode=FREE, robot=EXACT, candidates=1, intensities=(1.0,), samples=2,
                     safeties=0, root_simulated_aad=False, node_budget=0, actions="paper")
    result = plan(game(LAST_SOLID), cfg, backend)
    assert result.q == pytest.approx(1.0 + 4.0, abs=1e-12)
    assert result.stats.nodes == 1 + 2  # the root and its two (identical, noiseless) children
    assert result.stats.simulations == 2 + 2 * 2


@pytest.mark.parametrize("w", [4.0, 7.0])
def test_a_loss_is_minus_w(backend, w):
    """The 8 is the only target, straight into corner 0 with the cue ball far behind it.
    Played softly it drops and the cue ball stops short: a win, Q = +w.  Played hard (the
    impulse clipped to p_max) the rolling cue ball follows the 8 into the pocket: a scratch
    on the 8 loses, Q = R = −w (no group ball scores, the terminal state is worth 0)."""
    eight_open = {0: (0.9, 0.9), 8: (0.2, 0.2), 9: (1.9, 1.0), 10: (1.6, 0.3)}
    cfg = PlanConfig(depth=1, kinematic_mode=FREE, robot=EXACT, w=w, candidates=1, intensities=(1.0, 3.0),
                     samples=1, safeties=0, root_simulated_aad=False, node_budget=0, actions="paper")
    g = game(eight_open)
    result = plan(g, cfg, backend)
    by_impulse = sorted(result.suggestions, key=lambda s: s.stroke.impulse)
    soft, hard = by_impulse
    assert soft.ball == hard.ball == 8 and hard.stroke.impulse == pytest.approx(EXACT.p_max)
    assert soft.q == pytest.approx(w, abs=1e-12) and hard.q == pytest.approx(-w, abs=1e-12)
    assert result.best == soft
    after, verdict = apply_shot(g, simulate(TABLE, g.balls, hard.stroke))
    assert verdict.foul != 0 and after.winner == 1  # the rules agree: the robot lost


def test_same_plan_whatever_the_batching(backend):
    g = game(POSITION_PLAY)
    base = plan(g, PlanConfig(depth=1, kinematic_mode=FREE, seed=7), backend)
    for max_batch in (1, 97, 1000):
        other = plan(g, PlanConfig(depth=1, kinematic_mode=FREE, seed=7, max_batch=max_batch), backend)
        assert other.to_dict()["suggestions"] == base.to_dict()["suggestions"]
    threaded = plan(g, PlanConfig(depth=1, kinematic_mode=FREE, seed=7), LocalBackend(threads=2))
    assert threaded.to_dict()["suggestions"] == base.to_dict()["suggestions"]
    reseeded = plan(g, PlanConfig(depth=1, kinematic_mode=FREE, seed=8), backend)
    assert reseeded.to_dict()["suggestions"] != base.to_dict()["suggestions"]


def test_tree_size_follows_the_branching(backend):
    g = game(POSITION_PLAY)
    cfg = PlanConfig(depth=1, kinematic_mode=FREE, candidates=2, intensities=(0.9, 1.1), samples=5, safeties=1,
                     suggestions=100, root_simulated_aad=False, node_budget=0, actions="paper")
    result = plan(g, cfg, backend)
    n_actions = len(result.suggestions)
    pots = sum(s.kind == "pot" for s in result.suggestions)
    assert pots == 2 * 2 and n_actions - pots == 1 * 2
    assert result.stats.simulations == n_actions * 5
    deeper = plan(g, dataclasses.replace(cfg, depth=2), backend)
    assert deeper.stats.simulations % 5 == 0
    assert 1 < deeper.stats.nodes <= 1 + n_actions * 5
    assert deeper.stats.simulations > result.stats.simulations
    with_aad = plan(g, dataclasses.replace(cfg, root_simulated_aad=True), backend)
    assert with_aad.stats.simulations > n_actions * 5  # the root's simulated AAD is counted
    budgeted = plan(g, dataclasses.replace(cfg, node_budget=60), backend)
    assert budgeted.stats.simulations == n_actions * (60 // n_actions)  # K raised to fill the node


def test_opponent_modes_and_kinematic_modes_all_plan(backend):
    g = game(POSITION_PLAY, to_move=0)
    for mode in ("minimax", "predictive", "rational"):
        for km in ("without-repositioning", "with-repositioning", "without-constraints", "deceived"):
            result = plan(g, PlanConfig(depth=1, opponent_mode=mode, kinematic_mode=km, samples=3), backend)
            assert result.foul or math.isfinite(result.q)


def test_constrained_robot_plays_only_reachable_angles(backend):
    from planner.robot.reach import admissible

    g = game({0: (0.25, 0.55), 1: (0.8, 0.3), 2: (1.2, 0.8), 9: (1.9, 0.3), 10: (2.0, 0.9), 8: (1.6, 0.55)})
    result = plan(g, PlanConfig(depth=1, kinematic_mode="without-repositioning", samples=3, suggestions=50),
                  backend)
    assert not result.foul
    for s in result.suggestions:
        assert admissible(TABLE, g.balls, s.stroke.angle)


def test_ball_in_hand_places_the_cue_ball(backend):
    balls = dict(POSITION_PLAY)
    del balls[0]
    result = plan(game(balls, ball_in_hand=True), PlanConfig(depth=1, kinematic_mode=FREE, samples=3), backend)
    assert result.placement is not None
    x, y = result.placement
    assert 0 < x < TABLE.length and 0 < y < TABLE.width
    assert result.best.kind == "pot" and result.best.ps > 0.9


def test_time_budget_returns_a_completed_depth(backend):
    """Anytime: the answer is exactly the fixed-depth plan of the deepest completed depth."""
    g = game(POSITION_PLAY)
    result = plan(g, PlanConfig(depth=3, kinematic_mode=FREE, time_budget=0.5), backend)
    assert 0 <= result.stats.depth < 3
    fixed = plan(g, PlanConfig(depth=result.stats.depth, kinematic_mode=FREE), backend)
    assert result.to_dict()["suggestions"] == fixed.to_dict()["suggestions"]


@pytest.mark.parametrize("field, value, message", [
    ("depth", -1, "depth"), ("opponent_mode", "nice", "opponent_mode"), ("kinematic_mode", "fly", "kinematic_mode"),
    ("samples", 0, "samples"), ("time_budget", 0.0, "time_budget"), ("intensities", (), "intensities"),
    ("w", float("nan"), "w"),
])
def test_bad_config_names_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        PlanConfig(**{field: value})


def test_game_over_cannot_be_planned(backend):
    over = game(LAST_SOLID).replace(winner=0)
    with pytest.raises(ValueError, match="over"):
        plan(over, PlanConfig(), backend)


def test_break_is_the_break_stroke(backend):
    """The break is not planned: the robot's searched break (for its reach) from its spot;
    with the paper's action set the break stroke from where the cue ball lies, at the
    robot's strength."""
    from planner.game.state import new_game
    from planner.robot.reach import DEFAULT_PROFILE
    from planner.search.breaks import break_for

    g = new_game(TABLE, 3)
    result = plan(g, PlanConfig(), backend)
    assert result.best.kind == "break" and len(result.suggestions) == 1
    shot = break_for(TABLE, ROBOT_DEFAULT, DEFAULT_PROFILE)
    assert result.stroke == shot.stroke and result.placement == shot.spot
    assert plan(g, PlanConfig(kinematic_mode=FREE), backend).stroke == break_for(TABLE, ROBOT_DEFAULT).stroke
    assert result.stats.simulations == 0 and result.stats.nodes == 0
    paper = plan(g, PlanConfig(actions="paper"), backend)
    full = break_stroke(TABLE, g.balls, DEFAULT_PARAMS)  # the break stroke, at the robot's strength
    assert paper.stroke.angle == full.angle and paper.stroke.impulse == ROBOT_DEFAULT.p_max < full.impulse


def test_a_break_with_the_cue_ball_in_hand_is_played_from_behind_the_head_string(backend):
    """No cue ball on the table, ball in hand, the paper's action set: the plan places it
    one radius behind the head string (beside the long axis when a ball lies there) and
    breaks from there; the stroke opens the rack as ``break_stroke`` from that spot does."""
    from planner.game.state import new_game, place_for_break

    racked = new_game(TABLE, 3)
    g = racked.replace(balls=racked.balls.with_ball(0, None), ball_in_hand=True)
    result = plan(g, PlanConfig(actions="paper"), backend)
    x, y = result.placement
    R = DEFAULT_PARAMS.radius
    assert result.best.kind == "break" and (x, y) == (TABLE.head_string_x - R, 0.5 * TABLE.width)
    placed = g.balls.with_ball(0, (x, y))
    assert result.stroke.angle == break_stroke(TABLE, placed, DEFAULT_PARAMS).angle
    assert result.stroke.impulse == ROBOT_DEFAULT.p_max
    blocked = g.replace(balls=g.balls.with_ball(1, (x + 0.01, y)))
    assert place_for_break(blocked)[1] == (x, 0.4 * TABLE.width)
    assert place_for_break(racked) == (racked, None)  # no ball in hand: the cue ball stays where it lies
    with pytest.raises(ValueError, match="not at its break"):
        place_for_break(racked.replace(is_break=False))


def test_human_samples_follow_what_the_arm_believes(backend):
    """Minimax (human judged by Ph): each human pot's σ* matches its Ph over its AAD;
    safeties keep the human's σθ.  Rational, or human_noise 'skill': the constant σθ."""
    from planner.search.expand import human_sigma, prepare
    from planner.search.tree import Node, SearchContext
    from planner.shots.actions import KIND_POT
    from planner.shots.probability import matching_sigma, pocket_probability

    g = game(POSITION_PLAY, to_move=1)
    ctx = SearchContext(g, PlanConfig(depth=1, kinematic_mode=FREE), backend, None)
    node = Node(g, (), False)
    prepare(ctx, node, root=False)
    acts = node.actions
    sigma = human_sigma(ctx, acts)
    pot = acts.kind == KIND_POT
    assert pot.any() and (~pot).any()
    assert np.allclose(sigma[pot], matching_sigma(acts.half_widths()[pot], acts.prob[pot]))
    h = acts.half_widths()[pot]
    back = pocket_probability(-h, h, 0.0, sigma[pot])
    assert np.allclose(back[acts.prob[pot] < 0.999], acts.prob[pot][acts.prob[pot] < 0.999], atol=1e-9)
    assert np.isnan(sigma[~pot]).all()
    rational = SearchContext(g, PlanConfig(depth=1, kinematic_mode=FREE, opponent_mode="rational"), backend, None)
    assert human_sigma(rational, acts) is None
    skill = SearchContext(g, PlanConfig(depth=1, kinematic_mode=FREE, human_noise="skill"), backend, None)
    assert human_sigma(skill, acts) is None


FIELDS = ("strokes", "ball", "pocket", "prob", "kind", "stance")


def broken_game(seed: int = 2) -> GameState:
    """Rack ``seed`` after its break, the cue ball at the head spot if it scratched."""
    from planner.game.state import new_game, place_cue_ball

    rack = new_game(TABLE, seed)
    g, _ = apply_shot(rack, simulate(TABLE, rack.balls, break_stroke(TABLE, rack.balls)))
    return place_cue_ball(g, (TABLE.length / 4, TABLE.width / 2)) if g.ball_in_hand else g


@pytest.mark.parametrize("kinematics", ["with-repositioning", "without-repositioning", FREE])
def test_a_level_prepared_together_equals_each_node_prepared_alone(backend, kinematics):
    """prepare_level (a level's nodes in groups, each player's stances judged in one pass)
    gives every node exactly what prepare gives it alone: stances, placements, actions
    field by field, a forced value or a repositioning; and the same counters."""
    from planner.search.expand import expand, prepare, prepare_level
    from planner.search.tree import Node, SearchContext

    cfg = PlanConfig(depth=2, kinematic_mode=kinematics, samples=3, node_budget=0, candidates=4)
    for seed in range(2, 12):  # the first broken rack whose level has all the cases to compare
        g = broken_game(seed)
        ctx = SearchContext(g, cfg, backend, None)
        root = Node(g, (), True)
        prepare(ctx, root, root=True)
        kids = [k for k in expand(ctx, [root], last=False) if not k.game.over]
        if (len(kids) > 30 and {k.robot_turn for k in kids} == {True, False}
                and any(k.game.ball_in_hand for k in kids)):
            break
    else:
        pytest.fail("no rack of 2–11 gives a level with both players' nodes and one with ball in hand")
    together = [Node(k.game, k.path, k.robot_turn) for k in kids]
    alone = [Node(k.game, k.path, k.robot_turn) for k in kids]
    before = (ctx.nodes, ctx.simulations)
    prepare_level(ctx, together)
    counted = (ctx.nodes - before[0], ctx.simulations - before[1])
    for n in alone:
        prepare(ctx, n, root=False)
    assert counted == (ctx.nodes - before[0] - counted[0], ctx.simulations - before[1] - counted[1])
    for a, b in zip(together, alone, strict=True):
        assert a.placements == b.placements and a.repositioned == b.repositioned and a.forced == b.forced
        assert [s.balls == t.balls for s, t in zip(a.stances, b.stances, strict=True)] == [True] * len(a.stances)
        for f in FIELDS:
            assert np.array_equal(getattr(a.actions, f), getattr(b.actions, f)), f
        assert np.array_equal(a.actions.half_widths(), b.actions.half_widths(), equal_nan=True)

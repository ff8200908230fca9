"""Eight-ball rules (SPEC §3): every rule and foul on hand-built batch rows, the same rules on
real simulated shots, and the batch judge against one-row calls."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from physics import (
    CUE,
    DEFAULT_PARAMS,
    EIGHT,
    BatchResult,
    Stroke,
    Table,
    TableState,
    break_stroke,
    simulate,
    simulate_batch,
)
from planner.game.rules import (
    BatchJudgement,
    Foul,
    apply_shot,
    batch_from_shot,
    foul_without_shot,
    judge_batch,
    next_state,
    respot_point,
)
from planner.game.state import GameState, Group, RulesConfig, new_game, place_cue_ball

TABLE = Table.preset("8ft")
L, W = TABLE.length, TABLE.width
R = DEFAULT_PARAMS.radius
OPEN, SOLIDS, STRIPES = Group.OPEN, Group.SOLIDS, Group.STRIPES
S0 = (SOLIDS, STRIPES)  # player 0 solids, player 1 stripes

# A spread of balls well apart from each other and from the cushions.
SPOTS = {b: (0.25 + 0.13 * b, 0.2 + 0.35 * (b % 3)) for b in range(16)}


def game(balls=None, groups=(OPEN, OPEN), to_move=0, strokes=10, is_break=False, cap=150, **kw) -> GameState:
    """A game state with the given balls on the table (default: all 16 on SPOTS)."""
    balls = range(16) if balls is None else balls
    positions = {b: SPOTS[b] for b in balls} if not isinstance(balls, dict) else balls
    return GameState(
        balls=TableState.from_positions(positions),
        groups=groups,
        to_move=to_move,
        ball_in_hand=False,
        strokes=strokes,
        is_break=is_break,
        winner=None,
        draw=False,
        table=TABLE,
        config=RulesConfig(stroke_cap=cap, **kw),
    )


def rows(g: GameState, *specs: dict) -> BatchResult:
    """A BatchResult built directly from arrays: each spec gives ``pot`` [(ball, pocket)] in
    order, ``first`` (ball or None) and ``after`` (balls on a cushion after first contact)."""
    K = len(specs)
    final = np.repeat(g.balls.positions[None], K, axis=0)
    pocket_of = np.full((K, 16), -1, np.int8)
    order = np.full((K, 16), -1, np.int8)
    first = np.full(K, -1, np.int8)
    after = np.zeros(K, np.int32)
    for k, spec in enumerate(specs):
        for i, (ball, pocket) in enumerate(spec.get("pot", ())):
            pocket_of[k, ball] = pocket
            order[k, i] = ball
            final[k, ball] = np.nan
        first[k] = -1 if spec.get("first") is None else spec["first"]
        after[k] = sum(1 << b for b in spec.get("after", ()))
    return BatchResult(
        final_positions=final,
        pocket_of=pocket_of,
        pocket_order=order,
        first_contact=first,
        cushion_before=np.zeros(K, np.int32),
        cushion_after=after,
        n_events=np.ones(K, np.int32),
        capped=np.zeros(K, bool),
        violations=np.zeros((K, 4)),
    )


NO_SOLIDS = [0, 8, 9, 10, 11]  # player 0 (solids) has cleared the group
LAST_SOLID = [0, 1, 8, 9, 10]
ONLY_EIGHT = [0, 8]

# (id, game kwargs, row spec, expected verdict fields)
CASES = [
    # open table: the first legal pot fixes the groups
    ("open-pot-solid", {}, {"first": 3, "pot": [(3, 2)]},
     {"foul": Foul.NONE, "keeps_turn": True, "groups": (SOLIDS, STRIPES), "group_assigned": SOLIDS,
      "pocketed_by_group": (1, 0), "legal_pot": True}),
    ("open-first-in-order-decides", {"to_move": 1}, {"first": 2, "pot": [(10, 5), (2, 0)]},
     {"foul": Foul.NONE, "keeps_turn": True, "groups": (SOLIDS, STRIPES), "group_assigned": STRIPES,
      "pocketed_by_group": (1, 1)}),
    ("open-first-in-order-decides-2", {}, {"first": 10, "pot": [(2, 0), (10, 5)]},
     {"groups": (SOLIDS, STRIPES), "group_assigned": SOLIDS, "keeps_turn": True}),
    ("open-no-pot-rail", {}, {"first": 3, "after": (3,)},
     {"foul": Foul.NONE, "keeps_turn": False, "groups": (OPEN, OPEN), "ball_in_hand_next": False, "legal_pot": False}),
    ("open-cue-to-rail-counts", {}, {"first": 3, "after": (CUE,)}, {"foul": Foul.NONE, "keeps_turn": False}),
    ("open-eight-first", {}, {"first": EIGHT, "after": (EIGHT,)},
     {"foul": Foul.WRONG_BALL_FIRST, "ball_in_hand_next": True, "keeps_turn": False}),
    ("open-pot-on-foul-stays-open", {}, {"first": 3, "pot": [(3, 1), (CUE, 1)]},
     {"foul": Foul.SCRATCH, "groups": (OPEN, OPEN), "group_assigned": None, "pocketed_by_group": (0, 0),
      "cue_pocketed": True, "ball_in_hand_next": True, "keeps_turn": False}),
    ("open-eight-early-loses", {}, {"first": 3, "pot": [(3, 2), (EIGHT, 3)]},
     {"foul": Foul.NONE, "winner": 1, "eight_pocketed": True, "keeps_turn": False, "legal_pot": False}),
    ("open-only-eight-left-is-target", {"balls": ONLY_EIGHT}, {"first": EIGHT, "pot": [(EIGHT, 3)]},
     {"foul": Foul.NONE, "winner": 0}),
    # fouls
    ("no-rail", {}, {"first": 3}, {"foul": Foul.NO_RAIL, "ball_in_hand_next": True, "keeps_turn": False}),
    ("no-contact", {}, {"first": None, "after": (CUE,)}, {"foul": Foul.NO_CONTACT, "ball_in_hand_next": True}),
    ("scratch-beats-no-contact", {}, {"first": None, "pot": [(CUE, 0)]},
     {"foul": Foul.SCRATCH, "cue_pocketed": True}),
    ("scratch-after-legal-pot", {"groups": S0}, {"first": 1, "pot": [(1, 3), (CUE, 3)]},
     {"foul": Foul.SCRATCH, "pocketed_by_group": (1, 0), "keeps_turn": False, "ball_in_hand_next": True}),
    ("opponent-ball-first", {"groups": S0}, {"first": 9, "pot": [(9, 3)]},
     {"foul": Foul.WRONG_BALL_FIRST, "pocketed_by_group": (0, 1), "keeps_turn": False, "ball_in_hand_next": True}),
    ("eight-first-before-cleared", {"groups": S0}, {"first": EIGHT, "after": (EIGHT,)},
     {"foul": Foul.WRONG_BALL_FIRST, "winner": None}),
    ("wrong-ball-first-player-1", {"groups": S0, "to_move": 1}, {"first": 2, "after": (2,)},
     {"foul": Foul.WRONG_BALL_FIRST}),
    # groups fixed
    ("own-pot-keeps-turn", {"groups": S0}, {"first": 1, "pot": [(1, 3)]},
     {"foul": Foul.NONE, "keeps_turn": True, "pocketed_by_group": (1, 0), "legal_pot": True, "group_assigned": None}),
    ("own-pot-keeps-turn-player-1", {"groups": S0, "to_move": 1}, {"first": 12, "pot": [(12, 3), (13, 4)]},
     {"keeps_turn": True, "pocketed_by_group": (0, 2)}),
    ("opponent-pot-only-passes", {"groups": S0}, {"first": 1, "pot": [(9, 3)]},
     {"foul": Foul.NONE, "keeps_turn": False, "pocketed_by_group": (0, 1), "ball_in_hand_next": False}),
    ("both-pots-keep-turn", {"groups": S0}, {"first": 1, "pot": [(9, 3), (1, 0)]},
     {"keeps_turn": True, "pocketed_by_group": (1, 1)}),
    ("eight-early-loses", {"groups": S0}, {"first": 1, "pot": [(EIGHT, 3)]},
     {"foul": Foul.NONE, "winner": 1, "keeps_turn": False, "ball_in_hand_next": False}),
    ("eight-with-last-own-ball-loses", {"groups": S0, "balls": LAST_SOLID}, {"first": 1, "pot": [(1, 3), (EIGHT, 2)]},
     {"winner": 1, "pocketed_by_group": (1, 0)}),
    ("eight-after-clearing-wins", {"groups": S0, "balls": NO_SOLIDS}, {"first": EIGHT, "pot": [(EIGHT, 4)]},
     {"foul": Foul.NONE, "winner": 0, "legal_pot": True, "keeps_turn": False, "eight_pocketed": True}),
    ("eight-after-clearing-wins-player-1", {"groups": (STRIPES, SOLIDS), "to_move": 1, "balls": NO_SOLIDS},
     {"first": EIGHT, "pot": [(EIGHT, 4), (9, 0)]}, {"winner": 1, "pocketed_by_group": (1, 0)}),
    ("eight-with-scratch-loses", {"groups": S0, "balls": NO_SOLIDS}, {"first": EIGHT, "pot": [(EIGHT, 4), (CUE, 1)]},
     {"foul": Foul.SCRATCH, "winner": 1, "ball_in_hand_next": False}),
    ("eight-on-wrong-ball-first-loses", {"groups": S0, "balls": NO_SOLIDS}, {"first": 9, "pot": [(EIGHT, 4)]},
     {"foul": Foul.WRONG_BALL_FIRST, "winner": 1}),
    ("cleared-must-hit-eight", {"groups": S0, "balls": NO_SOLIDS}, {"first": 10, "after": (10,)},
     {"foul": Foul.WRONG_BALL_FIRST}),
    ("cleared-eight-missed-passes", {"groups": S0, "balls": NO_SOLIDS}, {"first": EIGHT, "after": (EIGHT,)},
     {"foul": Foul.NONE, "keeps_turn": False, "winner": None}),
    # the break (decisions in the module docstring)
    ("break-pot-continues", {"is_break": True, "strokes": 0}, {"first": 4, "pot": [(5, 2)]},
     {"foul": Foul.NONE, "keeps_turn": True, "groups": (OPEN, OPEN), "pocketed_by_group": (0, 0), "legal_pot": True}),
    ("break-four-rails-legal", {"is_break": True, "strokes": 0}, {"first": 4, "after": (2, 5, 11, 13)},
     {"foul": Foul.NONE, "keeps_turn": False, "ball_in_hand_next": False}),
    # an illegal break passes the turn; the incoming player takes the table as it lies (WPA) …
    ("break-three-rails-illegal", {"is_break": True, "strokes": 0}, {"first": 4, "after": (CUE, 5, 11, 13)},
     {"foul": Foul.NO_RAIL, "keeps_turn": False, "ball_in_hand_next": False}),
    # … or, by configuration, with ball in hand as after any foul
    ("break-illegal-ball-in-hand", {"is_break": True, "strokes": 0, "illegal_break": "ball-in-hand"},
     {"first": 4, "after": (CUE, 5, 11, 13)}, {"foul": Foul.NO_RAIL, "keeps_turn": False, "ball_in_hand_next": True}),
    # a scratch on the break is a foul like any other: ball in hand whatever the option
    ("break-scratch-ball-in-hand", {"is_break": True, "strokes": 0}, {"first": 4, "pot": [(CUE, 2)]},
     {"foul": Foul.SCRATCH, "ball_in_hand_next": True}),
    ("break-rails-configurable", {"is_break": True, "strokes": 0, "break_rail_balls": 0}, {"first": 4},
     {"foul": Foul.NONE}),
    ("break-any-ball-first", {"is_break": True, "strokes": 0}, {"first": EIGHT, "after": (2, 5, 8, 13)},
     {"foul": Foul.NONE}),
    ("break-no-contact", {"is_break": True, "strokes": 0}, {"first": None}, {"foul": Foul.NO_CONTACT}),
    ("break-eight-respotted", {"is_break": True, "strokes": 0}, {"first": 4, "pot": [(EIGHT, 3)]},
     {"foul": Foul.NONE, "winner": None, "eight_pocketed": True, "keeps_turn": True}),
    ("break-eight-and-scratch", {"is_break": True, "strokes": 0}, {"first": 4, "pot": [(EIGHT, 3), (CUE, 0)]},
     {"foul": Foul.SCRATCH, "winner": None, "keeps_turn": False, "ball_in_hand_next": True}),
    # the stroke cap
    ("cap-draw", {"strokes": 149}, {"first": 3, "pot": [(3, 2)]},
     {"draw": True, "winner": None, "keeps_turn": False, "legal_pot": True}),
    ("cap-draw-on-foul", {"cap": 20, "strokes": 19}, {"first": None}, {"draw": True, "ball_in_hand_next": False}),
    ("cap-win-beats-draw", {"groups": S0, "balls": NO_SOLIDS, "strokes": 149}, {"first": EIGHT, "pot": [(EIGHT, 4)]},
     {"draw": False, "winner": 0}),
    ("below-cap-no-draw", {"strokes": 148}, {"first": 3, "pot": [(3, 2)]}, {"draw": False, "keeps_turn": True}),
]


@pytest.mark.parametrize(("setup", "spec", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_rule_table(setup, spec, expected):
    g = game(**setup)
    batch = rows(g, spec)
    verdict = judge_batch(g, batch).verdict(0)
    for name, value in expected.items():
        assert getattr(verdict, name) == value, name
    after = next_state(g, batch, judge_batch(g, batch), 0)
    assert after.strokes == g.strokes + 1 and not after.is_break
    assert after.to_move == (g.to_move if verdict.keeps_turn else 1 - g.to_move)
    assert after.ball_in_hand == verdict.ball_in_hand_next
    assert after.groups == verdict.groups
    assert after.winner == verdict.winner and after.draw == verdict.draw
    assert isinstance(verdict.describe(), str) and verdict.describe().startswith(f"player {g.to_move}")


def test_every_foul_kind_is_covered_by_the_table():
    seen = set()
    for _, setup, spec, expected in CASES:
        seen.add(judge_batch(game(**setup), rows(game(**setup), spec)).verdict(0).foul)
    assert seen | {Foul.UNREACHABLE} == set(Foul)


def test_eight_on_the_break_is_respotted_on_the_foot_spot_or_behind_it():
    fx, fy = TABLE.foot_spot
    g = game({0: (0.4, 0.5), 8: (1.2, 0.3), 3: (fx, fy), 4: (fx + 2 * R + 0.01, fy + 0.02)}, is_break=True, strokes=0)
    batch = rows(g, {"first": 3, "pot": [(EIGHT, 3)]})
    after = next_state(g, batch, judge_batch(g, batch), 0)
    x, y = after.balls.positions[EIGHT]
    assert y == fy and x > fx
    gaps = np.hypot(*(after.balls.positions[[3, 4]] - (x, y)).T)
    assert gaps.min() >= 2 * R and gaps.min() < 2 * R + 1e-5  # the nearest free point: touching a ball
    # behind it ball 4 leaves no room, so the 8 sits just behind ball 4
    assert x > after.balls.positions[4, 0]
    free = game({0: (0.4, 0.5), 3: (1.0, 0.5)})
    assert respot_point(TABLE, free.balls) == (fx, fy)


def test_foot_spot_row_full_behind_respots_in_front():
    fx, fy = TABLE.foot_spot
    xs = np.arange(fx, L - R, 2 * R + 1e-4)
    ids = (1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13)
    assert len(xs) <= len(ids)
    balls = {0: (0.4, 0.5), **{b: (float(x), fy) for b, x in zip(ids, xs, strict=False)}}
    x, y = respot_point(TABLE, TableState.from_positions(balls))
    assert y == fy and x < fx and abs(x - (fx - 2 * R)) < 1e-5


def test_batch_judgement_equals_one_row_calls_on_random_rows():
    rng = np.random.default_rng(7)
    states = [
        game(),
        game(groups=S0, to_move=1),
        game(NO_SOLIDS, groups=S0),
        game(is_break=True, strokes=0),
        game(strokes=149),
    ]
    for g in states:
        on = g.balls.on_table
        K = 400
        specs = []
        for _ in range(K):
            pots = rng.permutation(on)[: rng.integers(0, 4)]
            specs.append({
                "first": None if rng.random() < 0.1 else int(rng.choice(on[on != CUE])),
                "pot": [(int(b), int(rng.integers(0, 6))) for b in pots],
                "after": tuple(int(b) for b in on if rng.random() < 0.15),
            })
        batch = rows(g, *specs)
        whole = judge_batch(g, batch)
        assert len(whole) == K
        for k in range(K):
            single = judge_batch(g, batch.take([k]))
            assert single.verdict(0) == whole.verdict(k)
            assert next_state(g, batch.take([k]), single, 0) == next_state(g, batch, whole, k)


def test_batch_judgement_equals_apply_shot_on_simulated_strokes():
    g = place_cue_ball(foul_without_shot(game(groups=S0))[0], (0.3, 0.9))
    rng = np.random.default_rng(3)
    K = 64
    strokes = np.column_stack([rng.uniform(-math.pi, math.pi, K), rng.uniform(0.1, 0.8, K), np.zeros(K), np.zeros(K)])
    batch = simulate_batch(TABLE, g.balls, strokes)
    whole = judge_batch(g, batch)
    assert len(set(whole.foul.tolist())) >= 2
    for k in range(K):
        after, verdict = apply_shot(g, batch.result(k))
        assert verdict == whole.verdict(k)
        assert after == next_state(g, batch, whole, k)
    assert isinstance(whole, BatchJudgement)
    assert whole.foul.dtype == np.int8 and whole.winner.dtype == np.int8
    assert whole.groups.shape == (K, 2) and whole.groups.dtype == np.int8
    assert whole.pocketed_by_group.shape == (K, 2) and whole.pocketed_by_group.dtype == np.int16


def test_batch_from_shot_round_trips_batch_rows():
    g = game()
    batch = simulate_batch(TABLE, g.balls, np.array([[0.3, 0.9, 0.0, 0.0], [2.0, 0.4, 0.1, 0.2]]))
    for k in range(2):
        one = batch_from_shot(batch.result(k))
        for name in ("pocket_of", "pocket_order", "first_contact", "cushion_before", "cushion_after", "capped"):
            assert np.array_equal(getattr(one, name)[0], getattr(batch, name)[k]), name
        assert np.array_equal(one.final_positions[0], batch.final_positions[k], equal_nan=True)


# ---- real simulated shots ----------------------------------------------------------------

DIAG = math.pi / 4  # towards pocket 3 at (L, W)


def diag(d: float) -> tuple[float, float]:
    """A point on the diagonal into pocket 3, d metres along each axis from the corner."""
    return (L - d, W - d)


FAR = {9: (0.4, 0.2), 10: (0.25, 0.85), 8: (0.6, 0.95), 2: (0.9, 0.15)}


def shoot(g: GameState, angle: float, impulse: float, top: float = 0.0):
    return apply_shot(g, simulate(TABLE, g.balls, Stroke(angle, impulse, 0.0, top)))


def test_sim_straight_pot_of_own_ball_keeps_the_turn():
    g = game({0: diag(0.55), 1: diag(0.4), **FAR}, groups=S0)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.foul == Foul.NONE and v.keeps_turn and v.pocketed_by_group == (1, 0)
    assert after.to_move == 0 and not after.balls.has(1) and after.balls.has(CUE)


def test_sim_potting_only_the_opponents_ball_passes_the_turn():
    g = game({0: diag(0.9), 1: diag(0.6), 9: diag(0.3), 8: (0.6, 0.95), 10: (0.25, 0.85)}, groups=S0)
    after, v = shoot(g, DIAG, 0.4)
    assert v.foul == Foul.NONE and not v.keeps_turn and v.pocketed_by_group == (0, 1)
    assert after.to_move == 1 and not after.ball_in_hand


def test_sim_opponent_ball_hit_first_is_a_foul():
    g = game({0: diag(0.55), 9: diag(0.4), 1: (0.4, 0.2), 8: (0.6, 0.95)}, groups=S0)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.foul == Foul.WRONG_BALL_FIRST and v.pocketed_by_group == (0, 1)
    assert after.to_move == 1 and after.ball_in_hand and after.balls.has(CUE)
    placed = place_cue_ball(after, (1.0, 0.5))
    assert tuple(placed.balls.positions[CUE]) == (1.0, 0.5) and not placed.ball_in_hand


def test_sim_scratch_following_the_object_ball_in():
    g = game({0: diag(0.6), 1: diag(0.3), **FAR}, groups=S0)
    after, v = shoot(g, DIAG, 0.3)
    assert v.foul == Foul.SCRATCH and v.cue_pocketed and v.pocketed_by_group == (1, 0)
    assert after.to_move == 1 and after.ball_in_hand and not after.balls.has(CUE)
    with pytest.raises(ValueError, match="place the cue ball"):
        judge_batch(after, rows(after, {"first": 9}))


def test_sim_missing_everything_is_no_contact():
    g = game({0: (0.5, W / 2), 1: (1.5, W / 2), 9: (1.6, 0.3), 8: (1.8, 0.8)}, groups=S0)
    after, v = shoot(g, math.pi / 2, 0.2)
    assert v.foul == Foul.NO_CONTACT and after.ball_in_hand and after.to_move == 1


def test_sim_object_ball_stopping_short_of_the_cushions_is_no_rail():
    g = game({0: (0.5, W / 2), 1: (0.8, W / 2), 9: (1.6, 0.2), 8: (1.8, 0.9)}, groups=S0)
    after, v = shoot(g, 0.0, 0.1)
    assert v.foul == Foul.NO_RAIL and after.ball_in_hand and after.to_move == 1


def test_sim_open_table_assigned_by_the_first_legal_pot():
    g = game({0: diag(0.55), 10: diag(0.4), 1: (0.4, 0.2), 8: (0.6, 0.95), 12: (0.9, 0.15)}, to_move=1)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.group_assigned == STRIPES and after.groups == (SOLIDS, STRIPES)
    assert v.keeps_turn and after.to_move == 1 and v.pocketed_by_group == (0, 1)
    assert after.targets() == (12,) and after.targets(0) == (1,)


def test_sim_eight_potted_early_loses():
    g = game({0: diag(0.55), 8: diag(0.4), 1: (0.4, 0.2), 9: (0.6, 0.95)}, groups=S0)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.eight_pocketed and v.winner == 1 and after.winner == 1 and after.over
    with pytest.raises(ValueError, match="over"):
        judge_batch(after, rows(after, {"first": 9}))


def test_sim_eight_via_combination_before_clearing_loses():
    g = game({0: diag(0.9), 1: diag(0.6), 8: diag(0.3), 9: (0.6, 0.95)}, groups=S0)
    _, v = shoot(g, DIAG, 0.4)
    assert v.foul == Foul.NONE and v.eight_pocketed and v.winner == 1


def test_sim_eight_after_clearing_wins():
    g = game({0: diag(0.55), 8: diag(0.4), 9: (0.4, 0.2), 10: (0.6, 0.95)}, groups=S0)
    assert g.targets() == (EIGHT,) and g.remaining(0) == ()
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.foul == Foul.NONE and v.winner == 0 and after.winner == 0 and not after.draw


def test_sim_eight_with_a_scratch_loses():
    g = game({0: diag(0.6), 8: diag(0.3), 9: (0.4, 0.2), 10: (0.6, 0.95)}, groups=S0)
    _, v = shoot(g, DIAG, 0.3)
    assert v.foul == Foul.SCRATCH and v.eight_pocketed and v.winner == 1


def test_sim_draw_at_the_stroke_cap():
    g = game({0: diag(0.55), 1: diag(0.4), **FAR}, groups=S0, cap=30, strokes=29)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert v.legal_pot and v.draw and after.draw and after.over and after.winner is None
    g = game({0: diag(0.55), 1: diag(0.4), **FAR}, groups=S0, cap=30, strokes=28)
    after, v = shoot(g, DIAG, 0.3, top=-0.3)
    assert not v.draw and after.strokes == 29 and after.to_move == 0


def test_sim_break_leaves_the_table_open():
    for seed in range(3):
        g = new_game(TABLE, seed, breaker=1)
        assert g.is_break and g.to_move == 1 and g.groups == (OPEN, OPEN)
        after, v = shoot(g, *_as_args(break_stroke(TABLE, g.balls)))
        assert after.groups == (OPEN, OPEN) and v.pocketed_by_group == (0, 0) and v.group_assigned is None
        assert not after.is_break and after.strokes == 1 and after.balls.has(EIGHT)
        assert after.to_move == (1 if v.keeps_turn else 0)


def _as_args(stroke: Stroke) -> tuple[float, float]:
    return stroke.angle, stroke.impulse


# ---- ball in hand, fouls without a shot, the state ----------------------------------------


def test_ball_in_hand_placement_is_validated():
    g, v = foul_without_shot(game(groups=S0))
    assert v.foul == Foul.UNREACHABLE and g.ball_in_hand and g.to_move == 1
    with pytest.raises(ValueError, match="overlap"):
        place_cue_ball(g, (SPOTS[5][0] + R, SPOTS[5][1]))
    with pytest.raises(ValueError, match="outside the cushions"):
        place_cue_ball(g, (L + 0.1, 0.5))
    with pytest.raises(ValueError, match="outside the cushions|pocket"):
        place_cue_ball(g, (0.01, 0.01))
    with pytest.raises(ValueError, match="finite"):
        place_cue_ball(g, (math.nan, 0.5))
    with pytest.raises(ValueError, match="does not have ball in hand"):
        place_cue_ball(game(), (1.0, 0.9))
    # the ball in hand may go where the cue ball lay, or anywhere else (even in front of the head string)
    assert place_cue_ball(g, SPOTS[0]).balls == game(groups=S0).balls
    moved = place_cue_ball(g, (2.0, 0.9))
    assert tuple(moved.balls.positions[CUE]) == (2.0, 0.9)


def test_foul_without_shot():
    g = game(groups=S0, to_move=1, strokes=5)
    after, v = foul_without_shot(g, Foul.UNREACHABLE)
    assert after.balls == g.balls and after.to_move == 0 and after.ball_in_hand and after.strokes == 6
    assert not v.keeps_turn and v.ball_in_hand_next and v.groups == S0 and "unreachable" in v.describe()
    at_cap, v = foul_without_shot(game(cap=6, strokes=5))
    assert at_cap.draw and v.draw and not at_cap.ball_in_hand
    with pytest.raises(ValueError, match="over"):
        foul_without_shot(at_cap)
    with pytest.raises(ValueError, match="NONE"):
        foul_without_shot(g, Foul.NONE)
    broke, _ = foul_without_shot(new_game(TABLE, 1))
    assert not broke.is_break and broke.to_move == 1 and broke.ball_in_hand


def test_targets_and_remaining():
    assert game().targets() == (1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15)
    g = game([0, 2, 5, 8, 9, 15], groups=(STRIPES, SOLIDS))
    assert g.targets() == (9, 15) and g.targets(1) == (2, 5) and g.remaining(1) == (2, 5)
    assert g.target_mask() == (1 << 9) | (1 << 15)
    assert game(NO_SOLIDS, groups=S0).targets(0) == (EIGHT,)
    assert game().remaining(0) == ()


def test_state_round_trips_through_json():
    g = next_state(*_judged(game(groups=S0), {"first": 1, "pot": [(CUE, 1), (1, 3)]}))
    assert g.ball_in_hand and not g.balls.has(CUE)
    data = json.loads(json.dumps(g.to_dict()))
    assert data["table"] == "8ft" and data["groups"] == ["solids", "stripes"] and "0" not in data["balls"]
    assert GameState.from_dict(data) == g
    odd = game().replace(table=Table(name="mine", length=2.0, width=1.0, corner_mouth=0.12))
    assert GameState.from_dict(json.loads(json.dumps(odd.to_dict()))) == odd
    with pytest.raises(ValueError, match="missing field 'groups'"):
        GameState.from_dict({k: v for k, v in data.items() if k != "groups"})
    with pytest.raises(ValueError, match="groups"):
        GameState.from_dict({**data, "groups": ["solids", "checkers"]})
    with pytest.raises(ValueError, match="rules"):
        GameState.from_dict({**data, "rules": {"stroke_limit": 3}})
    assert data["rules"]["illegal_break"] == "accept"
    strict = game(illegal_break="ball-in-hand")
    assert GameState.from_dict(json.loads(json.dumps(strict.to_dict()))) == strict
    with pytest.raises(ValueError, match="illegal_break"):
        GameState.from_dict({**data, "rules": {"illegal_break": "re-rack"}})


def _judged(g: GameState, spec: dict):
    batch = rows(g, spec)
    return g, batch, judge_batch(g, batch), 0


def test_bad_states_and_config_are_rejected():
    with pytest.raises(ValueError, match="stroke_cap"):
        RulesConfig(stroke_cap=0)
    with pytest.raises(ValueError, match="break_rail_balls"):
        RulesConfig(break_rail_balls=-1)
    with pytest.raises(ValueError, match="groups"):
        game(groups=(SOLIDS, SOLIDS))
    with pytest.raises(ValueError, match="groups"):
        game(groups=(SOLIDS, OPEN))
    with pytest.raises(ValueError, match="to_move"):
        game(to_move=2)
    with pytest.raises(ValueError, match="cue ball"):
        game([1, 8, 9])
    with pytest.raises(ValueError, match="before the break"):
        game(groups=S0, is_break=True)
    g = game([0, 1, 8, 9], groups=S0)
    with pytest.raises(ValueError, match="not on the table"):
        judge_batch(g, rows(game(), {"first": 1, "pot": [(2, 0)]}))
    batch = rows(g, {"first": 1})
    with pytest.raises(ValueError, match="not made for this game"):
        next_state(g.replace(to_move=1), batch, judge_batch(g, batch), 0)
    with pytest.raises(ValueError, match="out of range"):
        next_state(g, batch, judge_batch(g, batch), 1)


def test_empty_batch():
    g = game()
    j = judge_batch(g, rows(g))
    assert len(j) == 0 and j.groups.shape == (0, 2)

"""Eight-ball rules as pure functions over shot results (SPEC §3, used by the planner §8).

The planner plays ~300 noisy strokes per tree node from one game state and judges them
all at once with ``judge_batch`` (numpy over the K rows, no Python loop per row); the game
runner uses the scalar ``apply_shot``, which judges a one-row batch, so the rules live in
one place.  ``foul_without_shot`` covers a turn the robot cannot play (SPEC §6).

Rules implemented (no called pockets, as in the paper's simulations):

* Targets.  On an open table every object ball but the 8; once groups are fixed, the
  player's own group, and the 8 when the own group is cleared.  (Degenerate open table
  with only the 8 left: the 8.)
* Fouls, one code per stroke, by priority: SCRATCH (cue ball pocketed) > NO_CONTACT (cue
  ball hit nothing) > WRONG_BALL_FIRST (first contact not a target) > NO_RAIL (after the
  first contact no ball, cue ball included, touched a cushion or jaw and nothing was
  pocketed).  UNREACHABLE is set only by ``foul_without_shot``.  After any foul the turn
  passes and the opponent has ball in hand anywhere on the table; balls pocketed on a foul
  stay down and count in ``pocketed_by_group``.
* Groups.  The table is open after the break.  The first stroke after the break that
  pockets a non-8 object ball without a foul fixes the groups: the first such ball in
  ``pocket_order`` gives its group to the shooter, the other group goes to the opponent.
  Balls pocketed while the table stays open count for nobody.
* Turn.  The shooter continues after a legal pot: no foul and at least one ball of the own
  group (after assignment on this stroke) pocketed.  Otherwise the turn passes.
* The 8.  Pocketed without a foul when it was the shooter's target (own group cleared
  before the stroke): the shooter wins.  Pocketed in any other way — early (even on the
  stroke that pockets the last own ball), on a foul, with a scratch — the shooter loses.
* Stroke cap.  A stroke that brings ``strokes`` to ``RulesConfig.stroke_cap`` without a
  winner ends the game as a draw.

**Decisions** where SPEC §3 is silent (the break):

* Any object ball may be hit first on the break; no ball hit is NO_CONTACT, a pocketed
  cue ball is SCRATCH.
* Legal break: at least one object ball pocketed, or at least
  ``RulesConfig.break_rail_balls`` (default 4) object balls (the 8 included) touching a
  cushion after the first contact; ``break_rail_balls=0`` makes every break that hits a
  ball legal.  An illegal break is reported as a NO_RAIL foul and the turn passes; by
  default (``RulesConfig.illegal_break`` ``accept``, the WPA rule with the incoming player
  always taking its first option) the incoming player plays the table as it lies, open,
  *without* ball in hand — a weak break is a lost turn, not a gift of ball in hand.  The
  WPA's second option (re-rack and break) is not modelled; ``ball-in-hand`` gives the
  opponent ball in hand as after any other foul.
* A legal break that pockets nothing passes the turn without a foul.  A break that
  pockets an object ball (the 8 included) without a foul lets the breaker continue.
* Balls pocketed on the break do not fix groups (the table stays open) and count for
  nobody.
* The 8 pocketed on the break is neither a win nor a loss: it is re-spotted on the foot
  spot, or if that is occupied on the nearest free point behind it on the long axis
  (towards the foot cushion), or failing that in front of it (``respot_point``).  With a
  foul (e.g. a scratch) the opponent also gets ball in hand.
* ``foul_without_shot`` on the break state passes the turn with ball in hand and ends the
  break phase (``is_break`` False), positions unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from physics import (
    CUE,
    DEFAULT_PARAMS,
    EIGHT,
    N_BALLS,
    BatchResult,
    Params,
    ShotResult,
    Table,
    TableState,
)
from planner.game.state import (
    BALL_BITS,
    NO_PLAYER,
    OBJECT_MASK,
    OBJECT_OR_EIGHT_MASK,
    SOLID_MASK,
    STRIPE_MASK,
    GameState,
    Group,
    IllegalBreak,
)

RESPOT_GAP = 1e-6  # m between the re-spotted 8 and a ball it is placed against
class Foul(IntEnum):
    """Foul codes (int8 in ``BatchJudgement.foul``)."""

    NONE = 0
    SCRATCH = 1  # cue ball pocketed
    NO_CONTACT = 2  # cue ball hit no ball
    WRONG_BALL_FIRST = 3  # first contact not one of the shooter's targets
    NO_RAIL = 4  # after contact no ball touched a cushion and nothing was pocketed; illegal break
    UNREACHABLE = 5  # the robot could not play the stroke (foul_without_shot)


_FOUL_TEXT = {
    Foul.NONE: "no foul",
    Foul.SCRATCH: "scratch (cue ball pocketed)",
    Foul.NO_CONTACT: "no ball hit",
    Foul.WRONG_BALL_FIRST: "wrong ball hit first",
    Foul.NO_RAIL: "no cushion after contact",
    Foul.UNREACHABLE: "stroke unreachable",
}


@dataclass(frozen=True, eq=False)
class BatchJudgement:
    """The rules' verdict on K strokes played from one game state by ``shooter``.

    Arrays over the K rows: ``foul`` int8 Foul codes; ``keeps_turn`` bool (legal pot and
    the game goes on); ``winner`` int8 (−1 none, 0 or 1); ``groups`` (K, 2) int8 per player
    after the stroke; ``pocketed_by_group`` (K, 2) int16 balls of player 0's / 1's group
    pocketed (after assignment on this stroke; 0 while the table stays open);
    ``eight_pocketed``, ``cue_pocketed`` bool; ``ball_in_hand_next`` bool (a foul and the
    game goes on); ``draw`` bool (stroke cap reached without a winner); ``legal_pot`` bool
    (no foul, own ball pocketed — or any object ball on the break — or the winning 8).
    """

    shooter: int
    groups_before: tuple[Group, Group]
    foul: np.ndarray
    keeps_turn: np.ndarray
    winner: np.ndarray
    groups: np.ndarray
    pocketed_by_group: np.ndarray
    eight_pocketed: np.ndarray
    cue_pocketed: np.ndarray
    ball_in_hand_next: np.ndarray
    draw: np.ndarray
    legal_pot: np.ndarray

    def __len__(self) -> int:
        return self.foul.shape[0]

    @property
    def over(self) -> np.ndarray:
        """(K,) bool: the stroke ended the game (a winner or a draw)."""
        return (self.winner >= 0) | self.draw

    def verdict(self, k: int) -> Verdict:
        """Row ``k`` as a Verdict."""
        k = _row(k, len(self))
        groups = (Group(int(self.groups[k, 0])), Group(int(self.groups[k, 1])))
        assigned = groups[self.shooter] if self.groups_before[self.shooter] != groups[self.shooter] else None
        winner = int(self.winner[k])
        return Verdict(
            shooter=self.shooter,
            foul=Foul(int(self.foul[k])),
            keeps_turn=bool(self.keeps_turn[k]),
            winner=None if winner < 0 else winner,
            groups=groups,
            pocketed_by_group=(int(self.pocketed_by_group[k, 0]), int(self.pocketed_by_group[k, 1])),
            eight_pocketed=bool(self.eight_pocketed[k]),
            cue_pocketed=bool(self.cue_pocketed[k]),
            ball_in_hand_next=bool(self.ball_in_hand_next[k]),
            draw=bool(self.draw[k]),
            legal_pot=bool(self.legal_pot[k]),
            group_assigned=assigned,
        )


@dataclass(frozen=True)
class Verdict:
    """The rules' verdict on one stroke (one ``BatchJudgement`` row); see BatchJudgement.

    ``group_assigned``: the group the shooter received on this stroke, None if none.
    """

    shooter: int
    foul: Foul
    keeps_turn: bool
    winner: int | None
    groups: tuple[Group, Group]
    pocketed_by_group: tuple[int, int]
    eight_pocketed: bool
    cue_pocketed: bool
    ball_in_hand_next: bool
    draw: bool
    legal_pot: bool
    group_assigned: Group | None

    def describe(self) -> str:
        """One line for logs and operators, e.g. 'player 0: pocketed 1 own ball; keeps the turn'."""
        me, other = self.shooter, 1 - self.shooter
        parts = []
        if self.foul != Foul.NONE:
            parts.append(f"foul: {_FOUL_TEXT[self.foul]}")
        own, theirs = self.pocketed_by_group[me], self.pocketed_by_group[other]
        if own:
            parts.append(f"pocketed {own} own ball{'s' * (own > 1)}")
        if theirs:
            parts.append(f"pocketed {theirs} of the opponent's ball{'s' * (theirs > 1)}")
        if self.group_assigned is not None:
            parts.append(f"takes {self.group_assigned.name.lower()}")
        if self.eight_pocketed and self.winner is None:
            parts.append("8 re-spotted")
        if self.winner is not None:
            parts.append(f"player {self.winner} wins" + (" (8 pocketed)" if self.eight_pocketed else ""))
        elif self.draw:
            parts.append("draw (stroke cap reached)")
        elif self.keeps_turn:
            parts.append("keeps the turn")
        else:
            parts.append(f"player {other} to move" + (" with ball in hand" if self.ball_in_hand_next else ""))
        return f"player {me}: " + "; ".join(parts)


def _cap_reached(game: GameState) -> bool:
    return game.strokes + 1 >= game.config.stroke_cap


def _row(k: int, n: int) -> int:
    k = int(k)
    if not 0 <= k < n:
        raise ValueError(f"row k={k} out of range for {n} rows")
    return k


def judge_batch(game: GameState, batch: BatchResult) -> BatchJudgement:
    """Judge K strokes, all played by ``game.to_move`` from ``game`` (SPEC §3, §8).

    Vectorised over the rows (bit masks of the pocketed balls, ``first_contact``,
    ``cushion_after``); the game state is constant across rows, so everything that
    depends only on it (targets, groups before, the stroke cap) is computed once.
    Raises ValueError if the game is over, the player to move still has the cue ball in
    hand, or the batch pockets a ball that was not on the table.
    """
    if game.over:
        raise ValueError("judge_batch: the game is over")
    if game.ball_in_hand:
        raise ValueError("judge_batch: place the cue ball first (place_cue_ball)")
    pocketed = batch.pocket_of >= 0
    if pocketed.ndim != 2 or pocketed.shape[1] != N_BALLS:
        raise ValueError(f"judge_batch: batch.pocket_of must have shape (K, 16), got {batch.pocket_of.shape}")
    if pocketed[:, np.isnan(game.balls.positions[:, 0])].any():
        raise ValueError("judge_batch: the batch pockets a ball that is not on the table in this game")
    K = pocketed.shape[0]
    me = game.to_move
    fc = batch.first_contact
    after = batch.cushion_after
    pmask = pocketed @ BALL_BITS  # (K,) int64 bit mask of pocketed balls
    cue_pocketed = pocketed[:, CUE]
    eight_pocketed = pocketed[:, EIGHT]
    n_solids = np.bitwise_count(pmask & SOLID_MASK).astype(np.int16)
    n_stripes = np.bitwise_count(pmask & STRIPE_MASK).astype(np.int16)
    object_pot = (pmask & OBJECT_MASK) != 0
    no_contact = fc < 0

    if game.is_break:
        rails = np.bitwise_count(after.astype(np.int64) & OBJECT_OR_EIGHT_MASK)
        bad_contact = np.zeros(K, bool)
        no_rail = ((pmask & OBJECT_OR_EIGHT_MASK) == 0) & (rails < game.config.break_rail_balls)
    else:
        targets = game.targets()
        legal_first = np.zeros(N_BALLS + 1, bool)  # index −1 (no contact) hits the False at the end
        legal_first[list(targets)] = True
        bad_contact = ~legal_first[fc]
        no_rail = (after == 0) & (pmask == 0)
    foul = np.where(
        cue_pocketed,
        np.int8(Foul.SCRATCH),
        np.where(
            no_contact,
            np.int8(Foul.NO_CONTACT),
            np.where(bad_contact, np.int8(Foul.WRONG_BALL_FIRST), np.where(no_rail, np.int8(Foul.NO_RAIL), np.int8(0))),
        ),
    ).astype(np.int8)
    clean = foul == 0

    g_before = np.array(game.groups, np.int8)
    groups = np.broadcast_to(g_before, (K, 2))
    if game.groups[0] == Group.OPEN and not game.is_break:
        order = batch.pocket_order
        is_obj = (order > 0) & (order != EIGHT)
        first = order[np.arange(K), is_obj.argmax(axis=1)]
        assign = clean & object_pot
        mine = np.where(assign, np.where(first < EIGHT, np.int8(Group.SOLIDS), np.int8(Group.STRIPES)), np.int8(0))
        theirs = np.where(assign, np.int8(3) - mine, np.int8(0))
        groups = np.stack((mine, theirs) if me == 0 else (theirs, mine), axis=1).astype(np.int8)
    by_group = np.where(groups == Group.SOLIDS, n_solids[:, None], np.where(groups == Group.STRIPES, n_stripes[:, None], 0))
    by_group = by_group.astype(np.int16)
    own = by_group[:, me]

    if game.is_break:
        win = lose = np.zeros(K, bool)
        legal_pot = clean & ((pmask & OBJECT_OR_EIGHT_MASK) != 0)
    else:
        win = eight_pocketed & clean & (EIGHT in targets)
        lose = eight_pocketed & ~win
        legal_pot = clean & ~lose & ((own > 0) | win)
    winner = np.where(win, np.int8(me), np.where(lose, np.int8(1 - me), np.int8(NO_PLAYER))).astype(np.int8)
    decided = win | lose
    draw = ~decided & _cap_reached(game)
    accepted = np.zeros(K, bool)  # an illegal break whose table the incoming player takes as it lies
    if game.is_break and game.config.illegal_break == IllegalBreak.ACCEPT:
        accepted = foul == Foul.NO_RAIL
    over = decided | draw
    return BatchJudgement(
        shooter=me,
        groups_before=game.groups,
        foul=foul,
        keeps_turn=legal_pot & ~over,
        winner=winner,
        groups=np.ascontiguousarray(groups),
        pocketed_by_group=by_group,
        eight_pocketed=eight_pocketed,
        cue_pocketed=cue_pocketed,
        ball_in_hand_next=~clean & ~over & ~accepted,
        draw=draw,
        legal_pot=legal_pot,
    )


def respot_point(table: Table, state: TableState, params: Params = DEFAULT_PARAMS) -> tuple[float, float]:
    """Where the 8 goes back after the break: the foot spot if free, else the nearest free
    point behind it on the long axis (towards the foot cushion), else in front of it.

    ``state`` holds the other balls (the 8 itself is ignored).  Free means no overlap with
    any ball, keeping ``RESPOT_GAP`` from a ball it is placed against.
    """
    R = params.radius
    fx, fy = table.foot_spot
    pos = np.delete(state.positions, EIGHT, axis=0)
    pos = pos[~np.isnan(pos[:, 0])]
    dy = pos[:, 1] - fy
    near = np.abs(dy) < 2 * R
    bx = pos[near, 0]
    half = np.sqrt(4 * R * R - dy[near] ** 2)

    def free(x: float) -> bool:
        return bool(np.all(np.abs(x - bx) >= half + 0.5 * RESPOT_GAP))

    behind = sorted(x for x in (fx, *(bx + half + RESPOT_GAP)) if fx <= x <= table.length - R)
    ahead = sorted((x for x in bx - half - RESPOT_GAP if R <= x < fx), reverse=True)
    for x in (*behind, *ahead):
        if free(x):
            return (float(x), float(fy))
    raise ValueError("respot_point: the long axis is full; no place for the 8")


def next_state(
    game: GameState, batch: BatchResult, judgement: BatchJudgement, k: int, params: Params = DEFAULT_PARAMS
) -> GameState:
    """The game after row ``k`` of a judged batch (final positions from the batch).

    After a scratch the cue ball is off the table; after any foul the opponent has ball in
    hand anywhere (a cue ball still on the table may be moved with ``place_cue_ball``).
    The 8 pocketed on the break is re-spotted (``respot_point``).  strokes + 1; is_break
    False.  ``params`` gives the ball radius for the re-spot.
    """
    if len(judgement) != len(batch):
        raise ValueError(f"next_state: judgement has {len(judgement)} rows, batch {len(batch)}")
    if judgement.shooter != game.to_move or judgement.groups_before != game.groups:
        raise ValueError("next_state: the judgement was not made for this game state")
    k = _row(k, len(batch))
    state = TableState(batch.final_positions[k])
    if game.is_break and judgement.eight_pocketed[k]:
        state = state.with_ball(EIGHT, respot_point(game.table, state, params))
    winner = int(judgement.winner[k])
    me = game.to_move
    return game.replace(
        balls=state,
        groups=(Group(int(judgement.groups[k, 0])), Group(int(judgement.groups[k, 1]))),
        to_move=me if judgement.keeps_turn[k] else 1 - me,
        ball_in_hand=bool(judgement.ball_in_hand_next[k]),
        strokes=game.strokes + 1,
        is_break=False,
        winner=None if winner < 0 else winner,
        draw=bool(judgement.draw[k]),
    )


def batch_from_shot(result: ShotResult) -> BatchResult:
    """A one-row BatchResult holding ``result`` (the inverse of ``BatchResult.result``)."""
    pocket_of = np.full((1, N_BALLS), -1, np.int8)
    order = np.full((1, N_BALLS), -1, np.int8)
    for i, (ball, pocket) in enumerate(result.pocketed):
        pocket_of[0, ball] = pocket
        order[0, i] = ball
    before = sum(1 << b for b in result.cushion_hits.before)
    after = sum(1 << b for b in result.cushion_hits.after)
    return BatchResult(
        final_positions=result.final.positions[None].copy(),
        pocket_of=pocket_of,
        pocket_order=order,
        first_contact=np.array([-1 if result.first_contact is None else result.first_contact], np.int8),
        cushion_before=np.array([before], np.int32),
        cushion_after=np.array([after], np.int32),
        n_events=np.array([result.n_events], np.int32),
        capped=np.array([result.capped]),
        violations=np.asarray(result.violations, np.float64).reshape(1, -1).copy(),
    )


def apply_shot(game: GameState, result: ShotResult, params: Params = DEFAULT_PARAMS) -> tuple[GameState, Verdict]:
    """The game after one played stroke and the rules' verdict (judge_batch on one row)."""
    batch = batch_from_shot(result)
    judgement = judge_batch(game, batch)
    return next_state(game, batch, judgement, 0, params), judgement.verdict(0)


def foul_without_shot(game: GameState, foul: Foul = Foul.UNREACHABLE) -> tuple[GameState, Verdict]:
    """A turn lost without a stroke (e.g. the robot cannot reach): the turn passes, the
    opponent has ball in hand anywhere, positions unchanged, strokes + 1 (the stroke cap
    applies), is_break False."""
    if game.over:
        raise ValueError("foul_without_shot: the game is over")
    try:
        foul = Foul(foul)
    except ValueError:
        raise ValueError(f"foul_without_shot: unknown foul code {foul!r}") from None
    if foul == Foul.NONE:
        raise ValueError("foul_without_shot: foul must not be Foul.NONE")
    draw = _cap_reached(game)
    verdict = Verdict(
        shooter=game.to_move,
        foul=foul,
        keeps_turn=False,
        winner=None,
        groups=game.groups,
        pocketed_by_group=(0, 0),
        eight_pocketed=False,
        cue_pocketed=False,
        ball_in_hand_next=not draw,
        draw=draw,
        legal_pot=False,
        group_assigned=None,
    )
    after = game.replace(
        to_move=1 - game.to_move, ball_in_hand=not draw, strokes=game.strokes + 1, is_break=False, draw=draw
    )
    return after, verdict

"""The break, searched per player (SPEC §8, control of the table): a cue-ball spot behind
the head string, an aim at the rack and a tip offset, at the player's strength, chosen by
simulation under the player's noise over many racks to maximise P(legal, no scratch).

A candidate break is (x, y, s, side, top, f): the cue ball at (x, y) in the kitchen, aimed
at the point s · 2R to the side of the apex ball's centre (s = ±1: the edge of a second-row
ball), hit at (side, top) (units of R) with f · p_max.  The search is successive halving
over random candidates (each round a third survives and the racks triple), then a local
refinement around the survivors, whose keepers are chosen between on racks of their own (the
refinement reuses its racks); every evaluation plays the candidate once per rack with a
fresh noise draw, so a rate integrates the rack's randomness and the player's noise.  The
winner is re-measured on racks the search never saw.  Its score is P(legal and no
scratch) plus ``KEEP_WEIGHT`` × P(an object ball drops without a foul) — the breaker
keeps the table — minus ``SCRATCH_WEIGHT`` × P(scratch): a scratch hands the opponent ball
in hand, while a break that is merely illegal leaves the table as it lies (the default
rules).  Given a ``leave`` (a ``LeaveValue``: what the table after each break is worth to
the breaker, as the tree values a leaf), the score is the mean leave instead, less
``SCRATCH_WEIGHT`` × P(scratch) (ball in hand on an open table costs more than the next
stroke's best chance shows) and ``LEGAL_PENALTY`` per unit of legality below
``LEGAL_FLOOR`` and of scratches above ``SCRATCH_CEILING``: the most legal break is not
the best one (a legal break spreads the rack for the incoming player, an illegal one
leaves it tight), so legality and scratches are bounds and the leave decides within them.

Searched breaks are data, looked up in the shipped ``breaks.json`` (``shipped``; keyed by
``break_key``: table, skill and reach; searched under the default physics, whose digest
each entry records); ``planner.search.breaks`` plays them and searches for a player the
file does not hold.  ``bench/break_search.py`` writes the file.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from physics import (
    CUE,
    DEFAULT_PARAMS,
    MAX_OFFSET,
    Params,
    Stroke,
    Table,
    TableState,
    rack,
    simulate_batch,
)
from planner.game.rules import Foul, judge_batch
from planner.game.skill import PlayerSkill, noisy_strokes
from planner.game.state import new_game
from planner.robot.reach import RobotProfile, admissible

SHIPPED = Path(__file__).with_name("breaks.json")
KEEP_WEIGHT = 0.1  # the score's weight of keeping the table, against P(legal, no scratch) 1
SCRATCH_WEIGHT = 1.0  # … and of a scratch
LEGAL_FLOOR = 0.83  # with a leave: the legality (on the search's racks) below which …
SCRATCH_CEILING = 0.03  # … and the scratch rate above which …
LEGAL_PENALTY = 10.0  # … each unit costs this much leave
SEARCH_RACKS = 1_000_000  # rack seeds of the search start here …
SELECT_RACKS = 1_500_000  # … of the final choice between its keepers here …
FRESH_RACKS = 2_000_000  # … and of the validation here: racks no game study deals
ROUNDS = ((2187, 6), (729, 12), (243, 36), (81, 108), (27, 324))  # (candidates, racks) of each halving round
SELECT = 1000  # racks of the final choice between the refinement's keepers
REFINE = (36, 0.06), (36, 0.03), (36, 0.015)  # local rounds: candidates, step (share of the box)
VALIDATION_RACKS = 1000

#: What tables after breaks are worth to the breaker (player 0), one value per row, from
#: (final positions (k, 16, 2), groups (k, 2) int8, player to move (k,), ball in hand (k,)).
LeaveValue = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BreakShot:
    """A searched break: the cue ball's spot (m), the stroke, and its rates measured on
    ``racks`` fresh racks under the player's noise (legal: no foul of any kind; scratch:
    the cue ball pocketed; keep: an object ball pocketed without a foul; pocketed: object
    balls pocketed per break; leave: the mean value of the table after it to the breaker,
    where it was searched with a ``LeaveValue``)."""

    spot: tuple[float, float]
    stroke: Stroke
    legal: float
    scratch: float
    keep: float
    pocketed: float
    racks: int
    leave: float | None = None

    def to_dict(self) -> dict:
        s = self.stroke
        out = {"spot": list(self.spot), "stroke": [s.angle, s.impulse, s.side, s.top], "legal": self.legal,
               "scratch": self.scratch, "keep": self.keep, "pocketed": self.pocketed, "racks": self.racks}
        return out if self.leave is None else {**out, "leave": self.leave}

    @classmethod
    def from_dict(cls, data: dict) -> BreakShot:
        leave = data.get("leave")
        return cls(tuple(float(v) for v in data["spot"]), Stroke(*map(float, data["stroke"])),
                   float(data["legal"]), float(data["scratch"]), float(data["keep"]), float(data["pocketed"]),
                   int(data["racks"]), None if leave is None else float(leave))


def break_key(table: Table, skill: PlayerSkill, profile: RobotProfile | None) -> str:
    """What a searched break is for, as one string: the table's size and pockets, the
    player's noise and strength, its reach (None: reaches everywhere).  The physics it was
    searched under is recorded beside it (``physics_digest``), not in the key: a shipped
    break is re-measured under the current physics by the tests, and searched again with
    ``bench/break_search.py --again`` when the physics moves it."""
    t = f"{table.name}:{table.length:g}x{table.width:g}:{table.corner_mouth:g}/{table.side_mouth:g}"
    sk = f"σθ{skill.sigma_theta:.6g}:σp{skill.sigma_p:.6g}:σs{skill.sigma_side:.6g}:σt{skill.sigma_top:.6g}"
    sk += f":p{skill.p_max:.6g}"
    reach = "anywhere" if profile is None else "robot:" + ":".join(f"{v:g}" for v in asdict(profile).values())
    return f"{t}|{sk}|{reach}"


def physics_digest(params: Params = DEFAULT_PARAMS) -> str:
    """A digest of the physics constants (every ``Params`` field)."""
    plain = {k: (v.value if isinstance(v, Enum) else v) for k, v in asdict(params).items()}
    return hashlib.sha1(json.dumps(plain, sort_keys=True).encode()).hexdigest()[:10]


def _kitchen(table: Table, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of the candidate box: x, y of the spot, s, side, top, f."""
    R = params.radius
    margin = R + 0.005
    lo = np.array([margin, margin, -2.5, -0.5, -0.5, 0.85])
    hi = np.array([table.head_string_x - R, table.width - margin, 2.5, 0.5, 0.5, 1.0])
    return lo, hi


def _strokes(table: Table, cands: np.ndarray, skill: PlayerSkill, params: Params) -> np.ndarray:
    """(n, 4) planned strokes of candidates (n, 6)."""
    fx, fy = table.foot_spot
    d = np.stack([fx - cands[:, 0], fy - cands[:, 1]], axis=1)
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.hypot(d[:, 0], d[:, 1])[:, None]
    target = np.array([fx, fy]) + cands[:, 2:3] * 2 * params.radius * n
    angle = np.arctan2(target[:, 1] - cands[:, 1], target[:, 0] - cands[:, 0])
    tip = cands[:, 3:5].copy()
    off = np.hypot(tip[:, 0], tip[:, 1])
    over = off > 0.9 * MAX_OFFSET
    tip[over] *= (0.9 * MAX_OFFSET / off[over])[:, None]
    return np.column_stack([angle, cands[:, 5] * skill.p_max, tip])


def candidate_of(table: Table, shot: BreakShot, skill: PlayerSkill, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """The search candidate (x, y, s, side, top, f) (6,) that plays ``shot`` for ``skill``
    (``_strokes``' inverse: s solved from the stroke's angle)."""
    fx, fy = table.foot_spot
    x, y = shot.spot
    d = np.array([fx - x, fy - y])
    n = np.array([-d[1], d[0]]) / np.hypot(*d)
    ahead = np.array([np.cos(shot.stroke.angle), np.sin(shot.stroke.angle)])
    # the aim point apex + s·2R·n lies on the stroke line: solve for s
    _, s = np.linalg.solve(np.column_stack([ahead, -2 * params.radius * n]), d)
    return np.array([x, y, s, shot.stroke.side, shot.stroke.top, shot.stroke.impulse / skill.p_max])


def _racks(table: Table, first: int, n: int, params: Params) -> list[TableState]:
    return [rack(table, first + i, params) for i in range(n)]


def _placed(state: TableState, spot: np.ndarray, params: Params) -> TableState | None:
    """The rack with the cue ball at ``spot``, None where it would touch a ball."""
    pos = state.positions.copy()
    pos[CUE] = np.nan
    gap = np.hypot(pos[1:, 0] - spot[0], pos[1:, 1] - spot[1])
    if np.nanmin(gap) <= 2 * params.radius:
        return None
    pos[CUE] = spot
    return TableState(pos)


def evaluate(table: Table, cands: np.ndarray, skill: PlayerSkill, profile: RobotProfile | None, racks: list[TableState],
             seed: int, params: Params = DEFAULT_PARAMS, threads: int = 1,
             leave: LeaveValue | None = None) -> dict[str, np.ndarray]:
    """Rates of candidates (n, 6) over ``racks``, each played once per rack with the
    player's noise (a Philox stream keyed by (seed, candidate)): legal, scratch, keep,
    pocketed (n,) each, with ``leave`` the mean leave, and score (the module docstring).
    A candidate the player cannot reach (a constrained robot: ``admissible`` on the rack)
    or whose spot touches a ball scores as a foul there (its leave −1)."""
    n, m = len(cands), len(racks)
    planned = _strokes(table, cands, skill, params)
    starts, rows, index = [], [], []
    for i in range(n):
        for r, st in enumerate(racks):
            placed = _placed(st, cands[i, :2], params)
            if placed is None or (profile is not None
                                  and not admissible(table, placed, planned[i, 0], profile, params)):
                continue
            starts.append(placed.positions)
            rows.append(i * m + r)
            index.append(len(starts) - 1)
    legal, scratch, keep, pocketed = (np.zeros(n * m) for _ in range(4))
    unplayable = np.ones(n * m)
    unplayable[rows] = 0.0
    left = np.full(n * m, -1.0)
    if rows:
        rows_a = np.asarray(rows)
        normals = np.concatenate([_noise(seed, i, m) for i in range(n)])[rows_a]
        executed = noisy_strokes(planned[rows_a // m], skill, normals)
        batch = simulate_batch(table, np.stack(starts), executed, params, start_index=np.asarray(index),
                               threads=threads, validate=False)
        template = new_game(table, 0, 0, params=params)
        groups, mover, hand = np.zeros((len(rows), 2), np.int8), np.zeros(len(rows), np.int64), np.zeros(len(rows), bool)
        for k, row in enumerate(rows):
            game = template.replace(balls=TableState(starts[k]))
            j = judge_batch(game, batch.take(slice(k, k + 1)))
            foul = Foul(int(j.foul[0]))
            legal[row] = foul == Foul.NONE
            scratch[row] = bool(batch.pocketed[k, CUE])
            drop = int(batch.pocketed[k, 1:].sum())
            keep[row] = foul == Foul.NONE and drop > 0
            pocketed[row] = drop
            groups[k], mover[k], hand[k] = j.groups[0], 0 if j.keeps_turn[0] else 1, j.ball_in_hand_next[0]
        if leave is not None:
            left[rows_a] = leave(batch.final_positions, groups, mover, hand)
    out = {k: v.reshape(n, m).mean(axis=1) for k, v in
           (("legal", legal), ("scratch", scratch), ("keep", keep), ("pocketed", pocketed))}
    cannot = unplayable.reshape(n, m).mean(axis=1)  # a break the player cannot play ranks last
    if leave is None:
        out["score"] = out["legal"] + KEEP_WEIGHT * out["keep"] - SCRATCH_WEIGHT * out["scratch"] - cannot
    else:
        out["leave"] = left.reshape(n, m).mean(axis=1)
        out["score"] = (out["leave"] - SCRATCH_WEIGHT * out["scratch"] - cannot
                        - LEGAL_PENALTY * (np.maximum(0.0, LEGAL_FLOOR - out["legal"])
                                           + np.maximum(0.0, out["scratch"] - SCRATCH_CEILING)))
    return out


def _noise(seed: int, candidate: int, m: int) -> np.ndarray:
    ss = np.random.SeedSequence(seed, spawn_key=(candidate,))
    return np.random.Generator(np.random.Philox(ss)).standard_normal((m, 4))


def search_break(table: Table, skill: PlayerSkill, profile: RobotProfile | None = None,
                 params: Params = DEFAULT_PARAMS, seed: int = 0, threads: int = 1,
                 rounds: tuple[tuple[int, int], ...] = ROUNDS,
                 refine: tuple[tuple[int, float], ...] = REFINE,
                 validation: int = VALIDATION_RACKS, leave: LeaveValue | None = None,
                 select: int = SELECT, incumbents: tuple[BreakShot, ...] = ()) -> BreakShot:
    """The break with the best score for this player (the module docstring's search; with
    ``leave``, legality a floor and the leave the aim), the refinement's keepers — and the
    ``incumbents`` (breaks held so far: a search never ships a worse one) — chosen between
    on ``select`` racks of their own, the winner's rates measured on ``validation`` fresh
    racks.  Deterministic given ``seed``."""
    rng = np.random.Generator(np.random.Philox(np.random.SeedSequence(seed, spawn_key=(7,))))
    lo, hi = _kitchen(table, params)
    cands = lo + (hi - lo) * rng.random((rounds[0][0], 6))
    cands[0] = [table.head_string_x - params.radius, table.width / 2, 0.0, 0.0, 0.0, 1.0]  # the plain break
    key = 0
    for k, (count, racks) in enumerate(rounds):
        cands = cands[:count]
        rates = evaluate(table, cands, skill, profile, _racks(table, SEARCH_RACKS + 10_000 * k, racks, params),
                         seed + key, params, threads, leave)
        key += 1
        cands = cands[np.argsort(-rates["score"], kind="stable")]
    keepers = cands[: max(1, rounds[-1][0] // 3)]
    racks = _racks(table, SEARCH_RACKS + 10_000 * len(rounds), rounds[-1][1], params)
    for count, step in refine:
        local = keepers[np.arange(count) % len(keepers)] + step * (hi - lo) * rng.standard_normal((count, 6))
        pool = np.concatenate([keepers, np.clip(local, lo, hi)])
        rates = evaluate(table, pool, skill, profile, racks, seed + key, params, threads, leave)
        key += 1
        keepers = pool[np.argsort(-rates["score"], kind="stable")[: len(keepers)]]
    # the refinement reuses its racks: the keepers are chosen between on racks of their own
    if incumbents:
        keepers = np.concatenate([keepers, np.stack([candidate_of(table, b, skill, params) for b in incumbents])])
    rates = evaluate(table, keepers, skill, profile, _racks(table, SELECT_RACKS, select, params), seed + key, params,
                     threads, leave)
    best = keepers[int(np.argmax(rates["score"]))]
    return measure(table, best, skill, profile, params, validation, seed + key + 1, threads, leave=leave)


def measure(table: Table, cand: np.ndarray, skill: PlayerSkill, profile: RobotProfile | None,
            params: Params = DEFAULT_PARAMS, racks: int = VALIDATION_RACKS, seed: int = 1,
            threads: int = 1, first_rack: int = FRESH_RACKS, leave: LeaveValue | None = None) -> BreakShot:
    """The BreakShot of one candidate (6,), its rates over ``racks`` racks from ``first_rack``
    (with ``leave``, its mean leave too)."""
    rates = evaluate(table, cand[None], skill, profile, _racks(table, first_rack, racks, params), seed, params,
                     threads, leave)
    s = _strokes(table, cand[None], skill, params)[0]
    return BreakShot((float(cand[0]), float(cand[1])), Stroke(*map(float, s)),
                     *(float(rates[k][0]) for k in ("legal", "scratch", "keep", "pocketed")), racks,
                     None if leave is None else float(rates["leave"][0]))


def shipped() -> dict[str, BreakShot]:
    """The breaks in ``breaks.json`` by ``break_key`` (empty when there is no file)."""
    if not SHIPPED.exists():
        return {}
    data = json.loads(SHIPPED.read_text())
    return {k: BreakShot.from_dict(v) for k, v in data["breaks"].items()}

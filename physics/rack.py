"""The eight-ball rack (SPEC §3): 15 balls in a triangle, apex on the foot spot, the 8 in
the centre of the third row, one solid and one stripe in the back corners; the cue ball
behind the head string."""

from __future__ import annotations

import math

import numpy as np

from .engine import N_BALLS
from .params import DEFAULT_PARAMS, Params
from .state import CUE, EIGHT, SOLIDS, STRIPES, Stroke, TableState
from .table import Table

RACK_GAP = 2e-4  # m between neighbouring balls, before jitter
BREAK_SPEED = 8.0  # m/s cue-ball speed of the default break


def rack_slots(table: Table, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """The 15 slot centres, row by row from the apex: (15, 2)."""
    R = params.radius
    pitch = 2 * R + RACK_GAP
    fx, fy = table.foot_spot
    slots = []
    for row in range(5):
        for j in range(row + 1):
            slots.append((fx + row * pitch * math.sqrt(3) / 2, fy + (j - row / 2) * pitch))
    return np.array(slots)


def rack(table: Table, seed: int = 0, params: Params = DEFAULT_PARAMS) -> TableState:
    """A legal random rack for ``seed``, the cue ball placed behind the head string."""
    rng = np.random.default_rng(seed)
    slots = rack_slots(table, params)
    eight_slot, corner_a, corner_b = 4, 10, 14
    corner_solid, corner_stripe = int(rng.choice(SOLIDS)), int(rng.choice(STRIPES))
    if rng.random() < 0.5:
        corner_a, corner_b = corner_b, corner_a
    rest = [b for b in (*SOLIDS, *STRIPES) if b not in (corner_solid, corner_stripe)]
    rng.shuffle(rest)
    assignment = {eight_slot: EIGHT, corner_a: corner_solid, corner_b: corner_stripe}
    free = iter(rest)
    pos = np.full((N_BALLS, 2), np.nan)
    jitter = rng.uniform(-RACK_GAP / 4, RACK_GAP / 4, size=(15, 2))
    for s in range(15):
        ball = assignment.get(s)
        if ball is None:
            ball = next(free)
        pos[ball] = slots[s] + jitter[s]
    R = params.radius
    pos[CUE] = (rng.uniform(0.5 * table.head_string_x, table.head_string_x - R), rng.uniform(0.3, 0.7) * table.width)
    return TableState(pos)


def break_stroke(table: Table, state: TableState, params: Params = DEFAULT_PARAMS, speed: float = BREAK_SPEED) -> Stroke:
    """A full-speed centre-ball stroke at the apex ball of the rack."""
    apex = rack_slots(table, params)[0]
    cue = state.positions[CUE]
    return Stroke(angle=math.atan2(apex[1] - cue[1], apex[0] - cue[0]), impulse=params.mass * speed)

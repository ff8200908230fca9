"""Table states and strokes, with the checks that run before any compiled code (SPEC §1)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .engine import N_BALLS, outside_depth
from .params import DEFAULT_PARAMS, Params
from .table import Table

CUE = 0
EIGHT = 8
SOLIDS = tuple(range(1, 8))
STRIPES = tuple(range(9, 16))
OVERLAP_TOL = 1e-9  # m; SPEC §2.3 invariant
MAX_IMPULSE = 2.0  # N·s (≈ 12 m/s cue ball): above this a stroke is absurd
MAX_OFFSET = 0.7  # hit offset radius, units of R; beyond it the cue miscues


@dataclass(frozen=True)
class Stroke:
    """A cue stroke: direction ``angle`` (rad from +x), ``impulse`` (N·s), hit offsets
    ``side`` (a, right of centre > 0) and ``top`` (b, above centre > 0) in units of R."""

    angle: float
    impulse: float
    side: float = 0.0
    top: float = 0.0

    def __post_init__(self) -> None:
        validate_stroke_values(self.angle, self.impulse, self.side, self.top)

    def as_array(self) -> np.ndarray:
        return np.array([self.angle, self.impulse, self.side, self.top], dtype=np.float64)


def validate_stroke_values(angle: float, impulse: float, side: float, top: float, where: str = "stroke") -> None:
    for name, value in (("angle", angle), ("impulse", impulse), ("side", side), ("top", top)):
        if not math.isfinite(value):
            raise ValueError(f"{where}.{name} must be finite, got {value!r}")
    if not 0.0 < impulse <= MAX_IMPULSE:
        raise ValueError(f"{where}.impulse must lie in (0, {MAX_IMPULSE}] N·s, got {impulse!r}")
    if math.hypot(side, top) > MAX_OFFSET:
        raise ValueError(f"{where}: hit offset (side={side}, top={top}) exceeds {MAX_OFFSET} R (miscue)")


def validate_strokes(strokes: np.ndarray) -> np.ndarray:
    """Check a (K, 4) stroke array [angle, impulse, side, top]; returns it as float64."""
    arr = np.ascontiguousarray(strokes, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ValueError(f"strokes must have shape (K, 4) [angle, impulse, side, top], got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    bad |= ~((arr[:, 1] > 0) & (arr[:, 1] <= MAX_IMPULSE))
    bad |= np.hypot(arr[:, 2], arr[:, 3]) > MAX_OFFSET
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        validate_stroke_values(*arr[k], where=f"strokes[{k}]")
    return arr


@dataclass(frozen=True, eq=False)
class TableState:
    """Ball positions at rest: ``positions[16, 2]`` in metres, NaN for balls off the table."""

    positions: np.ndarray

    def __post_init__(self) -> None:
        arr = np.array(self.positions, dtype=np.float64)
        if arr.shape != (N_BALLS, 2):
            raise ValueError(f"positions must have shape (16, 2), got {arr.shape}")
        arr.setflags(write=False)
        object.__setattr__(self, "positions", arr)

    @classmethod
    def from_positions(cls, balls: Mapping[int, tuple[float, float]]) -> TableState:
        arr = np.full((N_BALLS, 2), np.nan)
        for key, xy in balls.items():
            ball = int(key)
            if ball != key or not 0 <= ball < N_BALLS:
                raise ValueError(f"unknown ball id {key!r}: ids are 0 (cue) to 15")
            x, y = xy
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"ball {ball}: position ({x}, {y}) is not finite")
            arr[ball] = (x, y)
        return cls(arr)

    @property
    def on_table(self) -> np.ndarray:
        """Ids of the balls on the table."""
        return np.flatnonzero(~np.isnan(self.positions[:, 0]))

    def has(self, ball: int) -> bool:
        return not math.isnan(self.positions[ball, 0])

    def to_dict(self) -> dict[int, tuple[float, float]]:
        return {int(b): (float(self.positions[b, 0]), float(self.positions[b, 1])) for b in self.on_table}

    def with_ball(self, ball: int, xy: tuple[float, float] | None) -> TableState:
        arr = self.positions.copy()
        arr[ball] = (np.nan, np.nan) if xy is None else xy
        return TableState(arr)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TableState) and np.array_equal(self.positions, other.positions, equal_nan=True)

    def __hash__(self) -> int:
        return hash(np.nan_to_num(self.positions, nan=-1.0).tobytes())


def validate_state(table: Table, state: TableState, params: Params = DEFAULT_PARAMS, need_cue: bool = True) -> None:
    """Raise ValueError naming the first ball that is off the table, in a pocket, in a
    jaw, or overlapping another ball (more than 1e-9 m)."""
    pos = state.positions
    R = params.radius
    geo = table.geometry(R)
    partial = np.isnan(pos[:, 0]) != np.isnan(pos[:, 1])
    if partial.any():
        raise ValueError(f"ball {int(np.flatnonzero(partial)[0])}: position has one NaN coordinate")
    if np.isinf(pos).any():
        raise ValueError(f"ball {int(np.flatnonzero(np.isinf(pos).any(axis=1))[0])}: position is infinite")
    if need_cue and not state.has(CUE):
        raise ValueError("ball 0 (the cue ball) must be on the table")
    ids = state.on_table
    for b in ids:
        x, y = pos[b]
        depth = outside_depth(x, y, R, geo.length, geo.width, geo.cushions, geo.jaws, geo.mouths)
        if depth > OVERLAP_TOL:
            raise ValueError(f"ball {b}: position ({x:.4f}, {y:.4f}) is outside the cushions by {depth:.4g} m")
        d = np.hypot(geo.pockets[:, 0] - x, geo.pockets[:, 1] - y)
        if (d < geo.pockets[:, 2]).any():
            p = int(np.argmin(d - geo.pockets[:, 2]))
            raise ValueError(f"ball {b}: position ({x:.4f}, {y:.4f}) lies inside pocket {p}")
        if not (0.0 <= x <= geo.length and 0.0 <= y <= geo.width):
            # In a pocket's mouth (outside_depth allows its jaw-gap disc) but behind the line
            # of its jaw centres, outside the pocket: nothing bounds a ball there.
            mouth = geo.mouths[:, :2]
            inward = mouth - geo.pockets[:, :2]
            behind = np.einsum("ij,ij->i", np.array([x, y]) - mouth, -inward) / np.maximum(
                np.hypot(inward[:, 0], inward[:, 1]), 1e-300)
            near = np.hypot(mouth[:, 0] - x, mouth[:, 1] - y) <= geo.mouths[:, 2]
            if (near & (behind > OVERLAP_TOL)).any():
                p = int(np.flatnonzero(near & (behind > OVERLAP_TOL))[0])
                raise ValueError(f"ball {b}: position ({x:.4f}, {y:.4f}) lies behind the jaws of pocket {p} "
                                 "(a ball stands on the table side of a pocket's jaw line)")
    if len(ids) > 1:
        p = pos[ids]
        gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
        np.fill_diagonal(gap, np.inf)
        k = np.unravel_index(np.argmin(gap), gap.shape)
        if gap[k] < 2 * R - OVERLAP_TOL:
            a, b = sorted((int(ids[k[0]]), int(ids[k[1]])))
            raise ValueError(f"balls {a} and {b} overlap by {2 * R - gap[k]:.4g} m")

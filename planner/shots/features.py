"""Features of a stroke beyond its geometry d1, d2, θc (SPEC §7.4): what a real player's
pot chance may depend on, computed from the table, the cue ball and the stroke — the one
implementation every consumer uses (the personas' ground truth, the planner's nodes, the
stroke records, the fit, the service's observations).  Vectorised: every argument is one
row per stroke.

- ``cue_back``: the distance from the cue ball centre back along the stroke line (along
  −θ, θ the stroke angle) to the nose-line rectangle [0, L] × [0, W].  The player stands
  there, behind the cue on its line (as the robot does, SPEC §6), so this is both the room
  behind the ball (small: the bridge on the rail, an elevated cue) and the player's reach
  (large: leaning across the table, past ~0.7 m a mechanical bridge).
- ``cue_rail``: the cue ball centre's distance to the nearest cushion nose line.
- ``d1``, ``d2``, ``cut``: the shot's cue–object and object–pocket distances (m) and cut
  angle θc (rad), as ``planner.shots.candidates`` gives them.
- ``object_rail``: the object ball centre's distance to the nearest cushion nose line
  (R: frozen on the rail).
- ``side_pocket``: 1 for a side pocket (1, 4), 0 for a corner.
- ``approach``: the angle (rad) between the object ball's path to the pocket (object ball
  → jaw-gap midpoint) and the pocket's axis (jaw-gap midpoint → pocket centre): 0 straight
  in; a side pocket taken at an angle shows it large.
- ``speed``: the cue ball's speed off the tip, impulse / mass (m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from physics import DEFAULT_PARAMS, Params, Table
from planner.shots.candidates import candidate_shots, pocket_outward

SIDE_POCKETS = (1, 4)
#: The features' names, the columns of ``StrokeFeatures`` (besides the cue ball's position).
FEATURES = ("cue_back", "cue_rail", "d1", "d2", "cut", "object_rail", "side_pocket", "approach", "speed")


@dataclass(frozen=True)
class StrokeFeatures:
    """One row per stroke; every column (n,) float64 (``side_pocket`` 0/1), ``cue_xy`` (n, 2)."""

    cue_xy: np.ndarray
    cue_back: np.ndarray
    cue_rail: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    cut: np.ndarray
    object_rail: np.ndarray
    side_pocket: np.ndarray
    approach: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return int(self.cue_back.shape[0])

    def column(self, name: str) -> np.ndarray:
        if name not in FEATURES:
            raise ValueError(f"unknown stroke feature {name!r}; the features are {FEATURES}")
        return getattr(self, name)

    def take(self, rows) -> StrokeFeatures:
        return StrokeFeatures(*(getattr(self, f.name)[rows] for f in fields(self)))

    def row(self, i: int) -> dict[str, float]:
        """Stroke ``i``'s features by name (SI units, radians)."""
        return {name: float(getattr(self, name)[i]) for name in FEATURES}

    @classmethod
    def from_rows(cls, cue_xy, rows: list[dict[str, float]]) -> StrokeFeatures:
        """The features of ``row`` dicts (every name of ``FEATURES``), cue balls (n, 2)."""
        cue = np.asarray(cue_xy, dtype=np.float64).reshape(-1, 2)
        cols = {name: np.array([r[name] for r in rows], dtype=np.float64) for name in FEATURES}
        return cls(cue, **cols)

    @classmethod
    def concat(cls, parts: list[StrokeFeatures]) -> StrokeFeatures:
        return cls(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)))


def cushion_gap(table: Table, xy) -> np.ndarray:
    """(n,) the distance of each point (n, 2) to the nearest cushion nose line (negative
    outside the nose-line rectangle)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    x, y = xy[:, 0], xy[:, 1]
    return np.minimum(np.minimum(x, table.length - x), np.minimum(y, table.width - y))


def distance_behind(table: Table, cue_xy, angle) -> np.ndarray:
    """(n,) the distance from each cue ball (n, 2) back along −angle (n,) to the nose-line
    rectangle (0 for a cue ball on or beyond it)."""
    cue = np.asarray(cue_xy, dtype=np.float64).reshape(-1, 2)
    back = np.asarray(angle, dtype=np.float64) + math.pi
    dx, dy = np.cos(back), np.sin(back)
    x = np.clip(cue[:, 0], 0.0, table.length)
    y = np.clip(cue[:, 1], 0.0, table.width)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, (table.length - x) / dx, np.where(dx < 0, -x / dx, np.inf))
        ty = np.where(dy > 0, (table.width - y) / dy, np.where(dy < 0, -y / dy, np.inf))
    return np.minimum(tx, ty)


def approach_angle(table: Table, object_xy, pocket, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """(n,) the angle (rad) between the path object ball → jaw-gap midpoint of ``pocket``
    and the pocket's axis (into the pocket)."""
    obj = np.asarray(object_xy, dtype=np.float64).reshape(-1, 2)
    pocket = np.asarray(pocket, dtype=np.int64)
    mouths = table.geometry(params.radius).mouths[:, :2]
    axis = pocket_outward(table, params.radius)[pocket]
    path = mouths[pocket] - obj
    norm = np.hypot(path[:, 0], path[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.einsum("ij,ij->i", path, axis) / norm
    return np.arccos(np.clip(np.where(norm > 0, cos, 1.0), -1.0, 1.0))


def stroke_features(
    table: Table, cue_xy, angle, impulse, object_xy, pocket, d1, d2, cut, params: Params = DEFAULT_PARAMS,
) -> StrokeFeatures:
    """The features of n strokes: cue balls (n, 2), stroke angles (n,) rad, impulses (n,)
    N·s, object balls (n, 2), pockets (n,), and the shots' d1, d2, θc (n,)."""
    cue = np.asarray(cue_xy, dtype=np.float64).reshape(-1, 2)
    n = len(cue)

    def col(v) -> np.ndarray:
        a = np.broadcast_to(np.asarray(v, dtype=np.float64), (n,))
        return np.array(a)

    pocket = np.broadcast_to(np.asarray(pocket, dtype=np.int64), (n,))
    obj = np.broadcast_to(np.asarray(object_xy, dtype=np.float64).reshape(-1, 2), (n, 2))
    return StrokeFeatures(
        cue_xy=cue.copy(),
        cue_back=distance_behind(table, cue, col(angle)),
        cue_rail=cushion_gap(table, cue),
        d1=col(d1), d2=col(d2), cut=col(cut),
        object_rail=cushion_gap(table, obj),
        side_pocket=np.isin(pocket, SIDE_POCKETS).astype(np.float64),
        approach=approach_angle(table, obj, pocket, params),
        speed=col(impulse) / params.mass,
    )


def shot_features(table: Table, cands, rows, angle, impulse, params: Params = DEFAULT_PARAMS) -> StrokeFeatures:
    """The features of the strokes that play rows ``rows`` of ``ShotCandidates`` ``cands``
    at stroke angles ``angle`` and impulses ``impulse`` (each broadcast to the rows)."""
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    return stroke_features(table, cands.cue_xy[rows], angle, impulse, cands.object_xy[rows], cands.pocket[rows],
                           cands.d1[rows], cands.d2[rows], cands.cut_angle[rows], params)


def played_shot_features(table: Table, state, ball: int, pocket: int, angle: float, impulse: float,
                         params: Params = DEFAULT_PARAMS) -> StrokeFeatures | None:
    """The features of one stroke played at ``state`` (``TableState``, cue ball on the table)
    as a direct pot of ``ball`` into ``pocket``: the shot's d1, d2, θc are its ghost-ball
    geometry (``candidate_shots``); None when the pot has none (the ball not on the table,
    or no finite geometry)."""
    if not state.has(ball):
        return None
    cands = candidate_shots(table, state, [ball], params)
    rows = np.flatnonzero((cands.pocket == pocket) & (cands.via < 0))
    if len(rows) == 0:
        return None
    f = shot_features(table, cands, rows[:1], angle, impulse, params)
    if not all(np.isfinite(f.column(name)).all() for name in FEATURES):
        return None
    return f

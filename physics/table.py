"""Table geometry: playing surface, cushion segments, jaw arcs and pockets (SPEC §1, §2.1).

Frame: origin at a corner of the playing surface (cushion noses), x along the length,
y along the width.  Pockets are numbered counter-clockwise from the origin corner:
0 (0, 0) corner, 1 bottom side, 2 (L, 0) corner, 3 (L, W) corner, 4 top side, 5 (0, W).

Each cushion is a straight nose line between two jaw points; every jaw point carries a
small circular arc of radius ``jaw_radius`` tangent to the nose line (the jaw tip a ball
can hit).  A pocket is a circle placed so that every ball centre passing between two jaw
tips enters it: its centre lies ``pocket_setback`` × gap behind the gap between the jaw
circles, its radius reaches both ends of that gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PRESETS: dict[str, tuple[float, float]] = {
    "7ft": (1.9812, 0.9906),
    "8ft": (2.2352, 1.1176),
    "9ft": (2.54, 1.27),
}
DEFAULT_PRESET = "8ft"  # SPEC §2.1 decision

# Cushion segment columns: axis (0: nose line x = c, 1: nose line y = c), nose coordinate c,
# extent lo..hi along the other axis, inward sign (+1: table lies on the side of larger coordinate).
SEG_AXIS, SEG_NOSE, SEG_LO, SEG_HI, SEG_SIGN = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class TableGeometry:
    """Flat arrays the kernels take (all metres)."""

    length: float
    width: float
    cushions: np.ndarray  # (6, 5) see SEG_* columns
    jaws: np.ndarray  # (12, 3) centre x, centre y, arc radius
    pockets: np.ndarray  # (6, 3) centre x, centre y, radius
    mouths: np.ndarray  # (6, 3) midpoint x, y of the jaw gap, half the jaw-centre distance


@dataclass(frozen=True)
class Table:
    """A pool table; build one with ``Table.preset``. Lengths in metres."""

    name: str
    length: float
    width: float
    corner_mouth: float = 0.116
    side_mouth: float = 0.130
    jaw_radius: float = 0.007
    pocket_setback: float = 1.0
    _cache: dict = field(default_factory=dict, compare=False, repr=False, hash=False)

    def __post_init__(self) -> None:
        for name in ("length", "width", "corner_mouth", "side_mouth", "jaw_radius"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"Table.{name} must be a positive finite length, got {value!r}")
        if self.width >= self.length:
            raise ValueError("Table.width must be smaller than Table.length")

    def __getstate__(self) -> dict:
        """Pickled without the geometry cache: it is rebuilt where it is used (a copy
        unpickled from Ray's object store would hold read-only arrays, for which numba
        compiles every kernel a second time)."""
        return {**self.__dict__, "_cache": {}}

    @classmethod
    def preset(cls, name: str = DEFAULT_PRESET) -> Table:
        if name not in PRESETS:
            raise ValueError(f"unknown table preset {name!r}; choose one of {sorted(PRESETS)}")
        length, width = PRESETS[name]
        return cls(name=name, length=length, width=width)

    @property
    def head_string_x(self) -> float:
        """The break is played from behind this line (x ≤ L/4)."""
        return self.length / 4

    @property
    def foot_spot(self) -> tuple[float, float]:
        return (0.75 * self.length, 0.5 * self.width)

    def pocket_centres(self, radius: float) -> np.ndarray:
        return self.geometry(radius).pockets[:, :2].copy()

    def geometry(self, radius: float) -> TableGeometry:
        """Kernel arrays for balls of the given radius (cached per radius)."""
        if radius not in self._cache:
            self._cache[radius] = _build_geometry(self, radius)
        return self._cache[radius]

    def to_dict(self) -> dict:
        return {"name": self.name, "length": self.length, "width": self.width}


def _build_geometry(t: Table, radius: float) -> TableGeometry:
    L, W, rho = t.length, t.width, t.jaw_radius
    sc = t.corner_mouth / math.sqrt(2.0)  # corner jaw points lie sc from the corner on each rail
    ss = t.side_mouth / 2.0
    cushions = np.array(
        [
            [1, 0.0, sc, L / 2 - ss, +1],  # bottom rail, left of the side pocket
            [1, 0.0, L / 2 + ss, L - sc, +1],  # bottom rail, right
            [0, L, sc, W - sc, -1],  # right short rail
            [1, W, L / 2 + ss, L - sc, -1],  # top rail, right
            [1, W, sc, L / 2 - ss, -1],  # top rail, left
            [0, 0.0, sc, W - sc, +1],  # left short rail
        ],
        dtype=np.float64,
    )
    jaws = np.empty((12, 3))
    for s in range(6):
        axis, nose, lo, hi, sign = cushions[s]
        for e, along in enumerate((lo, hi)):
            # Centre sits rho behind the nose line so the arc is tangent to it at the jaw point.
            behind = nose - sign * rho
            cx, cy = (along, behind) if axis == 1 else (behind, along)
            jaws[2 * s + e] = (cx, cy, rho)
    # Jaw circles bounding each pocket's gap: (jaw index a, jaw index b, outward direction).
    gaps = [
        (0, 10, (-1.0, -1.0)),  # pocket 0: bottom-left rail start, left rail start
        (1, 2, (0.0, -1.0)),  # pocket 1: bottom side
        (3, 4, (1.0, -1.0)),  # pocket 2: bottom-right rail end, right rail start
        (5, 7, (1.0, 1.0)),  # pocket 3: right rail end, top-right rail end
        (6, 9, (0.0, 1.0)),  # pocket 4: top side
        (8, 11, (-1.0, 1.0)),  # pocket 5: top-left rail start, left rail end
    ]
    pockets = np.empty((6, 3))
    mouths = np.empty((6, 3))
    for p, (a, b, out) in enumerate(gaps):
        ja, jb = jaws[a, :2], jaws[b, :2]
        mid = 0.5 * (ja + jb)
        half = 0.5 * float(np.hypot(*(ja - jb)))
        gap = half - (radius + rho)
        if gap <= 0:
            raise ValueError(f"pocket {p} mouth is too narrow for balls of radius {radius}")
        o = np.array(out) / np.hypot(*out)
        setback = t.pocket_setback * gap
        centre = mid + setback * o
        pockets[p] = (centre[0], centre[1], math.hypot(gap, setback))
        mouths[p] = (mid[0], mid[1], half)
    return TableGeometry(L, W, cushions, jaws, pockets, mouths)

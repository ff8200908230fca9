"""From detections to a table state: the state file's shape (``GameState.to_dict``:
``{"table": "8ft", "balls": {"0": [x, y], ...}}``, metres in the table frame) with each
ball's confidence alongside, and the balls whose identity is ambiguous listed apart —
never placed under a guessed id."""

from __future__ import annotations

from typing import Any

import numpy as np

from physics import Table, outside_depth

from .detect import MIN_CONFIDENCE, Detections
from .scene import R

SETTLE_MAX = 0.003  # m: a measured ball this close to legal is moved there; farther stays
CLEARANCE = 5e-6  # m left between settled balls: more than the state file's rounding (1e-6 m) can take back
SETTLE_ROUNDS = 500  # a frozen cluster pushed apart pair by pair takes many rounds; most tables none


def settle(xy: np.ndarray, table: Table) -> np.ndarray:
    """(K, 2) positions moved by at most ``SETTLE_MAX`` so that no two overlap and none
    lies beyond a cushion or inside a pocket's circle (frozen balls measured a fraction of a millimetre too close,
    a ball in the jaws a fraction too deep): pairs pushed apart along their line, balls
    pushed back along the outside depth's gradient."""
    out = np.array(xy, dtype=np.float64).reshape(-1, 2)
    geo = table.geometry(R)
    gap = 2 * R + CLEARANCE
    for _ in range(SETTLE_ROUNDS):
        moved = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                d = out[j] - out[i]
                n = float(np.hypot(*d))
                if 2 * R - SETTLE_MAX < n < gap and n > 0:
                    push = 0.5 * (gap - n) * d / n
                    out[i] -= push
                    out[j] += push
                    moved = True
        for i in range(len(out)):
            depth = outside_depth(out[i, 0], out[i, 1], R, geo.length, geo.width, geo.cushions, geo.jaws, geo.mouths)
            if 0 < depth < SETTLE_MAX:
                h = 1e-6
                g = np.array([
                    outside_depth(out[i, 0] + h, out[i, 1], R, geo.length, geo.width, geo.cushions, geo.jaws, geo.mouths),
                    outside_depth(out[i, 0], out[i, 1] + h, R, geo.length, geo.width, geo.cushions, geo.jaws, geo.mouths),
                ]) - depth
                norm = float(np.hypot(*g))
                if norm > 0:
                    out[i] -= (depth + CLEARANCE) * (g / norm) * (h / norm)
                    moved = True
            d = np.hypot(geo.pockets[:, 0] - out[i, 0], geo.pockets[:, 1] - out[i, 1])
            p = int(np.argmin(d - geo.pockets[:, 2]))
            if 0 < geo.pockets[p, 2] - d[p] < SETTLE_MAX and d[p] > 0:
                away = (out[i] - geo.pockets[p, :2]) / d[p]
                out[i] = geo.pockets[p, :2] + away * (geo.pockets[p, 2] + CLEARANCE)
                moved = True
        if not moved:
            break
    return out


def state_dict(det: Detections, table: Table, min_confidence: float = MIN_CONFIDENCE) -> dict[str, Any]:
    """The state file of the certain balls, their ``confidence``, the ``ambiguous`` ones
    (position and the ids they may be, most likely first), and the lift ``method``."""
    xy = settle(det.xy, table)
    certain = det.certain(min_confidence)
    balls, confidence, ambiguous = {}, {}, []
    for k in np.argsort(det.ids, kind="stable"):
        if certain[k]:
            balls[str(int(det.ids[k]))] = [round(float(v), 6) for v in xy[k]]
            confidence[str(int(det.ids[k]))] = round(float(det.confidence[k]), 4)
    for k in np.flatnonzero(~certain):
        order = np.argsort(-det.posterior[k])[:3]
        ambiguous.append({
            "xy": [round(float(v), 6) for v in xy[k]],
            "candidates": {str(int(b)): round(float(det.posterior[k, b]), 4) for b in order if det.posterior[k, b] > 0.01},
        })
    return {"table": table.name, "balls": balls, "confidence": confidence, "ambiguous": ambiguous,
            "method": det.method}

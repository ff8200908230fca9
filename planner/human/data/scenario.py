"""A shot scenario as the human data files record it — d1, d2, θc and, where measured, the
AAD — with its strict field reader and its writer."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from planner.human.data.jsonl import (
    MAX_DISTANCE,
    MIN_D1,
    Where,
    angle,
    number,
)


@dataclass(frozen=True)
class Scenario:
    """One shot as a participant sees it: d1 cue–object, d2 object–pocket (m), θc cut angle
    (rad, in [0, π/2)), aad the allowed angular deviation θu − θl (rad) when known."""

    d1: float
    d2: float
    theta_c: float
    aad: float | None = None
    id: str | None = None
SCENARIO_FIELDS = ("d1", "d2", "theta_c", "theta_c_deg", "aad", "aad_deg")


def read_scenario(where: Where, obj: Mapping[str, Any], prefix: str = "", sid: str | None = None) -> Scenario:
    d1 = number(where, obj, "d1", prefix)
    d2 = number(where, obj, "d2", prefix)
    for key, value, low in (("d1", d1, MIN_D1), ("d2", d2, 0.0)):
        if not low < value <= MAX_DISTANCE:
            raise where.error(prefix + key, f"distance must be in ({low:.4g}, {MAX_DISTANCE:.4g}] m, got {value}")
    theta = angle(where, obj, "theta_c", prefix, required=True)
    if not 0.0 <= theta < math.pi / 2:
        name = prefix + ("theta_c" if "theta_c" in obj else "theta_c_deg")
        raise where.error(name, f"cut angle must be in [0, 90) degrees, got {math.degrees(theta):.6g} degrees")
    aad = angle(where, obj, "aad", prefix, required=False)
    if aad is not None and not 0.0 <= aad < math.pi:
        name = prefix + ("aad" if "aad" in obj else "aad_deg")
        raise where.error(name, f"allowed angular deviation must be in [0, 180) degrees, got {math.degrees(aad):.6g}")
    return Scenario(d1=d1, d2=d2, theta_c=theta, aad=aad, id=sid)


def scenario_dict(s: Scenario, with_id: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {"id": s.id} if with_id else {}
    out |= {"d1": s.d1, "d2": s.d2, "theta_c_deg": math.degrees(s.theta_c)}
    if s.aad is not None:
        out["aad_deg"] = math.degrees(s.aad)
    return out

"""Strict reading and writing of JSON-lines data files: every problem is a ``ValueError``
naming ``"<file>:<line>: field '<field>': <problem>"``; the shared field readers and limits
of the human data files."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from physics import DEFAULT_PARAMS, Table
from planner.game.state import Group

N_POCKETS = 6
GROUPS = {g.name.lower(): g for g in Group}  # the wire names of the groups
MAX_DISTANCE = math.hypot(Table.preset("9ft").length, Table.preset("9ft").width)
#: Centres of two balls are never closer than this, m.
MIN_D1 = 2.0 * DEFAULT_PARAMS.radius


class Where:
    """File and line of the record being read, to name them in errors."""

    def __init__(self, path: str, line: int) -> None:
        self.path, self.line = path, line

    def error(self, fieldname: str, problem: str) -> ValueError:
        return ValueError(f"{self.path}:{self.line}: field '{fieldname}': {problem}")


def reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} is not allowed")


def read_jsonl(path: str | Path) -> list[tuple[Where, dict[str, Any]]]:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{p}:0: field '(file)': no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{p}:0: field '(file)': cannot read ({err})") from None
    records = []
    for n, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        where = Where(str(p), n)
        try:
            obj = json.loads(raw, parse_constant=reject_constant)
        except json.JSONDecodeError as err:
            raise where.error("(json)", f"malformed JSON at column {err.colno}: {err.msg}") from None
        except ValueError as err:
            raise where.error("(json)", str(err)) from None
        if not isinstance(obj, dict):
            raise where.error("(json)", f"expected a JSON object, got {type(obj).__name__}")
        records.append((where, obj))
    if not records:
        raise ValueError(f"{p}:1: field '(file)': empty file, expected one JSON object per line")
    return records


def check_keys(where: Where, obj: Mapping[str, Any], allowed: Iterable[str], prefix: str = "") -> None:
    allowed = set(allowed)
    for key in obj:
        if key not in allowed:
            raise where.error(prefix + key, f"unknown field (allowed: {', '.join(sorted(allowed))})")


def number(where: Where, obj: Mapping[str, Any], key: str, prefix: str = "") -> float:
    name = prefix + key
    if key not in obj:
        raise where.error(name, "missing")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(name, f"must be a number, got {json.dumps(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise where.error(name, f"must be finite, got {value}")
    return value


def text(where: Where, obj: Mapping[str, Any], key: str, prefix: str = "", required: bool = True) -> str | None:
    name = prefix + key
    if key not in obj:
        if required:
            raise where.error(name, "missing")
        return None
    value = obj[key]
    if not isinstance(value, str) or not value.strip():
        raise where.error(name, f"must be a non-empty string, got {json.dumps(value)}")
    return value


def angle(where: Where, obj: Mapping[str, Any], key: str, prefix: str, required: bool) -> float | None:
    """Read ``key`` (radians) or ``key_deg`` (degrees), exactly one."""
    deg_key = key + "_deg"
    has_rad, has_deg = key in obj, deg_key in obj
    if has_rad and has_deg:
        raise where.error(prefix + deg_key, f"give '{prefix}{key}' (radians) or '{prefix}{deg_key}' (degrees), not both")
    if not (has_rad or has_deg):
        if required:
            raise where.error(prefix + key, f"missing (give '{prefix}{key}' in radians or '{prefix}{deg_key}' in degrees)")
        return None
    if has_rad:
        return number(where, obj, key, prefix)
    return math.radians(number(where, obj, deg_key, prefix))


def write_lines(path: str | Path, rows: Iterable[dict[str, Any]]) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("".join(json.dumps(r, allow_nan=False) + "\n" for r in rows), encoding="utf-8")
    return p

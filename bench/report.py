"""How a benchmark prints its figures: one JSON object with the configuration that
produced them — every command-line option (defaults included) and the objects the run
built (``PlanConfig``s and the like, by their ``to_dict``) — so a figure in
bench/RESULTS.md can be traced to exactly what ran."""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
from pathlib import Path
from typing import Any


def jsonable(value: Any) -> Any:
    """``value`` as JSON: ``to_dict()`` where it has one, dataclasses field by field,
    paths as text, containers element-wise."""
    if hasattr(value, "to_dict"):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: jsonable(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def emit(results: dict, args: argparse.Namespace | None = None, indent: int | None = 2, **used: Any) -> None:
    """Print ``results`` with ``config``: ``args`` (all options) and ``used`` (what was built
    from them), and the machine."""
    config = {"args": jsonable(vars(args)) if args is not None else None, **{k: jsonable(v) for k, v in used.items()}}
    machine = {"python": platform.python_version(), "machine": platform.machine()}
    print(json.dumps({**results, "config": config, "machine": results.get("machine", machine)}, indent=indent))

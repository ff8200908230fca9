"""The paper's evaluation in simulation (SPEC §10; paper §VI, Figs. 6, 7, 8, 10), and two
studies beyond it.

Game studies put the robot planner (player 0) against an opponent for N games per arm.
Game i of every arm is played on the rack of seed ``seed + i // 2`` with player ``i % 2``
breaking (half the games with each starting player, as the paper's "1200 games evaluated
twice"), and the game's execution noise and decision seeds are keyed by that seed: the arms
are paired, game i of arm A and of arm B differ only by the arm.

- ``fig7``: the human decision model in the planner (opponent mode ``minimax``: human
  leaves and nodes judged by Ph = fp(κh)) against none (``rational``: Ps (11) with the
  human's σθ), for each of the kinematic runs without repositioning / with repositioning /
  without constraints; robot depth ``depth`` (default 1).
- ``fig7p``: Fig. 7 per persona (issue 27): against persona ``opponent`` (a planted
  weakness, ``planner.human.personas``), with the reach and repositioning, the robot
  believing the feature model fitted to the persona's strokes, the geometric model fitted
  to the same strokes, or the persona's truth (all ``minimax``).
- ``fig8``: planning depths 0 … ``max_depth`` for the runs ``deceived`` (the planner ignores
  the robot's reach, execution enforces it) and ``without-repositioning`` (the planner
  knows it); human model on.
- ``fig10``: share of successful robot strokes (a pot without a foul) at depth 0 and depth
  ``max_depth``, human model on, run ``with-repositioning`` (the paper's robot).
- ``greedy``: the planner head to head with the ``Greedy`` baseline (same skill, no
  reach limits), and both against the model human.
- ``modes``: the ``minimax`` against the ``predictive`` opponent mode at depth
  ``max_depth`` (below depth 2 no human node is expanded and the two are the same plan).
- ``fig6``: N random table states (a rack broken and 0–3 random legal strokes); the
  robot's decision at depths 0, 1, … ``max_depth``; once ignoring (``without-constraints``,
  ``rational``) and once including (``without-repositioning``, ``minimax``) the robot's
  reach and the human model.  Agreement is counted on the chosen shot (kind, target ball,
  pocket, ball-in-hand spot; the intensity is ignored as at depth 0 it is arbitrary) and
  on the exact stroke.

``PlanCost`` scales the tree (samples, candidates, intensities, …) for every arm alike;
the defaults are ``PlanConfig``'s (about 300 simulations per node).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from planner.experiments.game_studies import GAME_STUDIES, GameStudy
from planner.experiments.options import StudyOptions
from planner.experiments.runner import code_stamp, run_tasks
from planner.experiments.state_studies import StateStudy

STUDIES: dict[str, GameStudy | StateStudy] = {"fig6": StateStudy(), **GAME_STUDIES}


def study(name: str) -> GameStudy | StateStudy:
    if name not in STUDIES:
        raise ValueError(f"study must be one of {sorted(STUDIES)}, got {name!r}")
    return STUDIES[name]


CHECKPOINT = "checkpoint.jsonl"


def run_study(
    name: str,
    options: StudyOptions,
    out_dir: str | Path,
    backend_factory: Callable,
    jobs: int = 1,
    resume: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
    backend=None,
    plot: bool = True,
) -> dict:
    """Run (or continue, ``resume``) study ``name``; write ``<out_dir>/<name>/``
    checkpoint.jsonl, summary.json and <name>.png; return the summary.

    The summary's "complete" says whether every task finished (False after
    ``stop_after``); "run" holds this invocation's wall time and task count, apart from
    the results, which depend only on the options.
    """
    spec = study(name)
    if name == "fig10" and options.max_depth < 1:
        raise ValueError("fig10 compares depth 0 with --max-depth, which must be ≥ 1")
    folder = Path(out_dir) / name
    checkpoint = folder / CHECKPOINT
    if checkpoint.exists() and not resume:
        raise ValueError(f"{checkpoint} exists: pass --resume to continue that study, or choose another --out")
    tasks = spec.tasks(options)
    code = code_stamp()
    report = run_tasks(tasks, checkpoint, backend_factory, jobs=jobs, label=name, progress=progress, code=code,
                       stop_after=stop_after, backend=backend)
    summary = spec.summarise(report.rows, options)
    summary["code"] = code
    summary["complete"] = report.complete
    summary["tasks"] = {"total": len(tasks), "finished": len(report.rows), "failed": len(report.errors)}
    summary["errors"] = report.errors
    summary["run"] = {"new_tasks": report.new, "wall_seconds": report.seconds, "jobs": jobs, **timing(report.rows)}
    if plot:
        from planner.experiments.plots import plot_summary

        summary["figure"] = plot_summary(summary, folder / f"{name}.png").name
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def timing(rows: dict[str, dict]) -> dict:
    """Seconds the finished tasks took where they ran (all runs of a resumed study): the
    total, per task and per group (arm or scenario), and for fig6 per depth."""
    def seconds(row: dict) -> float:
        return sum(d["seconds"] for d in row["decisions"]) if "decisions" in row else row["seconds"]

    total = sum(seconds(r) for r in rows.values())
    groups: dict[str, list[float]] = {}
    for r in rows.values():
        groups.setdefault(r["group"], []).append(seconds(r))
    out = {"task_seconds_total": total,
           "tasks_per_minute_per_process": 60 * len(rows) / total if total else None,
           "seconds_per_task": {g: float(np.mean(v)) for g, v in groups.items()}}
    deep = [r["decisions"] for r in rows.values() if "decisions" in r]
    if deep:
        out["seconds_per_depth"] = [float(np.mean([d[k]["seconds"] for d in deep])) for k in range(len(deep[0]))]
    return out


__all__ = ["CHECKPOINT", "STUDIES", "run_study", "study", "timing"]

"""Fig. 7 per persona (issue 27): the report of ``bench/run-fig7-personas.sh``'s runs.

Reads each ``<run>/<persona>/`` (the fits ``fit.json`` and ``fit-geometric.json``, the
study's ``fig7p/checkpoint.jsonl``, finished or not; ``d<depth>/fig7p/`` for a deeper run),
rebuilds the study's options as the script passes them (``--depth``, the control action set,
``--games``), checks every row's
fingerprint against them, and writes ``--out`` in the fig7h shape: every persona's arms
and comparisons (with ``persona``, ``diff``, ``p`` and the paired McNemar ``paired_p``),
``complete`` per persona, the code stamps the rows were made with, and the fitted-model
screen (``bench/weakness_screen.py --fitted``) when ``--screen`` names its JSON.  The
checkpoint is read from a copy: a running study keeps appending to it.

    python bench/fig7_personas.py [--run docs/results/fig7p-run] [--games 2400] [--depth 1]
                                  [--screen docs/results/fig7p-screen.json]
                                  [--out docs/results/fig7-personas.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
sys.path.insert(0, str(ROOT))

from planner.experiments.options import PlanCost, StudyOptions
from planner.experiments.runner import read_checkpoint
from planner.experiments.studies import STUDIES
from planner.human.fit import load_model
from planner.search import ActionSet
from services.commands.experiment import provenance
from bench.strength import config_override


#: The robot's ``PlanConfig`` defaults of ``91a18b8``, where the runs were made (the rows'
#: fingerprints carry every field; the defaults changed at ``1b561fd``).
RUN_DEFAULTS = {"node_budget": 300, "halving_samples": 3, "halving_keep": 27}
#: Games per arm of the runs that were not started with ``--games`` (never-safe's screen
#: predicted no effect, so it runs 1200 per arm, as issue 27 allows).
RUN_GAMES = {"never-safe": 1200}


def _as_run(task, robot: dict):
    """``task`` with its arm's robot config given the fields ``robot`` (as the run had them)."""
    arm = task.payload.arm
    payload = dataclasses.replace(task.payload, arm=dataclasses.replace(arm, robot=dataclasses.replace(arm.robot, **robot)))
    return dataclasses.replace(task, payload=payload)


def persona_summary(folder: Path, persona: str, games: int, depth: int = 1, robot: dict | None = None) -> dict:
    """The fig7p summary of the rows in ``folder``/fig7p/checkpoint.jsonl (depth d > 1:
    ``folder``/d<d>/fig7p/) so far; ``robot``: the robot config's fields as the run had them
    (default ``RUN_DEFAULTS``)."""
    rows_in = folder if depth == 1 else folder / f"d{depth}"
    robot = RUN_DEFAULTS if robot is None else robot
    options = StudyOptions(games=games, depth=depth, opponent=persona, cost=PlanCost(actions=ActionSet.CONTROL),
                           planner_human=load_model(folder / "fit.json"),
                           geometric_human=load_model(folder / "fit-geometric.json"))
    study = STUDIES["fig7p"]
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "checkpoint.jsonl"
        shutil.copyfile(rows_in / "fig7p" / "checkpoint.jsonl", copy)
        rows = {k: r for k, r in read_checkpoint(copy).items() if "error" not in r}
    tasks = {t.key: _as_run(t, robot) for t in study.tasks(options)}
    wrong = [k for k, r in rows.items() if k not in tasks or tasks[k].fingerprint != r["fingerprint"]]
    if wrong:
        raise ValueError(f"{folder}: {len(wrong)} rows (e.g. {wrong[0]!r}) were not made with these options: "
                         "--games or the fits differ from the run's")
    summary = study.summarise(rows, options)
    for arm in summary["arms"]:  # the arms' configs as the run had them, not today's defaults
        arm["config"].update({k: v for k, v in robot.items() if k in arm["config"]})
    summary["complete"] = len(rows) == len(tasks)
    summary["tasks"] = {"total": len(tasks), "finished": len(rows)}
    summary["code"] = sorted({r["code"] for r in rows.values()})
    return summary


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="docs/results/fig7p-run")
    ap.add_argument("--games", type=int, default=2400,
                    help="games per arm the runs were started with (but RUN_GAMES' personas: theirs)")
    ap.add_argument("--depth", type=int, default=1, help="the runs' depth (d > 1: the <persona>/d<d>/ folders)")
    ap.add_argument("--screen", help="the fitted-model screen's JSON (bench/weakness_screen.py --fitted)")
    ap.add_argument("--out", default="docs/results/fig7-personas.json")
    ap.add_argument("--run-config", nargs="*", default=None, metavar="KEY=VALUE",
                    help="the robot's PlanConfig fields as the runs had them (default: RUN_DEFAULTS, 91a18b8's)")
    args = ap.parse_args(argv)
    run = Path(args.run)
    sub = "" if args.depth == 1 else f"d{args.depth}/"
    personas = sorted(p.name for p in run.iterdir() if (p / f"{sub}fig7p" / "checkpoint.jsonl").exists())
    if not personas:
        raise SystemExit(f"{run}: no persona folder with a {sub}fig7p/checkpoint.jsonl")
    screen = json.loads(Path(args.screen).read_text())["personas"] if args.screen else {}
    robot = None if args.run_config is None else dict(config_override(item) for item in args.run_config)
    games = {p: RUN_GAMES.get(p, args.games) if robot is None else args.games for p in personas}
    per = {p: persona_summary(run / p, p, games[p], args.depth, robot) for p in personas}
    out = {
        "study": "fig7p", "depth": args.depth, "what": "Fig. 7 per persona: the robot (control, with its reach and "
                                  "repositioning) against each persona believing the feature model fitted to the "
                                  "persona's strokes, the geometric model fitted to the same strokes, or the truth",
        "arms": [a | {"persona": p} for p, s in per.items() for a in s["arms"]],
        "comparisons": [c for s in per.values() for c in s["comparisons"]],
        "complete": {p: s["complete"] for p, s in per.items()},
        "personas": {p: {"tasks": s["tasks"], "code": s["code"], "options": s["options"],
                         **({"screen": screen[p]["fitted"]} if p in screen else {})} for p, s in per.items()},
        "provenance": provenance(),
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    for c in out["comparisons"]:
        if c["primary"]:
            diff = "n/a" if c["diff"] is None else f"{100 * c['diff']:+.1f} pp"
            print(f"{c['a']} vs {c['b']}: {diff}, t-test p = {c['p']}, McNemar p = {c['paired_p']:.3g} "
                  f"({c['paired_games']} paired games)")


if __name__ == "__main__":
    main()

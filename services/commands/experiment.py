"""``robopool experiment NAME``: the paper's evaluation studies (SPEC §10) — fig6, fig7
(and fig7h, against a human-like opponent with fair arms; fig7p, per persona), fig8, fig10 — and two beyond it
(greedy, modes); see planner/experiments/studies.py.

Writes ``<out>/<NAME>/checkpoint.jsonl`` (one line per finished game or state; ``--resume``
continues from it), ``summary.json`` and ``<NAME>.png``; a progress bar goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
from functools import partial
from pathlib import Path

from planner.experiments.options import PlanCost, StudyOptions
from planner.experiments.studies import STUDIES, run_study
from planner.human.personas import PERSONAS
from planner.search import ActionSet
from services.commands.plan import add_backend_arguments, add_human_model_argument, human_model_arg


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("experiment", help="run an evaluation study (fig6, fig7, fig7h, fig7p, fig8, fig10, greedy, modes)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("name", choices=sorted(STUDIES), help="the study")
    p.add_argument("--games", type=int, default=None,
                   help="games per arm (fig6: table states); default per study: "
                        + ", ".join(f"{k} {v.default_games}" for k, v in STUDIES.items()))
    p.add_argument("--deep-games", type=int, default=None, help="games of the arms planning at depth ≥ 2")
    p.add_argument("--depth", type=int, default=1, help="the robot's depth in fig7 and greedy")
    p.add_argument("--max-depth", type=int, default=2, help="deepest search in fig6, fig8, fig10 and modes")
    p.add_argument("--seed", type=int, default=1, help="first rack seed (game i: seed + i // 2)")
    p.add_argument("--table", default="8ft")
    p.add_argument("--samples", type=int, default=PlanCost.samples, help="noisy samples per candidate")
    p.add_argument("--candidates", type=int, default=PlanCost.candidates, help="pots kept per node")
    p.add_argument("--intensities", default=",".join(f"{f:g}" for f in PlanCost.intensities),
                   help="factors of each pot's default impulse, comma-separated")
    p.add_argument("--safeties", type=int, default=PlanCost.safeties, help="safety strokes per node")
    p.add_argument("--placements", type=int, default=PlanCost.placements, help="ball-in-hand spots tried")
    p.add_argument("--actions", choices=[a.value for a in ActionSet], default=PlanCost.actions.value,
                   help="the robot's action set (the studies reproduce the paper's)")
    p.add_argument("--node-budget", type=int, default=PlanCost.node_budget,
                   help="simulations a node with few actions is raised to (0: never; default: the action set's, 300 paper / 198 control)")
    add_human_model_argument(p)  # the planner's model only: the simulated opponent stays the default
    p.add_argument("--opponent-model", metavar="MODEL",
                   help="fig7h: the human-like opponent's ground truth, a model.json (default: the paper's player one)")
    p.add_argument("--rational-sigma-deg", type=float, default=None, metavar="DEG",
                   help="fig7h: the no-human-model arm's constant σθ of the human, degrees (default: the "
                        "baseline_fit of --human-model's model.json, fitted to the same strokes)")
    p.add_argument("--geometric-model", metavar="MODEL",
                   help="fig7p: the geometric arm's model.json, fitted to the persona's strokes without features "
                        "(robopool fit --no-features; default: --human-model without its weaknesses)")
    p.add_argument("--opponent", choices=("model-human", *PERSONAS), default="model-human",
                   help="modes, fig7p: whom the robot plays (human-like or another persona: --opponent-model is its "
                        "truth's base; fig7p default rail-shy)")
    p.add_argument("--arms", help="run only these arms of a game study, comma-separated (names as in summary.json)")
    p.add_argument("--out", default="results", help="results folder (the study writes <out>/<name>/)")
    p.add_argument("--resume", action="store_true", help="continue the study's checkpoint in --out")
    p.add_argument("--jobs", type=int, default=1, help="processes playing games in parallel (same results)")
    p.add_argument("--stop-after", type=int, default=None, help="stop after this many new games/states")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.add_argument("--json", action="store_true", help="print the summary JSON to stdout")
    p.add_argument("--markdown", action="store_true", help="print the result tables as Markdown (docs/RESULTS.md)")
    add_backend_arguments(p)
    p.set_defaults(func=run)


def _intensities(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"--intensities must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise ValueError("--intensities must name at least one factor")
    return values


def make_backend(kind: str, threads: int):
    """A backend for one process (picklable through functools.partial)."""
    from workers.select import make_backend as select

    return select(kind, threads=threads)


def repo_relative(argv: list[str], root: Path) -> list[str]:
    """``argv`` with the program named as the user types it (``robopool``) and every path
    inside the repository written relative to its root (provenance names no machine's
    folders)."""
    out = []
    for i, arg in enumerate(argv):
        if i == 0 and Path(arg).name in ("robopool", "cli.py", "__main__.py"):
            out.append("robopool")
            continue
        path = Path(arg)
        if path.is_absolute():
            try:
                arg = str(path.resolve().relative_to(root))
            except ValueError:
                pass
        out.append(arg)
    return out


def provenance(argv: list[str] | None = None) -> dict:
    """Where the numbers come from: the commit, uncommitted changes, the command (paths
    relative to the repository), the machine."""
    root = Path(__file__).resolve().parents[2]

    def git(*args: str) -> str | None:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": git("rev-parse", "HEAD"), "dirty": bool(status) if status is not None else None,
            "argv": repo_relative(sys.argv if argv is None else argv, root), "python": platform.python_version(),
            "machine": platform.machine(), "cpus": os.cpu_count(), "system": platform.platform()}


def run(args: argparse.Namespace) -> int:
    cost = PlanCost(samples=args.samples, candidates=args.candidates, intensities=_intensities(args.intensities),
                    safeties=args.safeties, placements=args.placements, node_budget=args.node_budget,
                    actions=ActionSet(args.actions))
    planner_human = human_model_arg(args)
    arms = None if args.arms is None else tuple(a.strip() for a in args.arms.split(",") if a.strip())
    if arms == ():
        raise ValueError(f"--arms must name at least one arm, got {args.arms!r}")
    opponent_model = None
    if args.opponent_model:
        from planner.human.fit import load_model  # lazily: it pulls in scipy

        opponent_model = load_model(args.opponent_model)
    geometric_human = None
    if args.geometric_model:
        from planner.human.fit import load_model

        geometric_human = load_model(args.geometric_model)
    sigma = None if args.rational_sigma_deg is None else math.radians(args.rational_sigma_deg)
    if sigma is None and args.human_model and args.name == "fig7h":
        from planner.human.fit import load_baseline_sigma

        sigma = load_baseline_sigma(args.human_model)  # the baseline fitted to the same strokes
    options = StudyOptions(games=args.games, deep_games=args.deep_games, depth=args.depth, max_depth=args.max_depth,
                           seed=args.seed, table=args.table, cost=cost, planner_human=planner_human, arms=arms,
                           opponent_model=opponent_model, rational_sigma=sigma, opponent=args.opponent,
                           geometric_human=geometric_human)
    cost.config()  # validates the knobs (naming the field) before any game starts
    summary = run_study(args.name, options, args.out, partial(make_backend, args.backend, args.threads),
                        jobs=args.jobs, resume=args.resume, stop_after=args.stop_after, plot=not args.no_plot)
    summary["provenance"] = provenance()
    path = Path(args.out) / args.name / "summary.json"
    path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(summary, indent=2))
    elif args.markdown:
        print(markdown(summary))
    else:
        print(describe(summary))
        print(f"wrote {path}")
    if summary["errors"]:
        print(f"robopool experiment: {len(summary['errors'])} task(s) failed (see 'errors' in {path}; "
              "--resume retries them)", file=sys.stderr)
        return 1
    return 0


def describe(summary: dict) -> str:
    """A few lines of text for the terminal."""
    lines = [summary["title"] + ("" if summary["complete"] else "  [incomplete: --resume to continue]")]
    lines += [f"  FAILED {key}: {err} (retried on --resume)" for key, err in summary["errors"].items()]
    if summary["study"] == "fig6":
        for name, s in summary["scenarios"].items():
            agree = s.get("shot", {}).get("patterns", s.get("shot_pairs"))
            lines.append(f"  {name} ({s['label']}): {s['states']} states; shot agreement {agree}")
        return "\n".join(lines)
    for a in summary["arms"]:
        lo, hi = a["win"]["ci95"]
        share = a["successful_strokes"]
        lines.append(f"  {a['label']:<46} wins {a['robot_wins']:>4}/{a['games']:<4} [{lo:.3f}, {hi:.3f}]  "
                     f"successful strokes {share['k']}/{share['n']}")
    for c in summary["comparisons"]:
        if c["primary"]:
            p = "n/a" if c["p"] is None else f"{c['p']:.3g}"
            lines.append(f"  {c['a']} vs {c['b']}: t-test p = {p} ({c['significance']}), "
                         f"paired p = {c['paired_p']:.3g}")
    return "\n".join(lines)


def _ci(share: dict) -> str:
    lo, hi = share["ci95"]
    rate = "–" if share["rate"] is None else f"{100 * share['rate']:.1f} %"
    return f"{rate} [{100 * lo:.1f}, {100 * hi:.1f}]"


def _pv(p: float | None) -> str:
    return "n/a" if p is None else f"{p:.2g}"


def markdown(summary: dict) -> str:
    """The study's result tables in Markdown."""
    if summary["study"] == "fig6":
        lines = [("| scenario | states | all depths agree | only 0 = 1 | only 0 = 2 | only 1 = 2 | all differ "
                 "| same exact stroke at all depths |"), "|---|---|---|---|---|---|---|---|"]
        for s in summary["scenarios"].values():
            if "shot" not in s:
                continue
            p, e = s["shot"]["patterns"], s["stroke"]["patterns"]
            lines.append(f"| {s['label']} | {s['states']} | {p['all']} | {p['01']} | {p['02']} | {p['12']} "
                         f"| {p['none']} | {e['all']} |")
        return "\n".join(lines)
    lines = [("| arm | games | robot wins | win rate [95 % CI] | successful strokes [95 % CI] | robot fouls "
             "(unreachable) |"), "|---|---|---|---|---|---|"]
    for a in summary["arms"]:
        share = a["successful_strokes"]
        extra = "" if "p_vs_half" not in a else f" (vs 50 %: p = {_pv(a['p_vs_half'])})"
        lines.append(f"| {a['label']} | {a['games']} | {a['robot_wins']} | {_ci(a['win'])}{extra} "
                     f"| {share['k']}/{share['n']} = {_ci(share)} | {a['robot_fouls']} ({a['robot_unreachable']}) |")
    lines += ["", ("| comparison (a vs b) | win-rate difference a − b | t-test p | | paired games: a only / b only "
              "| McNemar p |"), "|---|---|---|---|---|---|"]
    labels = {a["name"]: a["label"] for a in summary["arms"]}
    for c in summary["comparisons"]:
        if not c["primary"]:
            continue
        diff = "n/a" if c["diff"] is None else f"{100 * c['diff']:+.1f} pp"
        lines.append(f"| {labels[c['a']]} vs {labels[c['b']]} | {diff} | {_pv(c['p'])} | {c['significance']} "
                     f"| {c['paired_a_only']} / {c['paired_b_only']} | {_pv(c['paired_p'])} |")
    if summary["study"] == "fig10":
        o, p = summary["strokes"]["ours"], summary["strokes"]["paper"]
        lines += ["", f"Strokes, t-test: ours p = {_pv(o['p'])}; the paper's 25/89 vs 34/67: p = {_pv(p['p'])}."]
    return "\n".join(lines)

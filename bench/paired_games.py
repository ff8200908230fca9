"""How alike two arms of a game study played: the paired games (same rack, breaker and
noise streams: game i of one arm with game i of the other) of a study's checkpoint, per
kinematic run — how many have the same winner, and how many the same summary (strokes,
the robot's strokes, successes and fouls, winner), which is most likely the same game
stroke for stroke.  Reads the checkpoint only; prints JSON (``bench.report``).

``--other CHECKPOINT2`` compares instead each arm with the same arm of another run (say,
another depth) on the games both played with the same rack and breaker: robot wins in
each, and McNemar's exact test on the pairs.

Usage: python bench/paired_games.py CHECKPOINT [--a model] [--b rational] [--other CHECKPOINT2]
  e.g. python bench/paired_games.py docs/results/fig7h-run/checkpoint.jsonl
       python bench/paired_games.py docs/results/fig7h-d2-run/checkpoint.jsonl --other docs/results/fig7h-run/checkpoint.jsonl
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report

from bench.report import emit
from planner.experiments.stats import paired_test

SUMMARY = ("strokes", "robot_strokes", "robot_successful", "robot_fouls", "winner")


def pairs(rows: list[dict], a: str, b: str) -> dict[str, dict]:
    """Per kinematic run (the group's part before the arm), the paired games' agreement."""
    games: dict[tuple[str, int], dict[str, dict]] = defaultdict(dict)
    for row in rows:
        if "winner" in row and "/" in row.get("group", ""):
            run, arm = row["group"].rsplit("/", 1)
            games[(run, row["index"])][arm] = row
    out: dict[str, dict] = {}
    for (run, _), arms in sorted(games.items()):
        if a in arms and b in arms:
            s = out.setdefault(run, {"pairs": 0, "same_winner": 0, "same_summary": 0})
            s["pairs"] += 1
            s["same_winner"] += arms[a]["winner"] == arms[b]["winner"]
            s["same_summary"] += all(arms[a].get(k) == arms[b].get(k) for k in SUMMARY)
    for s in out.values():
        s["same_winner_share"] = round(s["same_winner"] / s["pairs"], 4)
        s["same_summary_share"] = round(s["same_summary"] / s["pairs"], 4)
    return out


def across(rows: list[dict], other: list[dict]) -> dict[str, dict]:
    """Per arm (group), its games against the same arm's in ``other`` with the same index,
    rack seed and breaker: wins in each and McNemar's test (a: ``rows``, b: ``other``)."""
    theirs = {(r["group"], r["index"]): r for r in other if "winner" in r}
    out: dict[str, dict] = {}
    for group in sorted({r["group"] for r in rows if "winner" in r}):
        twins = []
        for r in rows:
            twin = theirs.get((group, r.get("index"))) if r.get("group") == group and "winner" in r else None
            if twin is not None and (twin["seed"], twin["breaker"]) == (r["seed"], r["breaker"]):
                twins.append((r, twin))
        a = [int(x["winner"] == 0) for x, _ in twins]
        b = [int(y["winner"] == 0) for _, y in twins]
        if twins:
            out[group] = {"pairs": len(twins), "wins_a": sum(a), "wins_b": sum(b),
                          "diff": round((sum(a) - sum(b)) / len(twins), 4), "mcnemar": paired_test(a, b)}
    return out


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--a", default="model", help="the first arm's name within its run")
    ap.add_argument("--b", default="rational", help="the second arm's name within its run")
    ap.add_argument("--other", type=Path, default=None, help="another run's checkpoint: compare arm by arm")
    args = ap.parse_args()
    rows = read(args.checkpoint)
    if args.other is not None:
        emit({"arms": across(rows, read(args.other))}, args)
    else:
        emit({"runs": pairs(rows, args.a, args.b)}, args)


if __name__ == "__main__":
    main()

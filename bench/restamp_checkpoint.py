"""Move a long study's checkpoint onto newer code that plays the same games.

A study refuses to resume when its rows carry another code stamp (``code_stamp``: the
physics and planner sources), so a study that runs across sessions would stay on its old,
slower code.  After a pure speed change (plans bit-identical) it may move on: replay a few
of its finished tasks on the new code (``robopool experiment ... --out <scratch>
--stop-after N --jobs 1``: the first tasks, one per arm), then this script:

- checks that every replayed row equals the study's row of the same key in every field
  but ``seconds`` and ``code`` (winner, strokes, fouls, break, fingerprint, ...), that the
  replays share one code stamp, and that they cover every group (arm) of the study;
- rewrites the stamp of every row made with the replayed rows' old stamp, keeping the old
  ones in ``code_before`` (oldest first; rows made with a third stamp are an error).

Stop the study before: the checkpoint is replaced whole (atomically), and a file that
changes while it is read is refused.
Usage: python bench/restamp_checkpoint.py CHECKPOINT REPLAY_CHECKPOINT [--dry-run]
Prints one JSON object (keys compared, groups, stamps, rows rewritten).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

IGNORED = ("seconds", "code")


def read_rows(path: Path) -> list[dict]:
    rows = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.strip():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError as err:
                raise SystemExit(f"{path}:{n}: not a JSON row ({err.msg})") from None
    return rows


def restamp(study: list[dict], replay: list[dict]) -> tuple[list[dict], dict]:
    """The study's rows with the replayed code stamp, and a report; raises ValueError when
    a replay differs, the replays disagree on their stamp or miss a group."""
    finished = {r["key"]: r for r in study if "winner" in r}
    replayed = [r for r in replay if "winner" in r]
    if not replayed:
        raise ValueError("the replay checkpoint has no finished task")
    stamps = {r.get("code") for r in replayed}
    if len(stamps) != 1 or None in stamps:
        raise ValueError(f"the replayed rows carry {sorted(map(str, stamps))}, not one code stamp")
    new = stamps.pop()
    old = set()
    for r in replayed:
        mine = finished.get(r["key"])
        if mine is None:
            raise ValueError(f"replayed task {r['key']!r} is not finished in the study")
        a = {k: v for k, v in mine.items() if k not in IGNORED and k != "code_before"}
        b = {k: v for k, v in r.items() if k not in IGNORED}
        if a != b:
            diff = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
            raise ValueError(f"task {r['key']!r} plays differently on the new code: {diff}")
        old.add(mine.get("code"))
    if len(old) != 1:
        raise ValueError(f"the replayed tasks were made with {sorted(map(str, old))}: replay one stamp at a time")
    old_stamp = old.pop()
    if old_stamp is None:
        raise ValueError("the study's rows carry no code stamp: nothing to move")
    groups = {r["group"] for r in study}
    missing = groups - {r["group"] for r in replayed}
    if missing:
        raise ValueError(f"no replayed task of group(s) {sorted(missing)}")
    others = {r.get("code") for r in study} - {old_stamp, new}
    if others:
        raise ValueError(f"the study also holds rows of code {sorted(map(str, others))}")
    out, moved = [], 0
    for r in study:
        if r.get("code") == old_stamp:
            before = r.get("code_before", [])
            r = {**r, "code": new, "code_before": [*([before] if isinstance(before, str) else before), old_stamp]}
            moved += 1
        out.append(r)
    report = {"compared": sorted(r["key"] for r in replayed), "groups": sorted(groups),
              "code_before": old_stamp, "code": new, "rows_rewritten": moved}
    return out, report


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("replay", type=Path)
    ap.add_argument("--dry-run", action="store_true")
    args = ap.parse_args(argv)
    seen = args.checkpoint.stat()
    try:
        rows, report = restamp(read_rows(args.checkpoint), read_rows(args.replay))
    except ValueError as err:
        raise SystemExit(f"restamp: {err}") from None
    if not args.dry_run:  # stop the study first: rows it appends meanwhile would be lost
        now = args.checkpoint.stat()
        if (now.st_size, now.st_mtime_ns) != (seen.st_size, seen.st_mtime_ns):
            raise SystemExit(f"restamp: {args.checkpoint} changed while it was read (is the study still running?)")
        tmp = args.checkpoint.with_name(args.checkpoint.name + ".restamp")
        tmp.write_text("".join(json.dumps(r, sort_keys=True) + "\n" for r in rows), encoding="utf-8")
        os.replace(tmp, args.checkpoint)
    print(json.dumps({**report, "dry_run": args.dry_run}, indent=2))


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env bash
# The long study of issue 13 that runs across sessions (fig7h at depth 2; the modes study
# and bench/adaptation.py against the human-like opponent finished on 2026-12-18:
# docs/results/modes-human-like.json, adaptation-human-like.json), in a worktree frozen at
# its commit (a study refuses to resume onto other code); its checkpoint lives in
# docs/results/fig7h-d2-run/ between sessions.
#   bench/studies-in-progress.sh resume   set up the worktree, copy the committed checkpoints
#                                         in (where they are longer), start them at nice 19
#   bench/studies-in-progress.sh save     copy the worktree's checkpoints back into docs/results
#                                         (then commit them)
#   bench/studies-in-progress.sh status   finished tasks and the robot's wins per arm so far
#                                         (interim counts, not results)
# WT: the worktree (default /work/study-<commit>); PY: the Python with robopool's dependencies.
# Moving the studies onto newer code that plays the same games: bench/restamp_checkpoint.py
# (its docstring; the runs' README says when it was done).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PY=${PY:-$ROOT/.venv/bin/python}
COMMIT=f3def02
WT=${WT:-/work/study-$COMMIT}
# docs/results/<run dir> : worktree checkpoint
PAIRS=("fig7h-d2-run:results/d2/fig7h")

lines() { [ -f "$1" ] && wc -l < "$1" || echo 0; }

case "${1:-}" in
  resume)
    [ -d "$WT" ] || git -C "$ROOT" worktree add "$WT" "$COMMIT"
    head=$(git -C "$WT" rev-parse --short=7 HEAD)
    [ "$head" = "$COMMIT" ] || { echo "$WT is at $head, the studies run at $COMMIT: set WT" >&2; exit 2; }
    for pair in "${PAIRS[@]}"; do
      saved="$ROOT/docs/results/${pair%%:*}/checkpoint.jsonl"
      live="$WT/${pair#*:}/checkpoint.jsonl"
      mkdir -p "$(dirname "$live")"
      if [ "$(lines "$saved")" -gt "$(lines "$live")" ]; then cp "$saved" "$live"; fi
    done
    cd "$WT"
    PY="$PY" nohup nice -n 19 bench/run-fig7h-d2.sh > results/fig7h-d2.log 2>&1 &
    echo "started in $WT: fig7h depth 2 (2 processes)" ;;
  save)
    for pair in "${PAIRS[@]}"; do
      live="$WT/${pair#*:}/checkpoint.jsonl"
      [ -f "$live" ] && cp "$live" "$ROOT/docs/results/${pair%%:*}/checkpoint.jsonl" && \
        echo "${pair%%:*}: $(lines "$live") games"
    done ;;
  status)
    for pair in "${PAIRS[@]}"; do
      live="$WT/${pair#*:}/checkpoint.jsonl"
      [ -f "$live" ] || live="$ROOT/docs/results/${pair%%:*}/checkpoint.jsonl"
      [ -f "$live" ] || { echo "${pair%%:*}: no checkpoint"; continue; }
      "$PY" - "$live" "${pair%%:*}" <<'PYEOF'
import collections, json, sys
wins = collections.defaultdict(lambda: [0, 0])
for line in open(sys.argv[1], encoding="utf-8"):
    row = json.loads(line)
    for game in row.get("games", [row]):  # adaptation rows hold a session's games
        if "winner" in game:
            wins[row["group"]][0] += game["winner"] == 0
            wins[row["group"]][1] += 1
print(f"{sys.argv[2]}: " + (", ".join(f"{g} {w}/{n}" for g, (w, n) in sorted(wins.items())) or "no game yet"))
PYEOF
    done ;;
  *) echo "usage: $0 resume|save|status" >&2; exit 2 ;;
esac

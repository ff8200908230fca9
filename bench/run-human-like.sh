#!/usr/bin/env bash
# The human-like opponent's calibration, the fair arms' fit and Fig. 7h at depth 1 (issue 13;
# docs/RESULTS.md).  Run it in a worktree frozen at one commit (the studies refuse to resume
# onto other code), e.g.:  git worktree add /work/study-wt <commit> && /work/study-wt/bench/run-human-like.sh
# Resumable: rerun it after a stop.  PY: the Python with robopool's dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD"
PY=${PY:-.venv/bin/python}
mkdir -p results/human-like
nice "$PY" bench/opponent_calibration.py --pots 6000 --games-per-round 100 --jobs 2 \
  --out results/opponent-calibration --log results/human-like/strokes.jsonl --log-strokes 1000 \
  > results/opponent-calibration.out
[ -f results/human-like/fit/model.json ] || nice "$PY" -m services.cli fit \
  --strokes results/human-like/strokes.jsonl --out results/human-like/fit > results/human-like/fit.out
nice "$PY" -m services.cli experiment fig7h --games 2400 --human-model results/human-like/fit/model.json \
  --out results --jobs 2 --resume --markdown > results/fig7h.md

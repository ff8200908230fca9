#!/usr/bin/env bash
# Fig. 7h at depth 2 (issue 13): the fitted-model and no-model arms of the without-constraints
# and without-repositioning runs, 400 games each, against the human-like opponent, the planner
# fitted to the same strokes as at depth 1 (docs/results/human-like/fit).  Run it in a worktree
# frozen at one commit (the study refuses to resume onto other code), e.g.:
#   git worktree add /work/study-d2 <commit> && /work/study-d2/bench/run-fig7h-d2.sh
# Resumable: rerun it after a stop (docs/results/fig7h-d2-run/README.md).  PY: the Python
# with robopool's dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD"
PY=${PY:-.venv/bin/python}
ARMS=without-constraints/model,without-constraints/rational,without-repositioning/model,without-repositioning/rational
nice "$PY" -m services.cli experiment fig7h --depth 2 --games 400 \
  --human-model docs/results/human-like/fit/model.json --arms "$ARMS" \
  --out results/d2 --jobs "${JOBS:-2}" --resume --markdown > results/fig7h-d2.md

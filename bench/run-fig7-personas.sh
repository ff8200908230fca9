#!/usr/bin/env bash
# Fig. 7 per persona (issue 27; docs/RESULTS.md "Fig. 7 per persona"): for each persona named
# (default: rail-shy short-reach cut-weak, the order of their planted-weakness screens), its
# stroke log from real games (bench/persona_calibration.py, 1000 open pots), the feature fit
# and the geometric fit of the same strokes (robopool fit, with and without --no-features),
# then `robopool experiment fig7p` at DEPTH (default 1) with the reach, GAMES per arm (default
# 2400; at depth 2 the issue asks ≥ 400).  Depth 1 writes <run>/fig7p/, depth d > 1 <run>/d<d>/fig7p/.
# Run it in a worktree frozen at one commit (the studies refuse to resume onto other code):
#   git worktree add /work/wt-fig7p <commit> --detach && /work/wt-fig7p/bench/run-fig7-personas.sh
# Resumable: rerun it after a stop.  PY: the Python with robopool's dependencies.  The fitted
# models and each study's checkpoint land in docs/results/fig7p-run/<persona>/ (copy them back
# to main and commit them as they arrive); the stroke logs stay in results/personas/.
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD"
PY=${PY:-.venv/bin/python}
GAMES=${GAMES:-2400}
JOBS=${JOBS:-2}
DEPTH=${DEPTH:-1}
[ $# -gt 0 ] || set -- rail-shy short-reach cut-weak
mkdir -p results/personas
for p in "$@"; do
  run=docs/results/fig7p-run/$p
  out=$run; [ "$DEPTH" = 1 ] || out=$run/d$DEPTH
  mkdir -p "$out"
  [ -f "results/personas/$p-strokes.jsonl" ] || nice "$PY" bench/persona_calibration.py --personas "$p" \
    --pots 1000 --log-pots 1000 --min-bin 200 --jobs "$JOBS" --run results/personas \
    --out "results/personas/calibration-$p.json" > "results/personas/calibration-$p.out"
  for kind in fit fit-geometric; do
    if [ ! -f "$run/$kind.json" ]; then
      flag=""; [ "$kind" = fit-geometric ] && flag=--no-features
      nice "$PY" -m services.cli fit $flag --strokes "results/personas/$p-strokes.jsonl" \
        --out "results/personas/$p/$kind" > "results/personas/$p-$kind.out"
      cp "results/personas/$p/$kind/model.json" "$run/$kind.json"
    fi
  done
  nice -n 19 "$PY" -m services.cli experiment fig7p --opponent "$p" --actions control --games "$GAMES" \
    --depth "$DEPTH" --human-model "$run/fit.json" --geometric-model "$run/fit-geometric.json" \
    --out "$out" --jobs "$JOBS" --resume --no-plot --markdown > "$out/fig7p.md"
done

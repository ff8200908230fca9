"""Is the human-like opponent calibrated?  Over its chosen pots in real games, the observed
pot rate per κh bin against its ground-truth curve fp(κh) (SPEC §10: the studies' opponent
pots with the probability its fp gives).

Two ``HumanLike`` players with the same ground truth (default: the paper's player one, or
``--model`` a model.json) play whole games on racks no study uses (seeds from 7 000 000).
Every pot either of them chooses is re-simulated from its executed stroke and judged by the
AAD's criterion (the target drops in the chosen pocket, the cue ball stays up and hits the
target first).  The pots are cut into ``--bins`` equal-count κh bins; per bin the observed
rate is compared with the mean fp(κh).  Writes ``<out>.json`` (with ``mean_abs_error``: the
mean over bins of |observed − predicted|) and ``<out>.png`` (the reliability diagram).
Resumable: games are checkpointed in ``<out>.jsonl``.  ``--log FILE`` also writes the pots
as a stroke log (d1, d2, θc, pocketed, the geometric AAD at the planned impulse, and the
decision) — the data the fair arms of ``robopool experiment fig7h`` are fitted to.

    python bench/opponent_calibration.py --pots 6000 --out docs/results/opponent-calibration
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np

from physics import CUE, Stroke, Table, simulate
from planner.agents import HumanLike
from planner.experiments.runner import Task, code_stamp, run_tasks
from planner.experiments.stats import wilson
from planner.figures import pyplot, save
from planner.game.runner import play_game
from planner.game.state import Group
from planner.human.data.strokes import Decision, StrokeLog, StrokeRecord, write_strokes
from planner.human.fit import load_model
from planner.human.model import HumanModel
from planner.shots.candidates import candidate_shots
from planner.shots.difficulty import human_difficulty
from planner.shots.geometric_aad import geometric_aad
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit
from services.commands.experiment import provenance

SEED0 = 7_000_000  # racks of no study (studies use seeds 1 … a few thousand)


@dataclass(frozen=True)
class CalibrationGame:
    seed: int
    breaker: int
    model: str | None  # the ground truth's model.json, None: the paper's player one

    def run(self, backend) -> dict:
        truth = HumanModel() if self.model is None else load_model(self.model)
        players = (HumanLike(truth, backend, name="human-like-0"), HumanLike(truth, backend, name="human-like-1"))
        table = Table.preset("8ft")
        rec = play_game(players, self.seed, table, breaker=self.breaker)
        pots = []
        for turn in rec.strokes:
            if turn.number == 0 or turn.ball is None or turn.executed is None:
                continue
            state = turn.struck_from()
            balls = state.to_dict()
            cands = candidate_shots(table, state, [turn.ball])
            (row,) = np.flatnonzero(cands.pocket == turn.pocket)
            kh = float(human_difficulty(cands.d1[row], cands.d2[row], cands.cut_angle[row], truth.coeffs))
            shot = simulate(table, state, Stroke(*turn.executed))
            dropped = dict(shot.pocketed)  # ball → pocket
            potted = dropped.get(turn.ball) == turn.pocket and CUE not in dropped and shot.first_contact == turn.ball
            lo, hi, _ = geometric_aad(table, cands, impulse=np.full(len(cands), turn.planned[1]))
            group = Group(turn.groups_before[turn.player]).name.lower()
            pots.append([kh, float(truth.fp(kh)), bool(potted), float(cands.d1[row]), float(cands.d2[row]),
                         float(cands.cut_angle[row]), float(hi[row] - lo[row]), group, turn.ball, turn.pocket,
                         {str(b): list(xy) for b, xy in balls.items()}, turn.number])
        return {"pots": pots, "strokes": len(rec.strokes)}


def calibration_tasks(games: int, model: str | None) -> list[Task]:
    """Game i on rack SEED0 + i, breaker i mod 2: a rack of its own per game.  (The two
    players are the same agent, and the noise is keyed by the game's seed and the stroke's
    number, so the same rack with the breaker swapped replays the same game; before
    2026-12-18 each rack was played twice so, and every pot counted twice.)"""
    return [Task(f"game/{i}", "game", i, CalibrationGame(SEED0 + i, i % 2, model)) for i in range(games)]


def bins(pots: np.ndarray, n_bins: int) -> list[dict]:
    """Equal-count κh bins: predicted (mean fp) and observed pot rates with Wilson CIs."""
    order = np.argsort(pots[:, 0], kind="stable")
    out = []
    for part in np.array_split(order, n_bins):
        k, n = int(pots[part, 2].sum()), len(part)
        lo, hi = wilson(k, n)
        out.append({"kappa_h": [float(pots[part, 0].min()), float(pots[part, 0].max())],
                    "n": n, "predicted": float(pots[part, 1].mean()), "observed": k / n, "ci95": [lo, hi]})
    return out


def plot(summary: dict, out: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    b = summary["bins"]
    pred = [x["predicted"] for x in b]
    obs = [x["observed"] for x in b]
    err = np.array([[x["observed"] - x["ci95"][0] for x in b], [x["ci95"][1] - x["observed"] for x in b]])
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, label="perfect calibration")
    ax.errorbar(pred, obs, yerr=err, fmt="o", color="tab:blue", capsize=3,
                label=f"{summary['n_pots']} pots, {len(b)} κh bins (95 % CI)")
    ax.set_xlabel("ground truth fp(κh), mean of the bin")
    ax.set_ylabel("observed pot rate")
    ax.set_title(f"Human-like opponent: mean |error| = {summary['mean_abs_error']:.3f}")
    ax.set_xlim(0, 1.02)
    ax.set_ylim(0, 1.02)
    ax.legend(loc="upper left", fontsize=8)
    return save(fig, out, dpi=110, bbox_inches="tight")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pots", type=int, default=6000, help="chosen pots to collect at least")
    ap.add_argument("--games-per-round", type=int, default=50)
    ap.add_argument("--bins", type=int, default=10)
    ap.add_argument("--model", default=None, help="the ground truth: a model.json (default: the paper's player one)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="docs/results/opponent-calibration")
    ap.add_argument("--log", default=None, help="also write the pots as a stroke log (JSON Lines) for `robopool fit`")
    ap.add_argument("--log-strokes", type=int, default=None, help="only the first N pots in the log")
    args = ap.parse_args()
    out = Path(args.out)
    started = time.perf_counter()
    games = 0
    while True:
        games += args.games_per_round
        tasks = calibration_tasks(games, args.model)
        report = run_tasks(tasks, out.with_suffix(".jsonl"), LocalBackend, jobs=args.jobs, label="calibration",
                           code=code_stamp())
        rows = [(key, p) for key in sorted(report.rows, key=lambda k: int(k.split("/")[1]))
                for p in report.rows[key]["pots"]]
        pots = np.array([p[:3] for _, p in rows], dtype=np.float64)
        if len(pots) >= args.pots or report.errors:
            break
    if args.log:
        write_strokes(args.log, StrokeLog(tuple(
            StrokeRecord("human-like", d1, d2, cut, bool(hit), aad=aad, id=f"{key}/s{number}", game=key,
                         decision=Decision("8ft", {int(b): tuple(xy) for b, xy in balls.items()}, group, ball, pocket))
            for key, (_, _, hit, d1, d2, cut, aad, group, ball, pocket, balls, number) in rows[: args.log_strokes]),
            source="bench/opponent_calibration.py"))
    b = bins(pots, args.bins)
    summary = {
        "what": "the human-like opponent's observed pot rate per κh bin against its ground-truth fp(κh)",
        "ground_truth": (HumanModel() if args.model is None else load_model(args.model)).to_dict(),
        "n_pots": len(pots), "games": games, "bins": b,
        "mean_abs_error": float(np.mean([abs(x["observed"] - x["predicted"]) for x in b])),
        "weighted_abs_error": float(sum(abs(x["observed"] - x["predicted"]) * x["n"] for x in b) / len(pots)),
        "overall": {"predicted": float(pots[:, 1].mean()), "observed": float(pots[:, 2].mean())},
        "errors": report.errors, "seconds": time.perf_counter() - started,
        "provenance": provenance(),
    }
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2) + "\n")
    plot(summary, out.with_suffix(".png"))
    emit({k: summary[k] for k in ("n_pots", "games", "mean_abs_error", "weighted_abs_error", "overall", "seconds")},
         args)


if __name__ == "__main__":
    main()

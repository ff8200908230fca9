"""Are the personas calibrated?  Over each persona's chosen pots in real games, the observed
pot rate against its ground truth p* = fp(κh) · m(features) (SPEC §7.4), per feature bin.

Two players of the same persona (``planner.agents.persona``) play whole games on racks no
study uses (seeds from 7 000 000, as ``bench/opponent_calibration.py``).  Every pot either
chooses is re-simulated from its executed stroke and judged by the AAD's criterion (the
target drops in the chosen pocket, the cue ball stays up and hits the target first); its
features are those of the planned stroke at the table it met (``planner.shots.features``),
and p* is the persona's truth for them.  The pots are grouped by the factor m that
applies (1 where no weakness does) and each group cut into equal-count p* bins of at least
``--min-bin`` pots (at most ``--bins``); per bin the observed rate is compared with the mean
p*.  ``mean_abs_error``: the mean over bins of |observed − predicted|; ``by_feature``: the
same comparison over the pots each of the feature fit's candidates applies to.

A ``never-safe`` player also attempts pots it does not weigh (where it would have played
safe: a blocked path, a cut past the limit, no aim): its matched noise was never meant for
those, so the calibration is over the pots on offer (and, for every persona, with an open
path) and the forced attempts are reported beside it (``blocked_attempts``).

Resumable: games are checkpointed in ``<run>/<persona>.jsonl``.  Each persona's first
``--log-pots`` open pots are written as a stroke log ``<run>/<persona>-strokes.jsonl`` (the
stroke, the cue ball and its features: the data ``bench/persona_fits.py`` fits).

    nice -n 19 python bench/persona_calibration.py --pots 5000 --out docs/results/persona-calibration.json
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
from planner.agents import persona
from planner.experiments.runner import Task, code_stamp, run_tasks
from planner.experiments.stats import wilson
from planner.game.runner import play_game
from planner.game.state import GameState, Group
from planner.human.data.strokes import (
    Decision,
    StrokeLog,
    StrokeRecord,
    record_fields,
    write_strokes,
)
from planner.human.feature_fit import CANDIDATES
from planner.human.personas import PERSONAS, persona_model
from planner.shots.candidates import candidate_shots
from planner.shots.difficulty import human_difficulty
from planner.shots.features import StrokeFeatures, shot_features
from planner.simulation import LocalBackend

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for bench.report
from bench.report import emit
from services.commands.experiment import provenance

SEED0 = 7_000_000  # racks of no study


@dataclass(frozen=True)
class PersonaGame:
    persona: str
    seed: int
    breaker: int

    def run(self, backend) -> dict:
        players = (persona(self.persona, backend), persona(self.persona, backend))
        truth = players[0].model
        table = Table.preset("8ft")
        rec = play_game(players, self.seed, table, breaker=self.breaker)
        pots = []
        for turn in rec.strokes:
            if turn.number == 0 or turn.ball is None or turn.executed is None:
                continue
            state = turn.struck_from()
            cands = candidate_shots(table, state, [turn.ball])
            rows = np.flatnonzero((cands.pocket == turn.pocket) & (cands.via < 0))
            if len(rows) == 0:
                continue
            r = int(rows[0])
            f = shot_features(table, cands, [r], turn.planned[0], turn.planned[1])
            kh = float(human_difficulty(cands.d1[r], cands.d2[r], cands.cut_angle[r], truth.coeffs))
            m = float(truth.shot_factor(f)[0])
            shot = simulate(table, state, Stroke(*turn.executed))
            dropped = dict(shot.pocketed)
            potted = dropped.get(turn.ball) == turn.pocket and CUE not in dropped and shot.first_contact == turn.ball
            pots.append({
                "kappa_h": kh, "fp": float(truth.fp(kh)), "m": m, "p_star": min(1.0, float(truth.fp(kh)) * m),
                "potted": bool(potted), "blocked": bool(cands.cue_blocked[r] or cands.object_blocked[r])
                or (players[turn.player].always_pot and not _on_offer(players[turn.player], turn, table)),
                "number": turn.number, "ball": turn.ball, "pocket": turn.pocket, "planned": list(turn.planned),
                "group": Group(turn.groups_before[turn.player]).name.lower(),
                "balls": {str(b): list(xy) for b, xy in state.to_dict().items()},
                "features": f.row(0), "cue": [float(v) for v in f.cue_xy[0]],
            })
        return {"pots": pots, "strokes": len(rec.strokes)}


def _on_offer(agent, turn, table) -> bool:
    """Whether ``turn``'s pot was among those ``agent`` weighs at the table it met (a
    ``never-safe`` player's forced attempt is not)."""
    game = GameState(balls=turn.struck_from(), groups=tuple(Group(g) for g in turn.groups_before), to_move=turn.player,
                     ball_in_hand=False, strokes=turn.number, is_break=False, winner=None, draw=False, table=table)
    pots, _ = agent.chooser.options(game)
    return bool(((pots.ball == turn.ball) & (pots.pocket == turn.pocket)).any())


def tasks_for(name: str, games: int) -> list[Task]:
    return [Task(f"{name}/{i}", "game", i, PersonaGame(name, SEED0 + i, i % 2)) for i in range(games)]


def calibration_bins(pots: list[dict], max_bins: int, min_bin: int) -> list[dict]:
    """Per factor group (m), equal-count p* bins of at least ``min_bin`` pots (one bin when
    the group is smaller): predicted (mean p*) and observed rates with Wilson CIs."""
    out = []
    for m in sorted({p["m"] for p in pots}):
        group = [p for p in pots if p["m"] == m]
        order = np.argsort([p["p_star"] for p in group], kind="stable")
        n_bins = int(np.clip(len(group) // min_bin, 1, max_bins))
        for part in np.array_split(order, n_bins):
            k, n = sum(group[i]["potted"] for i in part), len(part)
            lo, hi = wilson(k, n)
            p_star = [group[i]["p_star"] for i in part]
            out.append({"m": m, "p_star": [min(p_star), max(p_star)], "n": n,
                        "predicted": float(np.mean(p_star)), "observed": k / n, "ci95": [lo, hi]})
    return out


def by_feature(pots: list[dict]) -> dict[str, dict]:
    """Per candidate feature of the fit (``planner.human.feature_fit.CANDIDATES``), over the
    pots it applies to: n, observed and predicted (mean p*) rates, and z of their gap (the
    binomial standard error at the predicted rate) — what the p* bins do not show."""
    out = {}
    for c in CANDIDATES:
        on = [p for p in pots if c.applies(np.array([p["features"][c.feature]]))[0]]
        if not on:
            continue
        obs, pred = float(np.mean([p["potted"] for p in on])), float(np.mean([p["p_star"] for p in on]))
        se = float(np.sqrt(np.mean([p["p_star"] * (1 - p["p_star"]) for p in on]) / len(on)))
        out[c.label] = {"n": len(on), "observed": obs, "predicted": pred, "z": (obs - pred) / se if se > 0 else 0.0}
    return out


def stroke_log(name: str, keyed: list[tuple[str, dict]]) -> StrokeLog:
    records = []
    for key, p in keyed:
        features = StrokeFeatures.from_rows([p["cue"]], [p["features"]])
        balls = {int(b): tuple(xy) for b, xy in p["balls"].items()}
        records.append(StrokeRecord(
            player=name, pocketed=p["potted"], id=f"{key}/s{p['number']}", game=key,
            decision=Decision("8ft", balls, p["group"], p["ball"], p["pocket"]),
            **record_fields(features, p["planned"])))
    return StrokeLog(tuple(records), "bench/persona_calibration.py")


def calibrate(name: str, args, run: Path) -> tuple[dict, list[tuple[str, dict]]]:
    started = time.perf_counter()
    games = 0
    while True:
        games += args.games_per_round
        report = run_tasks(tasks_for(name, games), run / f"{name}.jsonl", LocalBackend, jobs=args.jobs,
                           label=f"calibration {name}", code=code_stamp())
        keyed = [(key, p) for key in sorted(report.rows, key=lambda k: int(k.split("/")[1]))
                 for p in report.rows[key]["pots"]]
        open_pots = [(k, p) for k, p in keyed if not p["blocked"]]
        if len(open_pots) >= args.pots or report.errors or games >= args.max_games:
            break
    pots = [p for _, p in open_pots]
    b = calibration_bins(pots, args.bins, args.min_bin)
    forced = [p for _, p in keyed if p["blocked"]]
    summary = {
        "ground_truth": persona_model(name).to_dict(), "always_pot": name == "never-safe",
        "n_pots": len(pots), "games": games, "bins": b,
        "mean_abs_error": float(np.mean([abs(x["observed"] - x["predicted"]) for x in b])),
        "weighted_abs_error": float(sum(abs(x["observed"] - x["predicted"]) * x["n"] for x in b) / len(pots)),
        "overall": {"predicted": float(np.mean([p["p_star"] for p in pots])),
                    "observed": float(np.mean([p["potted"] for p in pots]))},
        "weak_share": float(np.mean([p["m"] != 1.0 for p in pots])),
        "by_feature": by_feature(pots),
        "blocked_attempts": {"n": len(forced), "potted": int(sum(p["potted"] for p in forced))},
        "errors": report.errors, "seconds": time.perf_counter() - started, "provenance": provenance(),
    }
    return summary, open_pots


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--personas", nargs="+", default=list(PERSONAS), choices=PERSONAS)
    ap.add_argument("--pots", type=int, default=5000, help="open chosen pots to collect at least, per persona")
    ap.add_argument("--games-per-round", type=int, default=50)
    ap.add_argument("--max-games", type=int, default=1000)
    ap.add_argument("--bins", type=int, default=5, help="at most this many p* bins per factor group")
    ap.add_argument("--min-bin", type=int, default=400, help="at least this many pots per bin")
    ap.add_argument("--log-pots", type=int, default=1000, help="open pots per persona in its stroke log")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--run", default="docs/results/persona-run", help="checkpoints and stroke logs")
    ap.add_argument("--out", default="docs/results/persona-calibration.json")
    args = ap.parse_args()
    run = Path(args.run)
    run.mkdir(parents=True, exist_ok=True)
    out = Path(args.out)
    result = json.loads(out.read_text()) if out.exists() else {"personas": {}}
    for name in args.personas:
        summary, open_pots = calibrate(name, args, run)
        write_strokes(run / f"{name}-strokes.jsonl", stroke_log(name, open_pots[: args.log_pots]))
        result["personas"][name] = summary
        result |= {"what": "each persona's observed pot rate per p* bin (grouped by the factor of the weakness "
                           "that applies) against its ground truth p* = fp(κh) · m(features); each "
                           "persona's provenance names the command and commit that made it"}
        out.write_text(json.dumps(result, indent=2) + "\n")
        emit({"persona": name} | {k: summary[k] for k in ("n_pots", "games", "mean_abs_error", "weak_share",
                                                            "overall", "blocked_attempts", "seconds")}, args)


if __name__ == "__main__":
    main()

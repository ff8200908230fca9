"""Do the decisions a model of the human changes win games?  Fig. 7p's screen, played out.

On the screen's mid-game tables (``bench/weakness_screen.tables``) the robot (depth 1,
control, with repositioning) decides once believing the feature model fitted to a
persona's strokes and once believing the geometric model fitted to the same strokes
(``docs/results/fig7p-run/<persona>/fit.json``, ``fit-geometric.json``).  Where the two
decisions differ, each is played ``--rollouts`` times and the game played out to its end
against the persona, every later robot stroke planned by the geometric-belief robot: the
arms differ only in that first decision, and rollout r of both arms draws the same noise
(the runner's streams of seed r).  Printed: the decisions compared and changed, the win
rate of each arm over the changed states' rollouts, their paired difference with a
standard error clustered by state; how often the persona, given the table by the robot's
first stroke, pots on its first (``answer_*``: what the feature model means to lower); and
what the win difference predicts per game (the difference times
the changed decisions per game, ``--decisions-per-game`` robot decisions × the changed
share) — to set beside the fig7p study's feature-vs-geometric difference.

``--from-games`` takes the tables from games instead: the robot's own decision states
(every third, no break or ball in hand) in games of the geometric-belief robot against the
persona, on racks from 8 000 000 + seed.

    python bench/decision_rollouts.py [--persona rail-shy] [--states 200] [--rollouts 16] [--from-games]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
sys.path.insert(0, str(ROOT))

from bench.weakness_screen import tables
from planner.agents import RobotPlanner, persona
from planner.game.agent import Action, Watched
from planner.game.runner import play_game
from planner.human.fit import load_model
from planner.search import PlanConfig
from workers import LocalBackend

GAME_RACKS = 8_000_000  # --from-games: racks no study or screen deals
GAME_STRIDE = 3  # --from-games: every third decision state, so that one game gives few


@dataclass
class FirstThen:
    """An agent that plays ``first`` on its first turn, then lets ``rest`` decide."""

    first: Action
    rest: RobotPlanner
    name: str = "robot"
    played: bool = False

    @property
    def skill(self):
        return self.rest.skill

    @property
    def reach(self):
        return self.rest.reach

    def act(self, game, seed: int) -> Action:
        if not self.played:
            self.played = True
            return self.first
        return self.rest.act(game, seed)


def game_tables(states: int, seed: int, robot: RobotPlanner, opponent) -> list:
    """The robot's own decision states (no break, no ball in hand) in games of ``robot``
    against ``opponent`` on racks from ``GAME_RACKS`` + seed (no study deals them), every
    ``GAME_STRIDE``-th one, until ``states``."""
    seen: list = []
    watched = Watched(robot, before=seen.append)
    k = 0
    while len(seen) < states * GAME_STRIDE:
        play_game((watched, opponent), GAME_RACKS + seed + k, breaker=k % 2)
        k += 1
    mine = [g for g in seen if not g.is_break and not g.ball_in_hand]
    return mine[::GAME_STRIDE][:states]


def rollouts(persona_name: str, run: Path, states: int, n: int, seed: int, backend, from_games: bool = False) -> dict:
    base = PlanConfig(depth=1, kinematic_mode="with-repositioning", actions="control")
    feature = RobotPlanner(replace(base, human=load_model(run / persona_name / "fit.json")), backend)
    geometric = RobotPlanner(replace(base, human=load_model(run / persona_name / "fit-geometric.json")), backend)
    opponent = persona(persona_name, backend)
    compared, per_state = 0, []
    games = game_tables(states, seed, geometric, opponent) if from_games else tables(states, seed)
    for i, game in enumerate(games):
        a, b = feature.act(game, i), geometric.act(game, i)
        if a.stroke is None or b.stroke is None:
            continue
        compared += 1
        if a.stroke == b.stroke:
            continue
        wins, answers = {}, {}
        for arm, first in (("feature", a), ("geometric", b)):
            records = [play_game((FirstThen(first, geometric), opponent), 10_000 * i + r, start=game)
                       for r in range(n)]
            wins[arm] = statistics.fmean(rec.winner == 0 for rec in records)
            answers[arm] = statistics.fmean(_answered(rec) for rec in records)
        per_state.append((wins["feature"], wins["geometric"], answers["feature"], answers["geometric"]))
    k = len(per_state)
    out = {"decisions": compared, "changed": k, "changed_share": round(k / max(compared, 1), 4), "rollouts": n}
    if k:
        out |= {"win_feature": _mean(s[0] for s in per_state), "win_geometric": _mean(s[1] for s in per_state),
                **_paired("diff", [s[0] - s[1] for s in per_state]),
                "answer_feature": _mean(s[2] for s in per_state), "answer_geometric": _mean(s[3] for s in per_state),
                **_paired("answer_diff", [s[2] - s[3] for s in per_state])}
    return out


def _answered(rec) -> bool:
    """The persona took the table after the robot's first stroke and potted on its first
    (kept the table or won)."""
    s = rec.strokes
    if len(s) < 2 or s[1].player != 1:
        return False
    return (len(s) > 2 and s[2].player == 1) or (len(s) == 2 and rec.winner == 1)


def _mean(values) -> float:
    return round(statistics.fmean(values), 4)


def _paired(name: str, diffs: list[float]) -> dict:
    """The mean of per-state differences and its standard error (clustered by state)."""
    return {name: _mean(diffs), f"{name}_se": round(statistics.stdev(diffs) / math.sqrt(len(diffs)), 4)
            if len(diffs) > 1 else None}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--persona", default="rail-shy")
    ap.add_argument("--run", default="docs/results/fig7p-run", help="where the persona's fits are")
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--rollouts", type=int, default=16)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--from-games", action="store_true",
                    help="the tables: the robot's own decision states in games of the geometric-belief robot "
                         "against the persona (instead of the screen's broken racks and random strokes)")
    ap.add_argument("--decisions-per-game", type=float, default=11.0,
                    help="the robot's decisions per game (the fig7p arms: ~11.5 strokes)")
    args = ap.parse_args(argv)
    began = time.perf_counter()
    out = {"command": "python bench/decision_rollouts.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT,
                                    capture_output=True, text=True).stdout.strip(),
           "persona": args.persona,
           "tables": "games" if args.from_games else "screen",
           **rollouts(args.persona, Path(args.run), args.states, args.rollouts, args.seed, LocalBackend(threads=1),
                      args.from_games)}
    if "diff" in out:
        per_game = args.decisions_per_game * out["changed_share"]
        out["predicted_per_game"] = {"changed_decisions": round(per_game, 2), "win_diff": round(per_game * out["diff"], 4),
                                     "win_diff_se": None if out["diff_se"] is None
                                     else round(per_game * out["diff_se"], 4)}
    out["seconds"] = round(time.perf_counter() - began, 1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

"""Agents and whole games (SPEC §3, §8): games end, replay from a seed, records are
consistent, the reach is enforced at execution; the plan and play commands."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys

import numpy as np
import pytest

from physics import Stroke, Table, TableState, simulate
from planner.agents import Greedy, HumanLike, ModelHuman, RandomLegal, RobotPlanner
from planner.game.agent import Watched
from planner.game.rules import Foul
from planner.game.runner import execute, play_game
from planner.game.state import GameState, Group, RulesConfig, new_game
from planner.human.model import HumanModel
from planner.search import PlanConfig
from workers import LocalBackend

TABLE = Table.preset("8ft")
CHEAP = PlanConfig(depth=1, samples=3, candidates=3, intensities=(1.0,), safeties=1,
                   kinematic_mode="without-constraints")


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


def test_a_game_ends_and_replays_bit_for_bit(backend):
    agents = (RobotPlanner(CHEAP, backend), ModelHuman(HumanModel(), backend))
    a = play_game(agents, seed=4, table=TABLE, rules=RulesConfig(stroke_cap=60))
    b = play_game(agents, seed=4, table=TABLE, rules=RulesConfig(stroke_cap=60))
    assert a.to_dict() == b.to_dict()
    assert a.draw or a.winner in (0, 1)
    assert a.final.over and len(a.strokes) <= 60
    # turns alternate exactly when the rules say so
    for prev, nxt in zip(a.strokes, a.strokes[1:], strict=False):
        assert nxt.player == (prev.player if prev.verdict.keeps_turn else 1 - prev.player)
    assert a.strokes[0].number == 0 and a.strokes[0].player == 0


def test_a_game_played_on_from_a_given_state():
    """``play_game(start=…)``: from the rack's own start state it is the game itself, bit
    for bit; from a mid-game table (groups assigned, player 1 to move) it begins on exactly
    that table with that player and ends by the rules."""
    rules = RulesConfig(stroke_cap=40)
    whole = play_game((Greedy(), RandomLegal()), seed=5, table=TABLE, rules=rules)
    from_start = play_game((Greedy(), RandomLegal()), seed=5, start=new_game(TABLE, 5, 0, rules))
    assert from_start.to_dict() == whole.to_dict()
    balls = TableState.from_positions({0: (0.5, 0.6), 1: (1.2, 0.3), 2: (1.8, 0.9), 8: (1.1, 0.7), 9: (0.9, 1.0),
                                       10: (1.6, 0.2)})
    mid = GameState(balls=balls, groups=(Group.SOLIDS, Group.STRIPES), to_move=1, ball_in_hand=False, strokes=9,
                    is_break=False, winner=None, draw=False, table=TABLE, config=rules)
    rest = play_game((Greedy(), RandomLegal()), seed=77, start=mid)
    assert rest.strokes[0].player == 1 and rest.strokes[0].state_before == {
        b: tuple(map(float, balls.positions[b])) for b in (0, 1, 2, 8, 9, 10)}
    assert rest.final.over and (rest.draw or rest.winner in (0, 1))


def test_a_watched_agent_plays_as_itself_and_shows_each_decision():
    """``Watched`` changes nothing in the game, and its callers see every decision of the
    watched player, before and after it, in order."""
    seen = []
    watched = Watched(Greedy(), before=lambda game: seen.append(("before", game.to_move)),
                      after=lambda game, action: seen.append(("after", action.stroke)))
    plain = play_game((Greedy(), RandomLegal()), seed=3, table=TABLE, rules=RulesConfig(stroke_cap=40))
    game = play_game((watched, RandomLegal()), seed=3, table=TABLE, rules=RulesConfig(stroke_cap=40))
    assert game.to_dict() == plain.to_dict()
    assert watched.name == Greedy().name and watched.reach == Greedy().reach
    own = [t for t in game.strokes if t.player == 0]
    assert seen[0::2] == [("before", 0)] * len(own)
    assert [None if s is None else tuple(s.as_array().tolist()) for _, s in seen[1::2]] == [t.planned for t in own]


def test_each_turn_record_replays_from_the_table_its_stroke_met():
    """``TurnRecord.struck_from`` (its state with the cue ball placed): the executed stroke
    simulated from it rests where the next turn begins, ball in hand or not."""
    placed = 0
    for seed in range(3):
        game = play_game((Greedy(), RandomLegal()), seed=seed, table=TABLE, rules=RulesConfig(stroke_cap=40))
        for turn, nxt in itertools.pairwise(game.strokes):
            if turn.executed is None:
                continue
            placed += turn.placement is not None
            final = simulate(TABLE, turn.struck_from(), Stroke(*turn.executed)).final.to_dict()
            assert final == {b: xy for b, xy in nxt.state_before.items() if b in final}, (seed, turn.number)
    assert placed > 0  # a placed cue ball was among them


def test_every_player_breaks_with_the_cue_ball_in_hand(backend):
    """A break with ball in hand and no cue ball on the table: every agent places it behind
    the head string and breaks from there, and the runner plays it."""
    racked = new_game(TABLE, 2)
    start = racked.replace(balls=racked.balls.with_ball(0, None), ball_in_hand=True)
    players = (Greedy(), RandomLegal(), ModelHuman(HumanModel(), backend), HumanLike(HumanModel(), backend),
               RobotPlanner(CHEAP, backend))
    for agent in players:
        action = agent.act(start, 1)
        assert action.placement is not None and action.placement[0] < TABLE.head_string_x, agent.name
        after, _, executed, _ = execute(start, action, agent, seed=1, number=0)
        assert executed is not None and after.strokes == 1 and not after.is_break, agent.name


def test_no_stroke_with_ball_in_hand_loses_the_turn_without_a_placement():
    """A planner that finds no stroke with ball in hand (``Action(None)``, no placement):
    the world plays it as a turn lost, not as a crash; a stroke without a placement is
    still refused."""
    from physics import break_stroke, simulate
    from planner.game.agent import Action
    from planner.game.rules import apply_shot

    game = new_game(TABLE, 2)
    game, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
    in_hand = game.replace(balls=game.balls.with_ball(0, None), ball_in_hand=True)
    after, verdict, executed, moved = execute(in_hand, Action(None), Greedy(), seed=1, number=0)
    assert verdict.foul == Foul.UNREACHABLE and executed is None and moved is None
    assert after.to_move != in_hand.to_move and after.ball_in_hand and after.strokes == in_hand.strokes + 1
    stroke = Greedy().act(in_hand, 1).stroke
    with pytest.raises(ValueError, match="ball in hand but no placement"):
        execute(in_hand, Action(stroke), Greedy(), seed=1, number=0)


def test_breaker_alternates_and_seeds_differ(backend):
    agents = (Greedy(), RandomLegal())
    g1 = play_game(agents, seed=1, table=TABLE, breaker=1, rules=RulesConfig(stroke_cap=80))
    assert g1.strokes[0].player == 1
    g2 = play_game(agents, seed=2, table=TABLE, breaker=1, rules=RulesConfig(stroke_cap=80))
    assert g1.to_dict()["strokes"] != g2.to_dict()["strokes"]


def test_greedy_beats_random_more_often_than_not():
    """Greedy won 32 of 40 games against RandomLegal (2026-12-18): at that rate, 30 games
    give at most 15 wins with probability 2e-4 (at a rate of 0.7, 0.017)."""
    games = 30
    wins = 0
    for seed in range(games):
        rec = play_game((Greedy(), RandomLegal()), seed=seed, table=TABLE, breaker=seed % 2,
                        rules=RulesConfig(stroke_cap=120))
        wins += rec.winner == 0
    assert wins > games // 2


def test_deceived_robot_fouls_when_it_cannot_reach(backend):
    """In ``deceived`` mode the planner ignores the reach; execution enforces it, so some
    strokes become UNREACHABLE fouls; ``without-constraints`` never fouls so."""
    counts = {}
    for mode in ("deceived", "without-constraints"):
        cfg = PlanConfig(depth=0, kinematic_mode=mode)
        n = 0
        for seed in range(3):
            rec = play_game((RobotPlanner(cfg, backend), Greedy()), seed=seed, table=TABLE,
                            rules=RulesConfig(stroke_cap=40))
            n += sum(s.verdict.foul == Foul.UNREACHABLE for s in rec.strokes if s.player == 0)
        counts[mode] = n
    assert counts["without-constraints"] == 0
    assert counts["deceived"] > 0


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "services.cli", *args], check=False, capture_output=True, text=True, timeout=600)


def test_plan_command(tmp_path):
    state = {"table": "8ft", "balls": {"0": [0.55, 0.55], "1": [0.25, 0.25], "2": [1.3, 0.8], "9": [1.9, 0.3],
                                        "10": [2.0, 0.9], "8": [1.6, 0.55]}, "groups": ["solids", "stripes"]}
    path = tmp_path / "state.json"
    path.write_text(json.dumps(state))
    out = _cli("plan", str(path), "--depth", "1", "--samples", "3", "--kinematics", "without-constraints", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["best"]["kind"] in ("pot", "safety") and result["stats"]["simulations"] > 0
    assert len(result["suggestions"]) > 1
    text = _cli("plan", str(path), "--depth", "0")
    assert text.returncode == 0 and "Ps" in text.stdout
    bad = _cli("plan", str(path), "--depth", "-1")
    assert bad.returncode != 0 and "depth" in bad.stderr


def test_plan_command_takes_a_fitted_human_model(tmp_path):
    """--human-model: the planner judges the human by that model — a human who never pots
    (fp ≡ 0) leaves the robot's strokes worth more than one who always pots (fp ≡ 1)."""
    state = {"table": "8ft", "balls": {"0": [0.55, 0.55], "1": [0.25, 0.25], "2": [1.3, 0.8], "9": [1.9, 0.3],
                                        "10": [2.0, 0.9], "8": [1.6, 0.55]}, "groups": ["solids", "stripes"]}
    path = tmp_path / "state.json"
    path.write_text(json.dumps(state))
    q = {}
    for name, intercept in (("never", 0.0), ("always", 1.0)):
        model = {"model": {"gamma": 0.55, "fp": {"slope": 0.0, "intercept": intercept},
                           "coeffs": {"c1": 0.33, "c2": 0.38, "c30": 4.1, "c31": -2.7}}}
        (tmp_path / name).mkdir()
        (tmp_path / name / "model.json").write_text(json.dumps(model))
        out = _cli("plan", str(path), "--depth", "1", "--samples", "3", "--kinematics", "without-constraints",
                   "--human-model", str(tmp_path / name), "--json")
        assert out.returncode == 0, out.stderr
        q[name] = np.array([s["q"] for s in json.loads(out.stdout)["suggestions"]])
    assert q["never"].max() > q["always"].max()
    missing = _cli("plan", str(path), "--human-model", str(tmp_path / "nothing.json"))
    assert missing.returncode == 2 and "nothing.json:0: field '(file)': no such file" in missing.stderr


def test_play_command():
    out = _cli("play", "--games", "2", "--depth", "0", "--opponent", "greedy", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["games"] == 2
    assert summary["robot_wins"] + summary["opponent_wins"] + summary["draws"] == 2
    lo, hi = summary["robot_win_rate_ci95"]
    assert 0 <= lo <= hi <= 1
    assert np.isfinite(summary["strokes_per_game"])

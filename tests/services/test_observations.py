"""A human's strokes as observations (services.observations.StrokeWatcher), on hand-built
tables: the balls that left the table are the pocketed ones; a foul is ball in hand for
the next player, a scratch or a lost game; the break and a turn without a stroke are not
observed; ball in hand is observed with the cue ball where it was placed."""

from __future__ import annotations

from physics import Stroke
from planner.game.agent import Action
from planner.game.state import GameState
from planner.shots.features import played_shot_features
from services import schemas as s
from services.convert import game_from_wire
from services.observations import StrokeWatcher

BALLS = {0: (0.30, 0.56), 1: (1.40, 0.35), 9: (1.60, 0.80), 8: (1.90, 0.55)}
POT = Action(Stroke(0.1, 0.4, 0.0, 0.0), ball=1, pocket=2)


def game(balls: dict = BALLS, **fields) -> GameState:
    wire = {"table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in balls.items()],
            "groups": ["solids", "stripes"], "to_move": 1, "strokes": 7} | fields
    return game_from_wire(s.GameStateIn.model_validate(wire), "8ft")


def without(*gone: int) -> dict:
    return {b: xy for b, xy in BALLS.items() if b not in gone}


def observed(before: GameState, action: Action, after: GameState) -> s.ObservationIn | None:
    watcher = StrokeWatcher("t1-game3")
    watcher.watch(before, action)
    return watcher.settle(after)


def test_a_pot_is_observed_with_what_left_the_table() -> None:
    obs = observed(game(), POT, game(without(1), to_move=1, strokes=8))
    assert obs.observation_id == "t1-game3-7"
    assert (obs.target_ball, obs.pocket, obs.outcome.pocketed, obs.outcome.foul) == (1, 2, [1], False)
    assert obs.state.to_move == 1 and obs.stroke.angle == 0.1 and not obs.state.ball_in_hand


def test_fouls_are_ball_in_hand_a_scratch_or_a_lost_game() -> None:
    assert observed(game(), POT, game(to_move=0, ball_in_hand=True, strokes=8)).outcome.foul
    scratch = observed(game(), POT, game(without(0, 1), to_move=0, ball_in_hand=True, strokes=8))
    assert scratch.outcome.pocketed == [0, 1] and scratch.outcome.foul
    over = game(to_move=0, strokes=8)
    over = over.replace(balls=over.balls.with_ball(8, None))
    assert observed(game(), POT, over.replace(winner=0)).outcome.foul  # the 8 too early
    assert not observed(game(), POT, over.replace(winner=1)).outcome.foul


def test_a_safety_has_no_target_and_breaks_and_empty_turns_are_not_observed() -> None:
    safety = observed(game(), Action(Stroke(0.2, 0.3, 0.0, 0.0)), game(to_move=0, strokes=8))
    assert (safety.target_ball, safety.pocket, safety.outcome.pocketed) == (None, None, [])
    assert observed(game(is_break=True, groups=["open", "open"], strokes=0), POT, game(to_move=0)) is None
    assert observed(game(), Action(None), game(to_move=0, ball_in_hand=True)) is None
    assert StrokeWatcher("x").settle(game()) is None  # nothing watched


def test_ball_in_hand_is_observed_with_the_cue_ball_placed() -> None:
    placed = Action(POT.stroke, placement=(0.5, 0.4), ball=1, pocket=2)
    obs = observed(game(without(0), ball_in_hand=True), placed, game(without(1), strokes=8))
    cue = next(b for b in obs.state.balls if b.id == 0)
    assert (cue.x, cue.y) == (0.5, 0.4) and not obs.state.ball_in_hand


def test_a_pot_carries_its_features_and_a_safety_none() -> None:
    before = game()
    obs = observed(before, POT, game(without(1), to_move=1, strokes=8))
    want = played_shot_features(before.table, before.balls, 1, 2, POT.stroke.angle, POT.stroke.impulse).row(0)
    got = obs.features.model_dump()
    assert got.pop("cue") == [0.30, 0.56]
    assert got == want | {"side_pocket": bool(want["side_pocket"])}
    assert observed(game(), Action(Stroke(0.2, 0.3, 0.0, 0.0)), game(to_move=0, strokes=8)).features is None

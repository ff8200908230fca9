"""Laws of services.convert and of the derived enumerations: the wire and the CLI file are
two spellings of one GameState, the wire's choices are the domain's, old CLI flags still
parse to the unified names."""

from __future__ import annotations

import typing

import pytest
from pydantic import ValidationError

from physics import PRESETS, Stroke, Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import GameState, Group, new_game
from planner.robot.reach import KinematicMode
from planner.search import OPPONENT_MODES, Suggestion
from services import schemas as s
from services.cli import build_parser
from services.convert import game_from_wire, game_to_wire, suggestion_out
from services.io import game_from_file
from services.settings import BridgeSettings, Settings
from workers import BACKENDS

TABLE = Table.preset("8ft")


def games() -> list[GameState]:
    """A rack ready to break and the game after that break, for a few seeds."""
    out = []
    for seed in (1, 2, 3):
        game = new_game(TABLE, seed=seed, breaker=seed % 2)
        after, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
        out += [game, after] if not after.over else [game]
    return out


@pytest.mark.parametrize("game", games())
def test_wire_and_cli_file_are_one_game_state(game: GameState) -> None:
    wire = game_to_wire(game)
    assert s.GameStateIn.model_validate_json(wire.model_dump_json()) == wire
    back = game_from_wire(wire, "9ft")  # the wire names its table: the default is not used
    assert back.to_dict() == game.to_dict()
    assert game_from_file(game.to_dict()).to_dict() == back.to_dict()  # the CLI reads GameState.to_dict


def test_domain_errors_name_the_field() -> None:
    wire = game_to_wire(games()[0]).model_copy(update={"table": None})
    crowded = wire.model_copy(update={"balls": [*wire.balls[:-1], wire.balls[0].model_copy(update={"id": wire.balls[-1].id})]})
    with pytest.raises(s.FieldError) as err:
        game_from_wire(crowded, "8ft")
    assert err.value.loc == ("state", "balls", len(wire.balls) - 1) and "overlap" in err.value.msg


def test_a_suggestion_keeps_its_values_under_the_wire_names() -> None:
    sg = Suggestion(Stroke(0.5, 0.3, 0.1, -0.2), q=1.5, ps=0.7, ball=3, pocket=2, kind="pot", placement=(0.4, 0.5))
    out = suggestion_out(sg)
    assert (out.target_ball, out.pocket, out.cue_ball, out.q, out.ps) == (3, 2, [0.4, 0.5], 1.5, 0.7)
    assert (out.stroke.angle, out.stroke.impulse, out.stroke.side, out.stroke.top) == (0.5, 0.3, 0.1, -0.2)


def literal(model: type, field: str) -> tuple:
    return typing.get_args(model.model_fields[field].annotation)


def test_wire_and_settings_choices_are_the_domains() -> None:
    assert s.GROUP_CODES == {g.name.lower(): g.value for g in Group}
    assert literal(s.PlanOptions, "opponent_mode") == OPPONENT_MODES
    assert literal(s.PlanOptions, "kinematic_mode") == tuple(m.value for m in KinematicMode)
    assert literal(Settings, "backend") == literal(BridgeSettings, "backend") == BACKENDS
    assert s.PRESET_NAMES == tuple(sorted(PRESETS))
    with pytest.raises(ValidationError):
        BridgeSettings(preset="6ft")


def test_cli_flags_carry_the_wire_names_and_accept_the_old_ones() -> None:
    parser = build_parser()
    new = parser.parse_args(["plan", "x.json", "--opponent-mode", "rational", "--kinematic-mode", "deceived",
                             "--time-budget", "2.5"])
    old = parser.parse_args(["plan", "x.json", "--mode", "rational", "--kinematics", "deceived", "--budget", "2.5"])
    for args in (new, old):
        assert (args.opponent_mode, args.kinematic_mode, args.time_budget) == ("rational", "deceived", 2.5)
    bridge = parser.parse_args(["bridge", "--opponent-mode", "predictive", "--kinematics", "with-repositioning"])
    assert (bridge.opponent_mode, bridge.kinematic_mode) == ("predictive", "with-repositioning")

"""Opponents over the REST API: the default human model, a fitted model stored for an
opponent, and plans that use it (the plan equals the planner's own with that model)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from physics import Table, break_stroke, simulate
from planner.difficulty import HumanDifficultyCoeffs
from planner.human_model import HumanModel
from planner.probability import PocketProbabilityMap
from planner.rules import apply_shot, new_game
from services import schemas as s
from services.app import create_app
from services.plans import compute_plan
from services.settings import Settings
from workers.local import LocalBackend

TOKEN = "opponent-test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
TABLE = Table.preset("8ft")
CAREFUL = HumanModel(gamma=0.9, fp=PocketProbabilityMap(0.2, 0.05), coeffs=HumanDifficultyCoeffs(0.3, 0.4, 4.0, -2.5))


def after_break(seed: int) -> dict:
    game = new_game(TABLE, seed=seed, breaker=0)
    game, _ = apply_shot(game, simulate(game.board, game.table, break_stroke(game.board, game.table)))
    return {"balls": [{"id": b, "x": x, "y": y} for b, (x, y) in game.table.to_dict().items()],
            "groups": [g.name.lower() for g in game.groups], "to_move": game.to_move, "ball_in_hand": game.ball_in_hand}


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    settings = Settings(data_dir=tmp_path_factory.mktemp("opponents") / "data", api_token=TOKEN)
    with TestClient(create_app(settings)) as c:
        yield c


def test_default_model_round_trips(client: TestClient) -> None:
    body = client.get("/v1/opponents/nobody").json()
    assert body["source"] == "default" and body["fitted_at"] is None and body["n_observations"] == 0
    model = s.human_model_from(s.HumanModelWire.model_validate(body["model"]))
    assert model == HumanModel()
    assert s.human_model_from(s.human_model_out(CAREFUL)) == CAREFUL


def test_plans_use_the_opponents_fitted_model(client: TestClient) -> None:
    client.app.state.storage.save_opponent_model(
        "bob", {"model": s.human_model_out(CAREFUL).model_dump(), "fit": {"n_observations": 0}})
    shown = client.get("/v1/opponents/bob").json()
    assert shown["source"] == "fitted" and shown["model"] == s.human_model_out(CAREFUL).model_dump()

    state = after_break(seed=5)
    options = {"kinematic_mode": "without-constraints", "opponent_mode": "predictive", "seed": 2}
    plans = {}
    for who in ("bob", "carol"):  # carol has no fit: the default model
        resp = client.post("/v1/plans", json={"state": state, "options": options | {"opponent_id": who}}, headers=AUTH)
        assert resp.status_code == 200, resp.text
        plans[who] = resp.json()
    request = s.PlanRequest.model_validate({"state": state, "options": options}, strict=False)
    game = s.game_input_from(request.state, "8ft")
    for who, model in (("bob", CAREFUL), ("carol", HumanModel())):
        direct = compute_plan(game, request.options, model, LocalBackend())
        assert [sg["q"] for sg in plans[who]["suggestions"]] == [sg.q for sg in direct.suggestions], who
    assert [sg["q"] for sg in plans["bob"]["suggestions"]] != [sg["q"] for sg in plans["carol"]["suggestions"]]


def test_bad_stored_model_types_are_refused() -> None:
    with pytest.raises(ValueError):
        s.HumanModelWire.model_validate({"gamma": 1.5, "fp": {"slope": 0.3, "intercept": 0.2},
                                         "coeffs": {"c1": 0.33, "c2": 0.38, "c30": 4.1, "c31": -2.7}})


def test_unknown_opponent_path_is_422(client: TestClient) -> None:
    assert client.get("/v1/opponents/has space").status_code == 422

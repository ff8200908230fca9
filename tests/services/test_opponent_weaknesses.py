"""The service names a persona's weakness from its observed strokes (issue 27 item 5):
through a real ``robopool serve``, 300 observations of the rail-shy persona's games (every
stroke but the breaks, safeties included) are posted; the opponent's online model, learnt
in the background, finds the cue ball on a cushion with its evidence, plans with it, and
``GET /v1/opponents/{id}`` shows it.  The plain human-like player's strokes show none."""

from __future__ import annotations

import httpx

from planner.human.online import OnlineHumanModel
from planner.human.personas import persona_model
from services.online import observe
from tests.services.human_games import human_like_observations
from tests.services.serve_helpers import AUTH, caught_up, server
from workers import LocalBackend

N = 300


def test_the_service_names_the_rail_shy_weakness_from_300_strokes(tmp_path) -> None:
    seen = human_like_observations(persona_model("rail-shy"), N, LocalBackend(), prefix="shy")[:N]
    with server(tmp_path / "data", tmp_path / "serve.log") as (_, url), httpx.Client(base_url=url, timeout=180) as c:
        for obs in seen:
            assert c.post("/v1/opponents/shy/observations", content=obs.model_dump_json(),
                          headers=AUTH | {"Content-Type": "application/json"}).status_code == 201
        shown = caught_up(c, "shy")
    assert shown["source"] == "online" and shown["model_observations"] == N
    assert [w["label"] for w in shown["weaknesses"]] == ["cue ball on a cushion"], shown["weaknesses"]
    found = shown["weaknesses"][0]
    assert found["ci95"][0] < 0.5 < found["ci95"][1] and found["n"] > 30
    assert found["summary"].startswith("cue ball on a cushion: pot chance × ")
    assert [w["feature"] for w in shown["model"]["weaknesses"]] == ["cue_rail"]  # what plans use


def test_the_plain_human_like_player_shows_none() -> None:
    backend = LocalBackend()
    online = OnlineHumanModel(backend=backend)
    for obs in human_like_observations(persona_model("human-like"), N, backend, prefix="plain")[:N]:
        observe(online, obs, "8ft")
    assert online.found is not None and online.found.found == () and online.model().weaknesses == ()

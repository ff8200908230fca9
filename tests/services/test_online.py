"""The service learns the person at the table (issue 13, item 5): a human-like opponent's
strokes, posted as observations to a real ``robopool serve``, move the opponent's model
towards its truth with no fit call, and plans naming the opponent use that model and say
so; the explicit fit is used while it is the newest; a safety teaches nothing; the model is
a function of the ordered observations; the fp error shrinks with more strokes.

How well can 300 strokes pin fp?  The opponent's pots spread over κh ≈ 0.6–2.3 (sd 0.70,
13 % of them where the truth's line is capped at 1), so the Fisher information of the
capped-line likelihood at the truth gives standard errors at 300 strokes of 0.035 on the
slope (12 % of 0.30) and 0.062 on the intercept (18 % of 0.35): ±15 % is about one
standard error, which a given 300 strokes meet with probability ≈ 0.8 (slope) and ≈ 0.6
(intercept).  The tests therefore check what the data supports — each coefficient within
2.5 standard errors (computed from the strokes seen), the fitted curve within 0.04 of the
truth over the central κh range — and report the realised relative errors.
"""

from __future__ import annotations

from pathlib import Path

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient
from human_games import human_like_observations
from serve_helpers import AUTH, TOKEN, server

from physics import Table, break_stroke, simulate
from planner.game.rules import apply_shot
from planner.game.state import new_game
from planner.human.model import HumanModel
from planner.human.online import OnlineHumanModel
from planner.shots.difficulty import human_difficulty
from planner.shots.probability import PocketProbabilityMap
from services import schemas as s
from services.app import create_app
from services.convert import human_model_from
from services.online import update_job
from services.opponents import stroke_record
from services.settings import Settings
from workers import LocalBackend

TRUTH = HumanModel(fp=PocketProbabilityMap(0.30, 0.35))  # not the default 0.36 κh + 0.27
POTS = 300
KAPPA_RANGE = (0.6, 2.3)  # the central 80 % of the opponent's pots
CURVE_TOLERANCE = 0.04  # mean |fp − truth| over KAPPA_RANGE
SE_TOLERANCE = 2.5


@pytest.fixture(scope="module")
def backend() -> LocalBackend:
    return LocalBackend()


@pytest.fixture(scope="module")
def observations(backend: LocalBackend) -> list[s.ObservationIn]:
    return human_like_observations(TRUTH, POTS, backend)


def strokes_of(observations: list[s.ObservationIn]) -> tuple[np.ndarray, np.ndarray]:
    """(κh, potted) of the pot observations."""
    records = [r for o in observations if (r := stroke_record("x", o, "8ft")) is not None]
    kappa = np.array([float(human_difficulty(r.d1, r.d2, r.theta_c, TRUTH.coeffs)) for r in records])
    return kappa, np.array([r.pocketed for r in records])


def standard_errors(kappa: np.ndarray, fp: PocketProbabilityMap) -> np.ndarray:
    """(slope, intercept) standard errors of the capped-line Bernoulli likelihood at
    ``fp`` for strokes of difficulty ``kappa`` (inverse Fisher information)."""
    p = fp.slope * kappa + fp.intercept
    free = p < 1.0
    w = np.where(free, 1.0 / np.clip(p * (1 - p), 1e-9, None), 0.0)
    x = np.stack([kappa, np.ones_like(kappa)], axis=1)
    return np.sqrt(np.diag(np.linalg.inv((x * w[:, None]).T @ x)))


def curve_error(fp: PocketProbabilityMap, truth: PocketProbabilityMap) -> float:
    k = np.linspace(*KAPPA_RANGE, 35)
    return float(np.abs(fp(k) - truth(k)).mean())


def robot_state() -> dict:
    game = new_game(Table.preset("8ft"), seed=4, breaker=0)
    game, _ = apply_shot(game, simulate(game.table, game.balls, break_stroke(game.table, game.balls)))
    return {"table": "8ft", "balls": [{"id": b, "x": x, "y": y} for b, (x, y) in game.balls.to_dict().items()],
            "groups": [g.name.lower() for g in game.groups], "to_move": game.to_move, "ball_in_hand": game.ball_in_hand}


def plan_for(client, opponent_id: str | None, seed: int = 1) -> dict:
    options = {"depth": 1, "time_budget_s": 10, "seed": seed, "opponent_mode": "predictive",
               "kinematic_mode": "without-constraints"} | ({"opponent_id": opponent_id} if opponent_id else {})
    resp = client.post("/v1/plans", json={"table_id": "t-online", "state": robot_state(), "options": options},
                       headers=AUTH)
    assert resp.status_code == 200, resp.text
    return resp.json()


@pytest.mark.slow
def test_a_served_opponent_is_learnt_from_300_strokes_and_plans_use_it(
        tmp_path: Path, observations: list[s.ObservationIn], backend: LocalBackend) -> None:
    bodies = [o.model_dump(mode="json") for o in observations]
    half = len(bodies) // 2
    with server(tmp_path / "data", tmp_path / "server.log") as (_, url), \
            httpx.Client(base_url=url, timeout=180) as client:
        for body in bodies[:half]:
            assert client.post("/v1/opponents/person/observations", json=body, headers=AUTH).status_code == 201
        early = client.get("/v1/opponents/person").json()
        assert early["source"] == "online" and early["n_observations"] == half
        for body in bodies[half:]:
            assert client.post("/v1/opponents/person/observations", json=body, headers=AUTH).status_code == 201
        shown = client.get("/v1/opponents/person").json()
        planned = plan_for(client, "person")
        default = plan_for(client, None)

    kappa, _ = strokes_of(observations)
    assert len(kappa) >= POTS
    assert shown["source"] == "online" and shown["n_observations"] == len(bodies) and shown["n_pots"] == len(kappa)
    assert shown["fit"] is None and shown["fitted_at"] is None  # no fit call
    used = planned["opponent_model"]
    assert used == {"opponent_id": "person", "source": "online", "n_observations": len(bodies),
                    "n_pots": len(kappa), "model": shown["model"]}
    assert default["opponent_model"]["source"] == "default"
    assert human_model_from(s.HumanModelWire.model_validate(default["opponent_model"]["model"])) == HumanModel()

    # incremental (150 then the rest, in a worker process) = all at once, here
    direct = update_job(backend, None, None, bodies, "8ft").model()
    served = human_model_from(s.HumanModelWire.model_validate(shown["model"]))
    assert served == direct

    fp = served.fp
    se = standard_errors(kappa, TRUTH.fp)
    error = np.array([fp.slope - TRUTH.fp.slope, fp.intercept - TRUTH.fp.intercept])
    relative = error / [TRUTH.fp.slope, TRUTH.fp.intercept]
    print(f"\n{len(kappa)} pots: fp {fp.slope:.4f} κh + {fp.intercept:.4f}; relative error {relative.round(3)}, "
          f"standard errors {(se / [TRUTH.fp.slope, TRUTH.fp.intercept]).round(3)}; γh {served.gamma:.3f}")
    assert np.all(np.abs(error) <= SE_TOLERANCE * se), (error, se)
    assert curve_error(fp, TRUTH.fp) <= CURVE_TOLERANCE
    assert curve_error(fp, TRUTH.fp) < 0.5 * curve_error(HumanModel().fp, TRUTH.fp)  # it learnt, not the default


def test_the_fp_error_shrinks_with_more_strokes(observations: list[s.ObservationIn]) -> None:
    """Four independent quarters of the strokes each miss the truth by more, on average,
    than all of them together; and the standard errors shrink as 1/√n."""
    kappa, potted = strokes_of(observations)
    n = len(kappa) // 4 * 4

    def fitted(idx: np.ndarray) -> PocketProbabilityMap:
        online = OnlineHumanModel(HumanModel(), None, adapt_gamma=False)
        for i in idx:
            online.observe_outcome(kappa[i], bool(potted[i]))
        return online.model().fp

    quarters = [curve_error(fitted(np.arange(q, n, 4)), TRUTH.fp) for q in range(4)]
    whole = curve_error(fitted(np.arange(n)), TRUTH.fp)
    assert whole < np.mean(quarters), (whole, quarters)
    se_q, se_all = standard_errors(kappa[:n:4], TRUTH.fp), standard_errors(kappa[:n], TRUTH.fp)
    np.testing.assert_allclose(se_q / se_all, 2.0, rtol=0.15)


def test_fitted_is_used_while_newest_then_online_takes_over(
        tmp_path: Path, observations: list[s.ObservationIn]) -> None:
    pots = [o for o in observations if o.target_ball is not None][:30]
    safeties = [o for o in observations if o.target_ball is None][:3]
    assert len(safeties) == 3
    settings = Settings(data_dir=tmp_path / "data", api_token=TOKEN, sync_plan_max_s=300, plan_grace_s=120)
    with TestClient(create_app(settings)) as client:
        def post(who: str, obs: s.ObservationIn) -> None:
            resp = client.post(f"/v1/opponents/{who}/observations", json=obs.model_dump(mode="json"), headers=AUTH)
            assert resp.status_code == 201, resp.text

        assert client.get("/v1/opponents/ann").json()["source"] == "default"
        for obs in pots[:-1]:
            post("ann", obs)
        online = client.get("/v1/opponents/ann").json()
        assert online["source"] == "online" and online["n_observations"] == len(pots) - 1

        fit = client.post("/v1/opponents/ann/fit", headers=AUTH)
        assert fit.status_code == 200, fit.text
        shown = client.get("/v1/opponents/ann").json()
        assert shown["source"] == "fitted" and shown["model"] == fit.json()["model"] != online["model"]
        used = plan_for(client, "ann")["opponent_model"]
        assert used["source"] == "fitted" and used["model"] == fit.json()["model"]

        post("ann", pots[-1])  # newer than the fit: the online model over all of them
        after = client.get("/v1/opponents/ann").json()
        assert after["source"] == "online" and after["n_observations"] == len(pots)
        assert after["fitted_at"] == shown["fitted_at"] and after["fit"] == shown["fit"]
        used = plan_for(client, "ann")["opponent_model"]
        assert used["source"] == "online" and used["n_observations"] == len(pots) and used["model"] == after["model"]

        for obs in safeties:  # a safety is no pot choice and no difficulty: nothing learnt
            post("bob", obs)
        bob = client.get("/v1/opponents/bob").json()
        assert bob["source"] == "online" and bob["n_observations"] == 3 and bob["n_pots"] == 0
        assert human_model_from(s.HumanModelWire.model_validate(bob["model"])) == HumanModel()


def test_the_online_model_is_a_function_of_the_ordered_observations(
        observations: list[s.ObservationIn], backend: LocalBackend) -> None:
    bodies = [o.model_dump(mode="json") for o in observations[:60]]
    whole = update_job(backend, None, None, bodies, "8ft")
    stepwise = None
    for k in range(0, len(bodies), 7):
        stepwise = update_job(backend, None, stepwise, bodies[k:k + 7], "8ft")
    assert stepwise.model() == whole.model() != HumanModel()
    assert stepwise.backend is None and whole.decisions == len(whole.kappa_seen) == stepwise.decisions
    assert update_job(backend, None, None, bodies[::-1], "8ft").model() != whole.model()  # the order is data

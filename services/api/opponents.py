"""Routes of opponents (SPEC §7): record an observed human stroke, read it back, read the
model plans use for an opponent (learnt online), and fit it explicitly from the stored
observations."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, status
from fastapi import Path as PathParam
from fastapi.encoders import jsonable_encoder
from fastapi.responses import JSONResponse

from services import schemas as s
from services.api.deps import V1, OpponentsDep, SettingsDep, StorageDep
from services.api.errors import ERRORS, READ_ERRORS, WRITE_ERRORS
from services.auth import require_read, require_write
from services.convert import human_model_out, observation_out, with_features
from services.fit_quality import TooFewStrokes
from services.opponents import NothingToFit
from services.storage import ObservationConflict

router = APIRouter(prefix=V1, tags=["opponents"], responses=READ_ERRORS)
OBSERVATION_EXAMPLE = {
    "observation_id": "game1-stroke7",
    "state": {"balls": [{"id": 0, "x": 0.40, "y": 0.30}, {"id": 3, "x": 1.60, "y": 0.80},
                        {"id": 8, "x": 1.20, "y": 0.30}, {"id": 12, "x": 1.90, "y": 0.40}],
              "groups": ["solids", "stripes"], "to_move": 1},
    "target_ball": 12, "pocket": 2, "stroke": {"angle": -0.1, "impulse": 0.35},
    "outcome": {"pocketed": [12], "foul": False}}
OpponentId = Annotated[str, PathParam(pattern=s.ID_PATTERN, description="the human player's id")]


@router.post(
    "/opponents/{opponent_id}/observations",
    response_model=s.ObservationOut,
    status_code=status.HTTP_201_CREATED,
    dependencies=[Depends(require_write)],
    openapi_extra={"requestBody": {"content": {"application/json": {"example": OBSERVATION_EXAMPLE}}}},
    responses=WRITE_ERRORS | {200: {"model": s.ObservationOut, "description": "already stored (same id, same body)"},
                              409: ERRORS[409] | {"description": "the observation id already holds a different body"}},
)
def add_observation(
    opponent_id: OpponentId, body: s.ObservationIn, storage: StorageDep, settings: SettingsDep,
    opponents: OpponentsDep,
) -> JSONResponse:
    """Record a human stroke seen at the table.  Idempotent by ``observation_id``: the
    same id with the same body answers 200 with the stored record; with a different
    body, 409.  Acknowledged means committed to disk."""
    body = with_features(body, settings.table)  # checks the observation's game too
    try:
        stored, created = storage.put_observation(opponent_id, body.observation_id, body.model_dump(mode="json"))
    except ObservationConflict as err:
        raise HTTPException(
            status.HTTP_409_CONFLICT,
            f"observation {body.observation_id!r} of opponent {opponent_id!r} already exists with a different body",
        ) from err
    if created:
        opponents.observed(opponent_id)  # the online model learns it in the background
    code = status.HTTP_201_CREATED if created else status.HTTP_200_OK
    return JSONResponse(jsonable_encoder(observation_out(stored)), status_code=code)


@router.get("/opponents/{opponent_id}/observations/{observation_id}", response_model=s.ObservationOut,
            dependencies=[Depends(require_read)], responses={404: ERRORS[404] | {"description": "no such observation"}})
def get_observation(opponent_id: OpponentId, observation_id: str, storage: StorageDep) -> s.ObservationOut:
    """One stored observation."""
    stored = storage.get_observation(opponent_id, observation_id)
    if stored is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no observation {observation_id!r} for opponent {opponent_id!r}")
    return observation_out(stored)


@router.get("/opponents/{opponent_id}", response_model=s.OpponentOut, dependencies=[Depends(require_read)])
def get_opponent(opponent_id: OpponentId, storage: StorageDep, opponents: OpponentsDep) -> s.OpponentOut:
    """The human model plans naming this opponent use now (SPEC §7): learnt online from
    their stored observations, the explicit fit while it has seen every observation, or
    the shipped default while none is stored; with the observations seen and the last
    fit's report."""
    current = opponents.current(opponent_id)
    fitted = storage.get_opponent_model(opponent_id)
    return s.OpponentOut(opponent_id=opponent_id, source=current.source,
                         fitted_at=None if fitted is None else fitted.fitted_at,
                         n_observations=storage.count_observations(opponent_id), n_pots=current.n_pots,
                         model_observations=current.n_observations,
                         model=human_model_out(current.model), weaknesses=current.weaknesses_out(),
                         fit=None if fitted is None else fitted.model.get("fit"))


@router.post(
    "/opponents/{opponent_id}/fit",
    response_model=s.OpponentOut,
    dependencies=[Depends(require_write)],
    responses={422: ERRORS[422] | {"description": "invalid, or the stored observations give no model: fewer pots "
                                                  "than ROBOPOOL_FIT_MIN_POTS (the message names the count), or fp "
                                                  "cannot be fitted from them (every pot went in, or none); "
                                                  "the opponent keeps the model it had"}},
)
def fit_opponent_model(opponent_id: OpponentId, storage: StorageDep, opponents: OpponentsDep,
                       settings: SettingsDep) -> s.OpponentOut:
    """Fit the opponent's human model (fp and γh, SPEC §7) from every observation stored
    for them, store it, and use it in the plans that name this opponent until the next
    observation arrives (then the online model, built from all of them, takes over).
    The answer carries the fit's report: strokes used, Pearson's r per difficulty
    measure, the standard errors of fp's slope and intercept (``pocket.standard_errors``),
    the γh likelihood curve.  Fewer pot observations than ``ROBOPOOL_FIT_MIN_POTS`` (150)
    are refused with 422 naming the count."""
    observations = storage.list_observations(opponent_id)
    try:
        model, report = opponents.fit(opponent_id, observations, settings.fit_min_pots)
    except (NothingToFit, TooFewStrokes) as err:
        raise s.FieldError(("path", "opponent_id"), str(err)) from None
    stored = storage.save_opponent_model(opponent_id, {"model": human_model_out(model).model_dump(), "fit": report})
    return s.OpponentOut(opponent_id=opponent_id, source="fitted", fitted_at=stored.fitted_at,
                         n_observations=len(observations), n_pots=report.get("n_pots", 0),
                         model_observations=len(observations),
                         model=stored.model["model"], weaknesses=opponents.current(opponent_id).weaknesses_out(),
                         fit=report)

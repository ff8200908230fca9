"""Fitting an opponent's human model offline (SPEC §7) from the observations the service
stored (``POST /v1/opponents/{id}/fit``); the model a plan uses is ``services.online``'s.
The fitting is ``planner.human.fit.fit_human_model``'s; this module only turns observations
into its stroke log and its result into the stored model and report.

An observation of a pot (``target_ball`` and ``pocket`` given) becomes one stroke record:
the shot's d1, d2 and cut angle θc on the table just before the stroke (planner.shots.candidates, the
ghost-ball geometry), whether the target went in without a foul, the decision (the
table, the player's group, the chosen ball and pocket), the stroke, the cue ball and the
stroke's features (``planner.shots.features``).  Safeties (no target) carry no
difficulty and no pot choice: they are counted and skipped.

``fit_human_model`` fits fp (16)/(17) and then γh (18) under that fp.  Fewer pot records
than the minimum (``services.fit_quality``: 150 by default) are refused (``TooFewStrokes``,
nothing stored); the report carries the standard errors of fp's slope and intercept.  When
the records cannot be fitted (fp needs pocketed and missed strokes) the fit is refused
(``NothingToFit``) and the opponent keeps the model it had (the online one, an earlier
fit, or the default).  The execution noise and κh's coefficients stay the
shipped defaults.
"""

from __future__ import annotations

from typing import Any

from planner.human.data.strokes import Decision, StrokeLog, StrokeRecord, record_fields
from planner.human.fit import fit_human_model
from planner.human.model import HumanModel
from planner.shots.features import played_shot_features
from planner.simulation import SimulationBackend
from services import schemas as s
from services.convert import observation_game
from services.fit_quality import MIN_POTS, fp_standard_errors, require_pots
from services.storage import StoredObservation


class NothingToFit(ValueError):
    """The opponent's stored observations give no model: none is a pot, or fp cannot be
    fitted from their pots (it needs pocketed and missed ones)."""


def stroke_record(opponent_id: str, obs: s.ObservationIn, default_table: str) -> StrokeRecord | None:
    """The stroke record of a pot observation; None for a safety (or a pot whose shot has
    no ghost-ball geometry: no difficulty to learn from)."""
    if obs.target_ball is None or obs.pocket is None:
        return None
    game = observation_game(obs, default_table)
    features = played_shot_features(game.table, game.balls, obs.target_ball, obs.pocket, obs.stroke.angle,
                                    obs.stroke.impulse)
    if features is None:
        return None
    decision = Decision(
        table=game.table.name, balls=game.balls.to_dict(), group=obs.state.groups[obs.state.to_move],
        ball=obs.target_ball, pocket=obs.pocket,
    )
    pocketed = obs.target_ball in obs.outcome.pocketed and not obs.outcome.foul
    stroke = (obs.stroke.angle, obs.stroke.impulse, obs.stroke.side, obs.stroke.top)
    return StrokeRecord(player=opponent_id, pocketed=pocketed, id=obs.observation_id, decision=decision,
                        **record_fields(features, stroke))


def fit_opponent(
    opponent_id: str, observations: list[StoredObservation], backend: SimulationBackend, default_table: str,
    min_pots: int = MIN_POTS,
) -> tuple[HumanModel, dict[str, Any]]:
    """The opponent's fitted model and the fit's report (what was used and found, and the
    standard errors of fp's line); ``TooFewStrokes`` below ``min_pots`` pot observations."""
    records, skipped = [], 0
    for stored in observations:
        record = stroke_record(opponent_id, s.ObservationIn.model_validate(stored.body), default_table)
        if record is None:
            skipped += 1
        else:
            records.append(record)
    if not records:
        raise NothingToFit(
            f"opponent {opponent_id!r}: {len(observations)} observations, none of a pot (target_ball and pocket): "
            "nothing to fit")
    require_pots(len(records), f"opponent {opponent_id!r}", min_pots)
    report: dict[str, Any] = {"n_observations": len(observations), "n_pots": len(records), "n_skipped": skipped}
    log = StrokeLog(tuple(records), source=f"opponent {opponent_id}")
    try:
        fit = fit_human_model(strokes=log, backend=backend, player=opponent_id)
    except ValueError as err:
        raise NothingToFit(f"opponent {opponent_id!r}: {len(records)} pot observations, no model from them: {err}") \
            from None
    report["pocket"] = fit.pocket.to_dict() | {"standard_errors": fp_standard_errors(log, fit.model)}
    report["gamma"] = fit.gamma.to_dict() if fit.gamma is not None else {"default": "; ".join(fit.notes)}
    if fit.features is not None:
        report["feature_fit"] = fit.features.to_dict() | {
            "found": [f.to_dict() | {"summary": f.describe()} for f in fit.features.found]}
    return fit.model, report


def fit_job(backend: SimulationBackend, stop: Any, opponent_id: str, observations: list[StoredObservation],
            default_table: str, min_pots: int = MIN_POTS) -> tuple[HumanModel, dict[str, Any]]:
    """``fit_opponent`` as an executor job (``services.pool``: in a plan worker)."""
    return fit_opponent(opponent_id, observations, backend, default_table, min_pots)

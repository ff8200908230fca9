"""Fitting an opponent's human model from the observations the service stored (SPEC §7,
``POST /v1/opponents/{id}/fit``).  The fitting is planner.human_fit's; this module only turns
observations into its stroke log and its result into the stored model.

An observation of a pot (``target_ball`` and ``pocket`` given) becomes one stroke record:
the shot's d1, d2 and cut angle θc on the table just before the stroke (planner.shots, the
ghost-ball geometry), whether the target went in without a foul, and the decision (the
table, the player's group, the chosen ball and pocket).  Safeties (no target) carry no
difficulty and no pot choice: they are counted and skipped.

- fp (16)/(17): ``fit_pocket_model`` on those records (it needs pocketed and missed
  strokes); otherwise fp stays the default and the report says why.
- γh (18): ``fit_gamma`` on their decisions, under the fitted fp; otherwise the default.
The execution noise and κh's coefficients stay the shipped defaults.
"""

from __future__ import annotations

import math
from typing import Any

from planner.human_data import Decision, StrokeLog, StrokeRecord
from planner.human_fit import fit_gamma, fit_pocket_model
from planner.human_model import HumanModel
from planner.shots import candidate_shots
from services import schemas as s
from services.storage import StoredObservation
from workers.backend import SimulationBackend


class NothingToFit(ValueError):
    """No stored observation of the opponent is a pot."""


def stroke_record(opponent_id: str, obs: s.ObservationIn, default_table: str) -> StrokeRecord | None:
    """The stroke record of a pot observation; None for a safety."""
    if obs.target_ball is None or obs.pocket is None:
        return None
    game = s.observation_check(obs, default_table)
    shots = candidate_shots(game.table, game.state, [obs.target_ball])
    (row,) = [k for k in range(len(shots)) if shots.pocket[k] == obs.pocket]
    d1, d2, cut = float(shots.d1[row]), float(shots.d2[row]), float(shots.cut_angle[row])
    if not all(math.isfinite(v) for v in (d1, d2, cut)):
        return None
    decision = Decision(
        table=game.table.name, balls=game.state.to_dict(), group=obs.state.groups[obs.state.to_move],
        ball=obs.target_ball, pocket=obs.pocket,
    )
    pocketed = obs.target_ball in obs.outcome.pocketed and not obs.outcome.foul
    return StrokeRecord(player=opponent_id, d1=d1, d2=d2, theta_c=cut, pocketed=pocketed,
                        id=obs.observation_id, decision=decision)


def fit_opponent(
    opponent_id: str, observations: list[StoredObservation], backend: SimulationBackend, default_table: str
) -> tuple[HumanModel, dict[str, Any]]:
    """The opponent's fitted model and the fit's report (what was used and found)."""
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
    log = StrokeLog(tuple(records), source=f"opponent {opponent_id}")
    default = HumanModel()
    report: dict[str, Any] = {"n_observations": len(observations), "n_pots": len(records), "n_skipped": skipped}
    try:
        pocket = fit_pocket_model(log)
    except ValueError as err:
        fp, report["pocket"] = default.fp, {"default": str(err)}
    else:
        fp, report["pocket"] = pocket.fp, pocket.to_dict()
    model = HumanModel(fp=fp, coeffs=default.coeffs, skill=default.skill)
    try:
        gamma = fit_gamma(log, model, backend)
    except ValueError as err:
        report["gamma"] = {"default": str(err)}
        return HumanModel(gamma=default.gamma, fp=fp, coeffs=default.coeffs, skill=default.skill), report
    report["gamma"] = gamma.to_dict()
    return HumanModel(gamma=gamma.gamma, fp=fp, coeffs=default.coeffs, skill=default.skill), report

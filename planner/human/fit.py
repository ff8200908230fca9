"""Fitting the human model offline (SPEC §7; paper §IV): the human stroke difficulty κh
from the two psychological experiments, eqs. (12)–(15); a player's pocket probability
Ph = fp(κh) from recorded strokes, eqs. (16)–(17), with the paper's comparison of AAD, κ
and κh (Tables III/IV, Fig. 4); the discount γh by maximum likelihood from recorded
decisions, eq. (18) (Fig. 5); the whole model from whatever data is given, written with
its plots (``fit_human_model``, ``write_fit``: what ``robopool fit`` runs).

This module is the pipeline and the model file; the fits are ``kappa_fit`` (κh),
``pocket_fit`` (fp) and ``gamma_fit`` (γh), the figures ``plots``.

Larger κ means easier, for every form and measure here.  Everything returns plain numbers
and dataclasses with ``to_dict()``.

Decisions where the paper is silent (docs/human-data.md explains them at length):

- κp in κ2 and κ4 is a constant offset.  Every cost below is invariant to adding a
  constant to κ, so κp cannot be identified from the experiments: it is fixed at 0, and
  κ2/κ4 are reported with κ1's/κ3's fit (``equivalent_to``).
- Γ2 compares β_k,25 with the *predicted absolute rank* κ̂_k of a Thurstone observer:
  a participant perceives κ_k + ε_k, ε_k ~ N(0, (s · std_k κ)²), and ranks each set by
  it; κ̂_k is the expected absolute rank of scenario k over the sets it was ranked in,
  computed exactly as β_k is from the data.  The relative noise s is a fitted parameter.
  (``rank_map="affine"`` instead maps κ affinely onto the rank scale, closed form.)
- The two stages: stage 1 minimises Γ1 (13) globally; stage 2 minimises Γ2 (14)
  starting from stage 1's population, optionally (``gamma1_slack``) only over
  parameters with Γ1 within the slack of the stage-1 optimum.  Default: no slack
  constraint — Γ1's relative-rank term fits the noise of α, and holding stage 2 near
  its optimum kept the generating parameters out of reach in the recovery tests.
- Rankings fix κ only up to an increasing transform.  κ5 → κ5^s (all exponents times s)
  changes no choice and no relative rank, so κ5's exponent scale is pinned by
  c1 + c2 = ``KAPPA5_DISTANCE_EXPONENT_SUM`` (0.71, as in (15)); likewise the a's of
  κ1–κ4 are reported scaled to max |a_i| = 1.
- The winner: the paper takes the lowest Γ2.  Paper-sized experiments (12 ranked
  scenarios) cannot tell the forms apart that way — κ1 and κ3 have twice κ5's free
  parameters and fit the noise of β — so the default ``criterion="bic"`` ranks forms by
  Γ2/σ̂² + k ln N: σ̂² the mean bootstrap variance of β_k,25 (participants resampled), k
  the free parameters (the noise s included), N the ranked scenarios.
  ``criterion="gamma2"`` is the paper's rule.
- fp is the capped line min(ceiling, slope · κh + intercept) (``planner.shots.probability.
  PocketProbabilityMap``), in κh units: least squares on the 11 bin means weighted by
  their counts (the paper's way, ceiling 1), then, by default, maximum likelihood on the
  strokes with a lapse rate λ, ceiling 1 − λ (``pocket_fit.fit_capped_line_mle``).
"""


from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from planner.human.data.experiments import Experiment1, Experiment2
from planner.human.data.strokes import StrokeLog
from planner.human.feature_fit import FeatureFit, fit_features
from planner.human.gamma_fit import GAMMA_GRID, GammaFit, fit_gamma
from planner.human.kappa_fit import HumanDifficultyFit, fit_human_difficulty
from planner.human.model import HumanModel, ModelFieldError
from planner.human.plots import plot_gamma_likelihood, plot_pocket_probability, plot_rank_fit
from planner.human.pocket_fit import PocketFit, fit_pocket_model
from planner.human.sigma_fit import SigmaFit, fit_sigma_theta
from planner.shots.difficulty import (
    HumanDifficultyCoeffs,
)


@dataclass(frozen=True)
class HumanModelFit:
    """A fitted human model and the fits it came from (any of them may be absent:
    the model then keeps the default for that part, and ``notes`` says so)."""

    model: HumanModel
    player: str | None
    difficulty: HumanDifficultyFit | None
    pocket: PocketFit | None
    gamma: GammaFit | None
    notes: tuple[str, ...] = ()
    baseline: SigmaFit | None = None  # the "no human model" baseline: one σθ fitted to the same strokes
    features: FeatureFit | None = None  # the weaknesses by stroke feature (``feature_fit``), when the strokes carry them

    def to_dict(self) -> dict[str, Any]:
        return {
            "player": self.player, "model": self.model.to_dict(),
            "difficulty_fit": None if self.difficulty is None else self.difficulty.to_dict(),
            "pocket_fit": None if self.pocket is None else self.pocket.to_dict(),
            "gamma_fit": None if self.gamma is None else self.gamma.to_dict(),
            "baseline_fit": None if self.baseline is None else self.baseline.to_dict(),
            "feature_fit": None if self.features is None else self.features.to_dict(),
            "notes": list(self.notes),
        }


def fit_human_model(
    *,
    strokes: StrokeLog | None = None,
    experiments: tuple[Experiment1, Experiment2] | None = None,
    backend=None,
    player: str | None = None,
    seed: int = 0,
    base: HumanModel | None = None,
    maxiter: int = 60,
    gammas=GAMMA_GRID,
    features: bool = True,
) -> HumanModelFit:
    """Fit what the data allows, on top of ``base`` (default ``HumanModel()``):

    1. κh's coefficients from ``experiments`` (§IV-1).  The planner evaluates κh in the
       κ5 form, so it takes the κ5 row even when another form wins (noted).
    2. fp from ``strokes`` of ``player`` (needed when the log holds several players),
       with that κh (§IV-2).
    3. γh (18) from the decisions recorded in those strokes, under that κh and fp; needs
       a simulation ``backend``.
    4. The baseline's constant σθ (``sigma_fit``) from the same strokes, when they record
       their AAD.

    Between 2 and 3, with ``features`` and strokes that carry their features: the
    weaknesses by stroke feature (``feature_fit.fit_features``); where any is found, the
    model takes them and the fp fitted with them (the geometric fp otherwise).
    """
    if strokes is None and experiments is None:
        raise ValueError("nothing to fit: give a stroke log, experiment files or both")
    model = base or HumanModel()
    notes: list[str] = []
    difficulty = pocket = gamma = baseline = feature_fit = None
    if experiments is not None:
        difficulty = fit_human_difficulty(*experiments, seed=seed, maxiter=maxiter)
        k5 = next((f for f in difficulty.forms if f.form == "kappa5"), None)
        if difficulty.winner != "kappa5":
            notes.append(f"{difficulty.winner} fits the experiments best; the planner uses the κ5 form, fitted too")
        model = replace(model, coeffs=HumanDifficultyCoeffs(**k5.params))
    else:
        notes.append("no experiments: κh keeps its coefficients (eq. (15) by default)")
    if strokes is not None:
        if player is None and len(strokes.players) > 1:
            raise ValueError(f"{strokes.source}: field 'player': the log holds several players "
                             f"{list(strokes.players)}; choose one")
        log = strokes.for_player(player or strokes.players[0])
        player = log.players[0]
        c = model.coeffs
        pocket = fit_pocket_model(log, kappa_params={"c1": c.c1, "c2": c.c2, "c30": c.c30, "c31": c.c31})
        model = replace(model, fp=pocket.fp)
        if features and not log.has_features:
            notes.append("the strokes carry no features (a log from before they were kept): the geometric model only")
        elif features:
            found = fit_features(log, model.coeffs, start=pocket.fp)
            if found.found:
                model = replace(model, fp=found.fp, weaknesses=found.weaknesses)
            feature_fit = found
        if not any(s.decision is not None for s in log.strokes):
            notes.append("no recorded decisions: γh keeps its default")
        elif backend is None:
            notes.append("no simulation backend: γh keeps its default")
        else:
            gamma = fit_gamma(log, model, backend, gammas=gammas)
            model = replace(model, gamma=gamma.gamma)
        if np.isfinite(log.arrays()["aad"]).any():
            try:
                baseline = fit_sigma_theta(log)
            except ValueError as err:  # the comparison arm's σθ: optional, the model stands without it
                notes.append(f"no baseline σθ: {err}")
    else:
        notes.append("no stroke log: fp and γh keep their defaults")
    return HumanModelFit(model, player, difficulty, pocket, gamma, tuple(notes), baseline, feature_fit)
MODEL_FILE = "model.json"
FIGURES = {"pocket": "fig4_pocket_probability.png", "gamma": "fig5_gamma_likelihood.png",
           "difficulty": "difficulty_ranks.png"}


def write_fit(fit: HumanModelFit, out: str | Path) -> dict[str, Path]:
    """Write the model JSON and the plots of what was fitted into folder ``out``; each
    file goes to a temporary name first and is renamed into place, the model last, so
    a failure leaves no partial file.  Returns the paths by name."""
    d = Path(out)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{d}:0: field '(directory)': cannot create the output folder ({err})") from None
    written: dict[str, Path] = {}
    plots = (("pocket", fit.pocket, plot_pocket_probability),
             ("difficulty", fit.difficulty, plot_rank_fit))
    for name, part, draw in plots:
        if part is not None:
            written[name] = _atomic(d / FIGURES[name], lambda tmp, part=part, draw=draw: draw(part, tmp))
    if fit.gamma is not None:
        g = fit.gamma
        written["gamma"] = _atomic(d / FIGURES["gamma"], lambda tmp: plot_gamma_likelihood(
            g.gammas, np.array(g.share), tmp, title=f"MLE of γh (18), player {fit.player}: {g.n_decisions} decisions"))
    text = json.dumps(fit.to_dict(), indent=2, allow_nan=False) + "\n"
    written["model"] = _atomic(d / MODEL_FILE, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return written


def load_model(path: str | Path) -> HumanModel:
    """The fitted HumanModel of a ``model.json`` that ``write_fit`` wrote (``robopool fit
    --out DIR``: pass DIR/model.json or DIR).  Errors name the file and the field."""
    p = Path(path)
    if p.is_dir():
        p = p / MODEL_FILE
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{p}:0: field '(file)': no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{p}:0: field '(file)': cannot read ({err})") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{p}:{err.lineno}: field '(file)': not valid JSON ({err.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("model"), dict):
        raise ValueError(f"{p}:1: field 'model': missing; expected the model.json of `robopool fit`")  # noqa: TRY004
    try:
        return HumanModel.from_dict(data["model"])
    except ModelFieldError as err:
        raise ValueError(f"{p}:1: field 'model.{err.field}': {err.problem}") from None


def load_baseline_sigma(path: str | Path) -> float | None:
    """The baseline's fitted σθ (rad) in a ``model.json`` (``baseline_fit``), None when the
    fit had no AADs to fit it on."""
    p = Path(path)
    data = json.loads((p / MODEL_FILE if p.is_dir() else p).read_text(encoding="utf-8"))
    fit = data.get("baseline_fit") if isinstance(data, dict) else None
    return None if not fit else float(fit["sigma_theta"])


def _atomic(path: Path, write: Callable[[Path], Any]) -> Path:
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path

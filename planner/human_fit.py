"""Fitting the human model offline (SPEC §7; paper §IV): the human stroke difficulty κh
from the two psychological experiments, eqs. (12)–(15); a player's pocket probability
Ph = fp(κh) from recorded strokes, eqs. (16)–(17), with the paper's comparison of AAD, κ
and κh (Tables III/IV, Fig. 4); the discount γh by maximum likelihood from recorded
decisions, eq. (18) (Fig. 5); the whole model from whatever data is given, written with
its plots (``fit_human_model``, ``write_fit``: what ``robopool fit`` runs).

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
- fp is the capped line min(1, slope · κh + intercept) (``planner.probability.
  PocketProbabilityMap``), in κh units: least squares on the 11 bin means weighted by
  their counts (the paper's way), then, by default, maximum likelihood on the strokes.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.polynomial.hermite_e import hermegauss
from scipy.optimize import differential_evolution, least_squares, minimize
from scipy.special import ndtr

from physics import DEFAULT_PARAMS, Params, Table, TableState
from planner.agents import ModelHuman
from planner.difficulty import (
    HUMAN_DIFFICULTY_DEFAULT,
    HumanDifficultyCoeffs,
    expert_difficulty,
    human_difficulty,
)
from planner.human_data import (
    GROUPS,
    TRIM_PROPORTION,
    Decision,
    Experiment1,
    Experiment2,
    StrokeLog,
    average_ranks,
)
from planner.human_model import ChoiceTerms, HumanModel, ModelFieldError
from planner.probability import PocketProbabilityMap
from planner.rules import GameState

FORMS = ("kappa1", "kappa2", "kappa3", "kappa4", "kappa5")

PARAM_NAMES: dict[str, tuple[str, ...]] = {
    "kappa1": ("a1", "a2", "a3", "c1", "c2", "c30", "c31"),
    "kappa2": ("a1", "a2", "a3", "c1", "c2", "c30", "c31", "kappa_p"),
    "kappa3": ("a1", "a2", "a3", "c1", "c2", "c30", "c31"),
    "kappa4": ("a1", "a2", "a3", "c1", "c2", "c30", "c31", "kappa_p"),
    "kappa5": ("c1", "c2", "c30", "c31"),
}

#: Search box of the fit, per parameter (κp is not searched: see the module docstring).
#: The a's only matter up to a common positive factor, so [−1, 1] loses nothing.  κ5's
#: c2 is not searched either: c2 = KAPPA5_DISTANCE_EXPONENT_SUM − c1.
BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "kappa1": {"a1": (-1, 1), "a2": (-1, 1), "a3": (-1, 1), "c1": (-3, 3), "c2": (-3, 3),
               "c30": (0, 5), "c31": (-3, 5)},
    "kappa3": {"a1": (-1, 1), "a2": (-1, 1), "a3": (-1, 1), "c1": (-3, 3), "c2": (-3, 3),
               "c30": (-5, 10), "c31": (-10, 10)},
    "kappa5": {"c1": (-0.71, 1.42), "c30": (-5, 15), "c31": (-15, 15)},
}
#: The fitted form for the forms equal to another one up to the offset κp.
EQUIVALENT = {"kappa2": "kappa1", "kappa4": "kappa3"}
#: Free parameters per form (BIC): the a's count one less (common scale), κp counts
#: although the data cannot fix it, κ5's exponent scale is pinned; + 1 for the noise s.
FREE_PARAMS = {"kappa1": 6, "kappa2": 7, "kappa3": 6, "kappa4": 7, "kappa5": 3}
#: Decision: κ5's exponent scale, c1 + c2, as in eq. (15).
KAPPA5_DISTANCE_EXPONENT_SUM = 0.71
#: log10 of the relative perception noise s of the Thurstone rank map.
LOG_NOISE_BOUNDS = (-2.0, 1.0)
#: δ of (13): the cost of one mismatched pair.
MISMATCH_PENALTY = 2.0
CRITERIA = ("bic", "gamma2")
_BOOTSTRAP = 200

EQ15_PARAMS = {"c1": HUMAN_DIFFICULTY_DEFAULT.c1, "c2": HUMAN_DIFFICULTY_DEFAULT.c2,
               "c30": HUMAN_DIFFICULTY_DEFAULT.c30, "c31": HUMAN_DIFFICULTY_DEFAULT.c31}

_INVALID = 1.0e6  # cost of parameters giving a non-finite or constant κ
_N_BINS = 11
_QUADRATURE_NODES = 10


# --------------------------------------------------------------------------- κ forms (12)


def _split(params: Sequence[float] | np.ndarray, n: int) -> list[np.ndarray]:
    p = np.asarray(params, dtype=np.float64)
    if p.shape[0] != n:
        raise ValueError(f"expected {n} parameters, got {p.shape[0]}")
    if p.ndim == 1:
        return [np.float64(v) for v in p]
    return [row.reshape(row.shape + (1,)) for row in p]


def _args(d1, d2, theta_c) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (np.asarray(d1, dtype=np.float64), np.asarray(d2, dtype=np.float64),
            np.asarray(theta_c, dtype=np.float64))


def kappa1(params, d1, d2, theta_c) -> np.ndarray:
    """κ1 = a1 d1^c1 + a2 d2^c2 + a3 θc^(c30 + c31 θc) — eq. (12).

    ``params`` = (a1, a2, a3, c1, c2, c30, c31), shape (7,) or (7, S) for S parameter sets;
    d1, d2 (m) and θc (rad) broadcast together to shape (K,).  Returns (K,) or (S, K).
    """
    a1, a2, a3, c1, c2, c30, c31 = _split(params, 7)
    d1, d2, th = _args(d1, d2, theta_c)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return a1 * d1**c1 + a2 * d2**c2 + a3 * th ** (c30 + c31 * th)


def kappa2(params, d1, d2, theta_c) -> np.ndarray:
    """κ2 = κ1 + κp — eq. (12); ``params`` = κ1's seven and κp, a constant offset."""
    p = np.asarray(params, dtype=np.float64)
    _split(p, 8)
    return kappa1(p[:7], d1, d2, theta_c) + (p[7] if p.ndim == 1 else p[7][:, None])


def kappa3(params, d1, d2, theta_c) -> np.ndarray:
    """κ3 = a1 d1^c1 + a2 d2^c2 + a3 cos(θc)^(c30 + c31 θc) — eq. (12); shapes as κ1."""
    a1, a2, a3, c1, c2, c30, c31 = _split(params, 7)
    d1, d2, th = _args(d1, d2, theta_c)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return a1 * d1**c1 + a2 * d2**c2 + a3 * np.cos(th) ** (c30 + c31 * th)


def kappa4(params, d1, d2, theta_c) -> np.ndarray:
    """κ4 = κ3 + κp — eq. (12); ``params`` = κ3's seven and κp, a constant offset."""
    p = np.asarray(params, dtype=np.float64)
    _split(p, 8)
    return kappa3(p[:7], d1, d2, theta_c) + (p[7] if p.ndim == 1 else p[7][:, None])


def kappa5(params, d1, d2, theta_c) -> np.ndarray:
    """κ5 = cos(θc)^(c30 + c31 θc) / (d1^c1 · d2^c2) — eq. (12), the form of (15), evaluated
    by ``planner.difficulty.human_difficulty``.

    ``params`` = (c1, c2, c30, c31), shape (4,) or (4, S); shapes as κ1.
    """
    c1, c2, c30, c31 = _split(params, 4)
    return human_difficulty(*_args(d1, d2, theta_c), HumanDifficultyCoeffs(c1, c2, c30, c31))


KAPPA_FORMS: dict[str, Callable[..., np.ndarray]] = {
    "kappa1": kappa1, "kappa2": kappa2, "kappa3": kappa3, "kappa4": kappa4, "kappa5": kappa5,
}


def params_vector(form: str, params: Mapping[str, float] | Sequence[float]) -> np.ndarray:
    """A form's parameters as a vector in ``PARAM_NAMES[form]`` order (from a name->value
    mapping or a sequence); a missing ``kappa_p`` is 0."""
    if form not in KAPPA_FORMS:
        raise ValueError(f"unknown kappa form {form!r}; choose one of {list(FORMS)}")
    names = PARAM_NAMES[form]
    if isinstance(params, Mapping):
        unknown = set(params) - set(names)
        if unknown:
            raise ValueError(f"{form}: unknown parameter(s) {sorted(unknown)}; expected {list(names)}")
        missing = [n for n in names if n not in params and n != "kappa_p"]
        if missing:
            raise ValueError(f"{form}: missing parameter(s) {missing}")
        vec = [float(params.get(n, 0.0)) for n in names]
    else:
        vec = [float(v) for v in params]
        if len(vec) != len(names):
            raise ValueError(f"{form}: expected {len(names)} parameters {list(names)}, got {len(vec)}")
    if not all(math.isfinite(v) for v in vec):
        raise ValueError(f"{form}: parameters must be finite, got {vec}")
    return np.array(vec)


def kappa(form: str, params: Mapping[str, float] | Sequence[float] | np.ndarray, d1, d2, theta_c) -> np.ndarray:
    """Evaluate form ``form`` of (12); ``params`` a mapping by name, a vector, or a
    (n_params, S) array of S parameter sets."""
    p = np.asarray(params, dtype=np.float64) if isinstance(params, np.ndarray) and params.ndim == 2 \
        else params_vector(form, params)
    return KAPPA_FORMS[form](p, d1, d2, theta_c)


# --------------------------------------------------------------------------- costs (13), (14)


class _Costs:
    """The two costs, vectorised over parameter sets (columns of a (n, S) array)."""

    def __init__(self, form: str, exp1: Experiment1, exp2: Experiment2, rank_map: str) -> None:
        if rank_map not in ("thurstone", "affine"):
            raise ValueError(f"rank_map must be 'thurstone' or 'affine', got {rank_map!r}")
        if len(exp2.scenarios) < 3:
            raise ValueError(f"{exp2.source}: need at least 3 ranked scenarios to fit, got {len(exp2.scenarios)}")
        self.f = KAPPA_FORMS[form]
        self.rank_map = rank_map
        self.a, self.b, self.choice = exp1.arrays()
        self.s2 = exp2.arrays()
        self.alpha = exp2.relative_ranks()
        self.beta = exp2.trimmed_ranks(TRIM_PROPORTION)
        n = len(exp2.scenarios)
        counts: dict[str, int] = {}
        for r in exp2.rankings:
            counts[r.set_id] = counts.get(r.set_id, 0) + 1
        sets = exp2.sets()
        # absolute-rank values b a position can map to, over all set sizes
        values = {g: 1.0 + (n - 1) * np.arange(len(idx)) / (len(idx) - 1) for g, idx in sets.items()}
        self.support = np.unique(np.round(np.concatenate(list(values.values())), 12))
        # sets grouped by size: (members (G, m), rankings per set (G,), support index of
        # each position (m,), one-hot members -> scenarios (G·m, N))
        by_size: dict[int, list[str]] = {}
        for g, idx in sets.items():
            by_size.setdefault(len(idx), []).append(g)
        self.groups = []
        for m, names in sorted(by_size.items()):
            members = np.array([sets[g] for g in names])
            onehot = np.zeros((members.size, n))
            onehot[np.arange(members.size), members.ravel()] = 1.0
            where = np.searchsorted(self.support, np.round(values[names[0]], 12))
            self.groups.append((members, np.array([counts[g] for g in names], dtype=np.float64), where, onehot))
        self.n_obs = np.zeros(n)
        for members, count, _, _ in self.groups:
            np.add.at(self.n_obs, members, count[:, None])
        nodes, weights = hermegauss(_QUADRATURE_NODES)
        self.nodes, self.node_weights = nodes, weights / math.sqrt(2.0 * math.pi)

    def kappas(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        ka = self.f(x, self.a[:, 0], self.a[:, 1], self.a[:, 2])
        kb = self.f(x, self.b[:, 0], self.b[:, 1], self.b[:, 2])
        k2 = self.f(x, self.s2[:, 0], self.s2[:, 1], self.s2[:, 2])
        ok = (np.isfinite(ka).all(axis=1) & np.isfinite(kb).all(axis=1) & np.isfinite(k2).all(axis=1)
              & (np.ptp(k2, axis=1) > 1e-12 * (1.0 + np.abs(k2).max(axis=1))))
        return ka, kb, k2, ok

    def mismatches(self, ka: np.ndarray, kb: np.ndarray) -> np.ndarray:
        predicted = np.sign(ka - kb)
        return ((self.choice != 0) & (predicted != self.choice)).sum(axis=1)

    def gamma1(self, x: np.ndarray) -> np.ndarray:
        """(13): 2 per mismatched dominant choice + Σ (α̂_k − α_k)², α̂ = rank of −κ."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64).T).T
        ka, kb, k2, ok = self.kappas(x)
        alpha_hat = average_ranks(-np.where(ok[:, None], k2, 0.0))
        cost = MISMATCH_PENALTY * self.mismatches(ka, kb) + ((alpha_hat - self.alpha) ** 2).sum(axis=1)
        return np.where(ok, cost, _INVALID)

    def predicted_ranks(self, k2: np.ndarray, log_noise: np.ndarray | None) -> np.ndarray:
        """κ̂_k, (S, N): the Thurstone observer's expected 25 %-trimmed absolute rank, or the
        affine map.

        Thurstone: given its own noise ε_k = z, scenario k's position in a set is 1 plus a
        sum of independent Bernoullis, P(l easier) = Φ((κ_l − κ_k)/σ − z); integrating z
        (Gauss–Hermite) gives the distribution of its position in each set, mixed over the
        sets by their number of rankings; κ̂_k is that distribution's trimmed mean, the
        population value of the β_k,25 computed from the data.
        """
        if self.rank_map == "affine":
            kc = k2 - k2.mean(axis=1, keepdims=True)
            slope = (kc * (self.beta - self.beta.mean())).sum(axis=1) / (kc**2).sum(axis=1)
            slope = np.minimum(slope, 0.0)  # larger κ (easier) must not map to a larger rank
            return self.beta.mean() + slope[:, None] * kc
        sigma = (10.0**log_noise * k2.std(axis=1))[:, None, None, None]
        probs = np.zeros(k2.shape + (self.support.size,))
        for members, count, where, onehot in self.groups:
            kk = k2[:, members]  # [s, g, k]
            m = members.shape[1]
            q = ndtr((kk[:, :, None, :] - kk[:, :, :, None])[..., None] / sigma[..., None] - self.nodes)
            q[:, :, np.arange(m), np.arange(m), :] = 0.0  # [s, g, k, l, z]: P(l seen easier than k | z)
            dist = np.zeros(q.shape[:3] + (self.nodes.size, m))  # [s, g, k, z, position − 1]
            dist[..., 0] = 1.0
            for l in range(m):
                ql = q[:, :, :, l, :, None]
                step = dist * (1.0 - ql)
                step[..., 1:] += dist[..., :-1] * ql
                dist = step
            pos = np.einsum("sgkzp,z,g->sgkp", dist, self.node_weights, count)
            probs[:, :, where] += np.einsum("sjp,jn->snp", pos.reshape(pos.shape[0], -1, m), onehot)
        probs /= self.n_obs[None, :, None]
        upper = np.cumsum(probs, axis=2)
        lower = upper - probs
        p = TRIM_PROPORTION
        share = np.clip(np.minimum(upper, 1.0 - p) - np.maximum(lower, p), 0.0, None)
        return (share * self.support).sum(axis=2) / (1.0 - 2.0 * p)

    def gamma2(self, x: np.ndarray) -> np.ndarray:
        """(14): Σ (κ̂_k − β_k,25)²; for the Thurstone map the last row of x is log10 s."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64).T).T
        if self.rank_map == "thurstone":
            x, log_noise = x[:-1], x[-1]
        else:
            log_noise = None
        _, _, k2, ok = self.kappas(x)
        k2 = np.where(ok[:, None], k2, np.arange(k2.shape[1], dtype=np.float64))
        cost = ((self.predicted_ranks(k2, log_noise) - self.beta) ** 2).sum(axis=1)
        return np.where(ok, cost, _INVALID)


@dataclass(frozen=True)
class FormFit:
    """One row of Table II: the fitted parameters of one form of (12), its costs (13)/(14)
    and its selection score (the BIC of the module docstring, or Γ2)."""

    form: str
    params: dict[str, float]
    gamma1: float
    gamma2: float
    gamma1_stage1: float
    mismatches: int
    noise: float | None
    predicted_ranks: tuple[float, ...]
    score: float = math.nan
    equivalent_to: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "form": self.form, "params": dict(self.params), "gamma1": self.gamma1, "gamma2": self.gamma2,
            "gamma1_stage1": self.gamma1_stage1, "mismatched_pairs": self.mismatches,
            "perception_noise": self.noise, "score": _json_float(self.score),
            "predicted_ranks": list(self.predicted_ranks), "equivalent_to": self.equivalent_to,
        }


@dataclass(frozen=True)
class HumanDifficultyFit:
    """The result of the two-stage fit: every form's row and the winner (lowest score)."""

    forms: tuple[FormFit, ...]
    winner: str
    rank_map: str
    criterion: str
    rank_variance: float
    observed_ranks: tuple[float, ...]
    relative_ranks: tuple[float, ...]
    n_pairs: int
    seed: int

    @property
    def best(self) -> FormFit:
        return next(f for f in self.forms if f.form == self.winner)

    def kappa(self, d1, d2, theta_c) -> np.ndarray:
        """The winning κh at the given shots (shapes broadcast)."""
        return kappa(self.winner, self.best.params, d1, d2, theta_c)

    def coeffs(self) -> HumanDifficultyCoeffs:
        """The winner as ``planner.difficulty`` coefficients (only when it is κ5)."""
        if self.winner != "kappa5":
            raise ValueError(f"the winning form is {self.winner}, not kappa5: no HumanDifficultyCoeffs")
        return HumanDifficultyCoeffs(**self.best.params)

    def to_dict(self) -> dict[str, Any]:
        return {
            "winner": self.winner, "params": dict(self.best.params), "rank_map": self.rank_map,
            "criterion": self.criterion, "rank_variance": self.rank_variance,
            "observed_ranks_trimmed": list(self.observed_ranks), "relative_ranks": list(self.relative_ranks),
            "n_pairs": self.n_pairs, "seed": self.seed, "forms": [f.to_dict() for f in self.forms],
        }


def rank_variance(exp2: Experiment2, seed: int = 0, n_boot: int = _BOOTSTRAP) -> float:
    """σ̂²: the bootstrap variance of β_k,25 (participants resampled with replacement, each
    with all their rankings), averaged over the scenarios.  0 with a single participant."""
    by: dict[str, list] = {}
    for r in exp2.rankings:
        by.setdefault(r.participant, []).append(r)
    people = list(by.values())
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(n_boot):
        pick = rng.integers(0, len(people), len(people))
        rankings = tuple(r for i in pick for r in people[i])
        draws.append(Experiment2(exp2.scenarios, rankings, exp2.source).trimmed_ranks())
    return float(np.var(np.array(draws), axis=0).mean())


def _expand(form: str, x: np.ndarray) -> np.ndarray:
    """Search vector(s) (n_free, S) -> the form's full parameters (n, S): κ5 gains c2."""
    if form != "kappa5":
        return x
    return np.concatenate([x[:1], KAPPA5_DISTANCE_EXPONENT_SUM - x[:1], x[1:]])


def _normalise(form: str, x: np.ndarray) -> np.ndarray:
    """Scale the a's so max |a_i| = 1 (no cost changes under a positive factor on κ)."""
    if form == "kappa5":
        return x
    m = np.abs(x[:3]).max()
    return np.concatenate([x[:3] / m, x[3:]]) if m > 0 else x


def _fit_form(form: str, costs: _Costs, seed: int, maxiter: int, popsize: int, slack: float | None) -> FormFit:
    """Both stages for one form, by differential evolution (seeded, vectorised over the
    population): stage 1 on Γ1; stage 2, started from stage 1's population, on Γ2 with
    Γ1 ≤ Γ1* + slack as a penalty."""
    bounds = list(BOUNDS[form].values())
    thurstone = costs.rank_map == "thurstone"

    def stage1_cost(x: np.ndarray) -> np.ndarray:
        return costs.gamma1(_expand(form, np.atleast_2d(np.asarray(x, dtype=np.float64).T).T))

    stage1 = differential_evolution(
        stage1_cost, bounds, seed=seed, maxiter=maxiter, popsize=popsize, tol=0.0, polish=False,
        vectorized=True, updating="deferred", init="latinhypercube",
    )
    best1 = float(stage1.fun)
    limit = math.inf if slack is None else best1 + slack

    def stage2_cost(x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=np.float64).T).T
        p = _expand(form, x[:-1] if thurstone else x)
        g1 = costs.gamma1(p)
        g2 = costs.gamma2(np.concatenate([p, x[-1:]]) if thurstone else p)
        if slack is None:
            return np.where(g1 >= _INVALID, _INVALID, g2)
        return g2 + _INVALID * np.maximum(g1 - limit, 0.0)

    bounds2 = bounds + ([LOG_NOISE_BOUNDS] if thurstone else [])
    init = stage1.population
    if thurstone:
        rng = np.random.default_rng(seed)
        init = np.column_stack([init, rng.uniform(*LOG_NOISE_BOUNDS, size=len(init))])
    stage2 = differential_evolution(
        stage2_cost, bounds2, seed=seed + 1, maxiter=2 * maxiter, tol=0.0, polish=False,
        vectorized=True, updating="deferred", init=init,
    )
    x = stage2.x
    params = _normalise(form, _expand(form, (x[:-1] if thurstone else x)[:, None])[:, 0])
    col = params[:, None]
    full = np.concatenate([col, x[-1:, None]]) if thurstone else col
    ka, kb, k2, _ = costs.kappas(col)
    predicted = costs.predicted_ranks(k2, x[-1:] if thurstone else None)[0]
    return FormFit(
        form=form,
        params={n: float(v) for n, v in zip(PARAM_NAMES[form], params, strict=True)},
        gamma1=float(costs.gamma1(col)[0]),
        gamma2=float(costs.gamma2(full)[0]),
        gamma1_stage1=best1,
        mismatches=int(costs.mismatches(ka, kb)[0]),
        noise=float(10.0 ** x[-1]) if thurstone else None,
        predicted_ranks=tuple(float(v) for v in predicted),
    )


def fit_human_difficulty(
    exp1: Experiment1,
    exp2: Experiment2,
    *,
    forms: Sequence[str] = FORMS,
    rank_map: str = "thurstone",
    criterion: str = "bic",
    gamma1_slack: float | None = None,
    seed: int = 0,
    maxiter: int = 60,
    popsize: int = 12,
) -> HumanDifficultyFit:
    """The two-stage fit of §IV-1 for each form of (12); the winner has the lowest score
    (``criterion``: "bic" or the paper's "gamma2"; ties: fewer parameters, then the
    earlier form).

    Stage 1: differential evolution on Γ1 (13) — piecewise constant, so no gradients.
    Stage 2: differential evolution (``2 · maxiter`` generations) from stage 1's
    population on Γ2 (14) subject to Γ1 ≤ Γ1* + ``gamma1_slack`` (None: no constraint).
    ``popsize`` × n_params individuals per generation.  Deterministic for a given seed.
    """
    unknown = [f for f in forms if f not in KAPPA_FORMS]
    if unknown or not forms:
        raise ValueError(f"forms must be a non-empty subset of {list(FORMS)}, got {list(forms)}")
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {list(CRITERIA)}, got {criterion!r}")
    if not exp1.pairs:
        raise ValueError(f"{exp1.source}: no scenario pairs")
    variance = rank_variance(exp2, seed)
    if criterion == "bic" and not variance > 0:
        raise ValueError(f"{exp2.source}: criterion 'bic' needs rankings by two or more participants "
                         "(the rank variance is estimated over them); use criterion 'gamma2'")
    fitted: dict[str, FormFit] = {}
    for i, form in enumerate(FORMS):
        base = EQUIVALENT.get(form, form)
        if form not in forms or base in fitted:
            continue
        fitted[base] = _fit_form(base, _Costs(base, exp1, exp2, rank_map), seed + 7 * i, maxiter, popsize, gamma1_slack)
    n_scen = len(exp2.scenarios)
    rows = []
    for form in FORMS:
        if form not in forms:
            continue
        base = EQUIVALENT.get(form, form)
        row = fitted[base]
        k = FREE_PARAMS[form] + (rank_map == "thurstone")
        score = row.gamma2 / variance + k * math.log(n_scen) if criterion == "bic" else row.gamma2
        extra = {"params": {**row.params, "kappa_p": 0.0}, "equivalent_to": base} if base != form else {}
        rows.append(FormFit(**{**row.__dict__, "form": form, "score": score, **extra}))
    winner = min(rows, key=lambda r: (round(r.score, 9), FREE_PARAMS[r.form], FORMS.index(r.form)))
    return HumanDifficultyFit(
        forms=tuple(rows), winner=winner.form, rank_map=rank_map, criterion=criterion, rank_variance=variance,
        observed_ranks=tuple(float(v) for v in exp2.trimmed_ranks()),
        relative_ranks=tuple(float(v) for v in exp2.relative_ranks()),
        n_pairs=len(exp1.pairs), seed=seed,
    )


# --------------------------------------------------------------------------- pocket probability (16), (17)


def pearson_r(x, y) -> float:
    """Pearson's correlation coefficient of two equal-length samples (NaN if either is
    constant or there are fewer than two points)."""
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"pearson_r: x and y differ in length ({x.size} vs {y.size})")
    if x.size < 2:
        return math.nan
    xc, yc = x - x.mean(), y - y.mean()
    denom = math.sqrt(float((xc * xc).sum()) * float((yc * yc).sum()))
    return float((xc * yc).sum() / denom) if denom > 0 else math.nan


@dataclass(frozen=True)
class Line:
    slope: float
    intercept: float

    def to_dict(self) -> dict[str, float]:
        return {"slope": self.slope, "intercept": self.intercept}


def _ols(x: np.ndarray, y: np.ndarray) -> Line | None:
    if x.size < 2 or np.ptp(x) == 0:
        return None
    slope, intercept = np.polyfit(x, y, 1)
    return Line(float(slope), float(intercept))


@dataclass(frozen=True)
class MeasureBins:
    """One difficulty measure (larger = easier) of a player's strokes, normalised by
    (x − lo)/(hi − lo) to [0, 1] and cut into equal bins (empty bins dropped).

    ``r_all`` / ``line_all``: Pearson's r and the least-squares line (normalised units)
    over the bin means; ``r_without_easiest`` / ``line_without_easiest``: the same without
    the bin of the easiest strokes (the highest non-empty bin) — Tables III and IV.
    """

    name: str
    lo: float
    hi: float
    n_strokes: int
    bin_index: tuple[int, ...]
    count: tuple[int, ...]
    mean_difficulty: tuple[float, ...]
    pocket_rate: tuple[float, ...]
    r_all: float
    r_without_easiest: float
    line_all: Line | None
    line_without_easiest: Line | None

    def unnormalised(self, x_norm) -> np.ndarray:
        return self.lo + np.asarray(x_norm) * (self.hi - self.lo)

    def to_dict(self) -> dict[str, Any]:
        return {
            "lo": self.lo, "hi": self.hi, "n_strokes": self.n_strokes,
            "bins": [{"bin": b, "count": n, "mean_difficulty_normalised": x, "pocket_rate": p}
                     for b, n, x, p in zip(self.bin_index, self.count, self.mean_difficulty, self.pocket_rate, strict=True)],
            "pearson_r": _json_float(self.r_all),
            "pearson_r_without_easiest": _json_float(self.r_without_easiest),
            "line": self.line_all.to_dict() if self.line_all else None,
            "line_without_easiest": self.line_without_easiest.to_dict() if self.line_without_easiest else None,
        }


def _json_float(v: float) -> float | None:
    return None if not math.isfinite(v) else v


def bin_measure(name: str, values, pocketed, n_bins: int = _N_BINS) -> MeasureBins:
    """Normalise ``values`` (n,) to [0, 1], cut into ``n_bins`` equal bins, and per bin the
    count, mean normalised difficulty and pocket rate; r and lines as in ``MeasureBins``."""
    x = np.asarray(values, dtype=np.float64).ravel()
    hit = np.asarray(pocketed, dtype=bool).ravel()
    if x.shape != hit.shape:
        raise ValueError(f"{name}: values and pocketed differ in length ({x.size} vs {hit.size})")
    if x.size == 0 or not np.isfinite(x).all():
        raise ValueError(f"{name}: need finite difficulty values for at least one stroke")
    lo, hi = float(x.min()), float(x.max())
    if hi <= lo:
        raise ValueError(f"{name}: every stroke has the same difficulty ({lo}); cannot normalise")
    xn = (x - lo) / (hi - lo)
    b = np.minimum((xn * n_bins).astype(np.int64), n_bins - 1)
    count = np.bincount(b, minlength=n_bins)
    used = np.flatnonzero(count)
    mean_x = np.bincount(b, weights=xn, minlength=n_bins)[used] / count[used]
    rate = np.bincount(b, weights=hit.astype(np.float64), minlength=n_bins)[used] / count[used]
    return MeasureBins(
        name=name, lo=lo, hi=hi, n_strokes=int(x.size),
        bin_index=tuple(int(i) for i in used), count=tuple(int(c) for c in count[used]),
        mean_difficulty=tuple(float(v) for v in mean_x), pocket_rate=tuple(float(v) for v in rate),
        r_all=pearson_r(mean_x, rate), r_without_easiest=pearson_r(mean_x[:-1], rate[:-1]),
        line_all=_ols(mean_x, rate), line_without_easiest=_ols(mean_x[:-1], rate[:-1]),
    )


def fit_capped_line(x, y, weights=None) -> tuple[float, float]:
    """Weighted least squares of y ≈ min(1, slope · x + intercept): (slope, intercept)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=np.float64)
    if x.size < 2 or np.ptp(x) == 0:
        raise ValueError("fit_capped_line: need at least two distinct difficulty values")
    sw = np.sqrt(w)

    def residual(p: np.ndarray) -> np.ndarray:
        return sw * (np.minimum(1.0, p[0] * x + p[1]) - y)

    starts = [np.polyfit(x, y, 1, w=sw)]
    below = y < 1.0
    for q in (0.5, 0.75, 1.0):
        keep = x <= np.quantile(x, q)
        keep &= below if (keep & below).sum() >= 2 else keep
        if keep.sum() >= 2 and np.ptp(x[keep]) > 0:
            starts.append(np.polyfit(x[keep], y[keep], 1, w=sw[keep]))
    best = min((least_squares(residual, s0, method="lm") for s0 in starts), key=lambda r: r.cost)
    return float(best.x[0]), float(best.x[1])


def fit_capped_line_mle(x, hit, start: tuple[float, float], weights=None) -> tuple[float, float]:
    """Maximum likelihood of P(hit) = clip(slope · x + intercept, 0, 1) over the raw
    strokes (Bernoulli; ``hit`` may be fractional, ``weights`` count strokes), from
    ``start``: (slope, intercept).  Probabilities are kept in [1e-9, 1 − 1e-9] so a miss
    where the line is capped costs much but stays finite."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(hit, dtype=np.float64)
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=np.float64)
    eps = 1e-9

    def nll(p: np.ndarray) -> float:
        q = np.clip(p[0] * x + p[1], eps, 1.0 - eps)
        return float(-(w * (y * np.log(q) + (1.0 - y) * np.log1p(-q))).sum())

    best = minimize(nll, np.asarray(start, dtype=np.float64), method="Nelder-Mead",
                    options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000})
    return float(best.x[0]), float(best.x[1])


@dataclass(frozen=True)
class PocketFit:
    """A player's Ph = fp(κh) (16)/(17) and the comparison of the difficulty measures.

    ``fp``: the capped line in κh units, as the planner uses it (``fp.saturation`` is the
    κh where it reaches 1).  ``measures`` maps "aad" (when every stroke has it), "kappa"
    (8) and "kappa_h" to their bins, Pearson's r and regression lines.
    """

    player: str | None
    n_strokes: int
    fp: PocketProbabilityMap
    kappa_form: str
    kappa_params: dict[str, float]
    measures: dict[str, MeasureBins] = field(default_factory=dict)

    def pearson_table(self) -> dict[str, dict[str, float | None]]:
        """{"all": {measure: r}, "without_easiest": {measure: r}} — Tables III and IV."""
        return {
            "all": {k: _json_float(m.r_all) for k, m in self.measures.items()},
            "without_easiest": {k: _json_float(m.r_without_easiest) for k, m in self.measures.items()},
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "player": self.player, "n_strokes": self.n_strokes,
            "fp": {**self.fp.to_dict(), "saturation": _json_float(self.fp.saturation),
                   "kappa_form": self.kappa_form, "kappa_params": dict(self.kappa_params)},
            "pearson": self.pearson_table(),
            "measures": {k: m.to_dict() for k, m in self.measures.items()},
        }


def fit_pocket_model(
    log: StrokeLog,
    *,
    kappa_form: str = "kappa5",
    kappa_params: Mapping[str, float] | None = None,
    n_bins: int = _N_BINS,
    method: str = "mle",
) -> PocketFit:
    """§IV-2 for one player's strokes: bin AAD, κ (8) and κh by normalised difficulty,
    compare them (Pearson's r, Tables III/IV), and fit fp (17) on the κh bins.

    κh is ``kappa_form`` with ``kappa_params`` (default: eq. (15)).  The log must hold
    one player's strokes (``StrokeLog.for_player``), pocketed and missed ones.
    ``method``: "bins" fits the capped line to the κh bin means (weighted by count), as
    the paper's Fig. 4; "mle" (default) refines that by maximum likelihood over the raw
    strokes, which the coarse bins blur (docs/human-data.md has the comparison).
    """
    if method not in ("mle", "bins"):
        raise ValueError(f"method must be 'mle' or 'bins', got {method!r}")
    if len(log.players) != 1:
        raise ValueError(f"{log.source}: strokes of several players {list(log.players)}; choose one")
    if n_bins < 2:
        raise ValueError(f"n_bins must be ≥ 2, got {n_bins}")
    params = dict(EQ15_PARAMS if kappa_params is None else kappa_params)
    cols = log.arrays()
    hit = cols["pocketed"]
    if hit.all() or not hit.any():
        raise ValueError(f"{log.source}: field 'pocketed': every stroke is {'pocketed' if hit.all() else 'missed'}; "
                         "fp needs both outcomes")
    kh = kappa(kappa_form, params, cols["d1"], cols["d2"], cols["theta_c"])
    if not np.isfinite(kh).all():
        raise ValueError(f"{log.source}: κh ({kappa_form}) is not finite for some strokes")
    measures: dict[str, MeasureBins] = {}
    try:
        if np.isfinite(cols["aad"]).all():
            measures["aad"] = bin_measure("aad", cols["aad"], hit, n_bins)
        measures["kappa"] = bin_measure("kappa", expert_difficulty(cols["d1"], cols["d2"], cols["theta_c"]), hit,
                                        n_bins)
        measures["kappa_h"] = mh = bin_measure("kappa_h", kh, hit, n_bins)
    except ValueError as err:
        raise ValueError(f"{log.source}: fields 'd1', 'd2', 'theta_c': {err}") from None
    slope, intercept = fit_capped_line(mh.unnormalised(mh.mean_difficulty), mh.pocket_rate, mh.count)
    if method == "mle":
        slope, intercept = fit_capped_line_mle(kh, hit, (slope, intercept))
    return PocketFit(
        player=log.players[0], n_strokes=len(log.strokes), fp=PocketProbabilityMap(slope, intercept),
        kappa_form=kappa_form, kappa_params={k: float(v) for k, v in params.items()}, measures=measures,
    )


# --------------------------------------------------------------------------- discount γh (18)

#: The γh grid of the maximum-likelihood fit (18).
GAMMA_GRID = np.linspace(0.0, 1.0, 101)


def decision_game(decision: Decision) -> GameState:
    """The game position of a recorded decision: its balls on its table, the chooser to
    move (player 0) with its group, cue ball already placed, no stroke played yet."""
    group = GROUPS[decision.group]
    return GameState(
        table=TableState.from_positions(decision.balls), groups=(group, group.other), to_move=0,
        ball_in_hand=False, strokes=0, is_break=False, winner=None, draw=False, board=Table.preset(decision.table),
    )


@dataclass(frozen=True, eq=False)
class DecisionOptions:
    """One recorded decision as the choice model sees it: the candidate pots (ball,
    pocket (n,)), their Q̃h terms, and ``chosen``, the candidate the player chose (−1
    when it is not among them: mispredicted at every γh)."""

    ball: np.ndarray
    pocket: np.ndarray
    terms: ChoiceTerms
    chosen: int

    def predicted(self, gammas) -> np.ndarray:
        """(G,) the predicted candidate per γh (argmax of Q̃h, ties to the lowest index,
        as ``ChoiceTerms.choose``)."""
        g = np.asarray(gammas, dtype=np.float64)
        return np.argmax(self.terms.ph_now[None, :] * (1.0 + g[:, None] * self.terms.ph_next[None, :]), axis=1)


def decision_options(
    decisions: Sequence[Decision], model: HumanModel, backend, params: Params = DEFAULT_PARAMS
) -> list[DecisionOptions]:
    """The options of every decision under ``model``'s Ph (its γh is not used): one
    noise-free batch per decision (``ModelHuman.options``), so any γh grid is evaluated
    without simulating again.  Decisions with no pot on offer are dropped."""
    human = ModelHuman(model, backend, params)
    out = [options_at(human, decision_game(dec), dec.ball, dec.pocket) for dec in decisions]
    return [o for o in out if o is not None]


def options_at(human: ModelHuman, game: GameState, ball: int, pocket: int) -> DecisionOptions | None:
    """The options ``human`` weighs at ``game`` with the pot (ball, pocket) as the choice
    made; None when no pot is on offer."""
    pots, terms = human.options(game)
    if len(pots) == 0:
        return None
    match = np.flatnonzero((pots.ball == ball) & (pots.pocket == pocket))
    return DecisionOptions(pots.ball, pots.pocket, terms, int(match[0]) if len(match) else -1)


def _argmax_plateau(values: np.ndarray) -> tuple[int, int]:
    """First and last index of the longest run of entries equal to the maximum (the
    first such run on ties)."""
    top = values == values.max()
    best, run_start, best_len = (0, 0), None, 0
    for i, t in enumerate(np.append(top, False)):
        if t and run_start is None:
            run_start = i
        elif not t and run_start is not None:
            if i - run_start > best_len:
                best, best_len = (run_start, i - 1), i - run_start
            run_start = None
    return best


@dataclass(frozen=True)
class GammaFit:
    """(18): L(γh), the share of decisions whose choice the model predicts, on ``gammas``;
    ``gamma`` the estimate — the middle of the longest run of γh at the maximum share (the
    share is piecewise constant in γh, so its maximum is an interval); ``interval`` that
    run's ends; ``covered``: decisions whose choice was among the candidates."""

    gammas: tuple[float, ...]
    share: tuple[float, ...]
    gamma: float
    interval: tuple[float, float]
    n_decisions: int
    covered: int

    @property
    def best_share(self) -> float:
        return max(self.share)

    def to_dict(self) -> dict[str, Any]:
        return {"gamma": self.gamma, "interval": list(self.interval), "best_share": self.best_share,
                "n_decisions": self.n_decisions, "covered": self.covered,
                "gammas": list(self.gammas), "share": list(self.share)}


def gamma_likelihood(options: Sequence[DecisionOptions], gammas=GAMMA_GRID) -> GammaFit:
    """L(γh) over ``gammas`` (sorted, in [0, 1]) and its maximiser (18)."""
    g = np.asarray(gammas, dtype=np.float64)
    if g.ndim != 1 or g.size == 0 or not np.all(np.diff(g) > 0) or g[0] < 0 or g[-1] > 1:
        raise ValueError("gammas must be a non-empty increasing grid in [0, 1]")
    if not options:
        raise ValueError("no recorded decision with a pot on offer: γh cannot be fitted")
    hits = np.zeros(g.size)
    for opt in options:
        if opt.chosen >= 0:
            hits += opt.predicted(g) == opt.chosen
    share = hits / len(options)
    lo, hi = _argmax_plateau(share)
    return GammaFit(
        gammas=tuple(float(v) for v in g), share=tuple(float(v) for v in share),
        gamma=float(0.5 * (g[lo] + g[hi])), interval=(float(g[lo]), float(g[hi])),
        n_decisions=len(options), covered=sum(o.chosen >= 0 for o in options),
    )


def fit_gamma(
    log: StrokeLog, model: HumanModel, backend, *, gammas=GAMMA_GRID, params: Params = DEFAULT_PARAMS
) -> GammaFit:
    """(18) from the decisions recorded in one player's stroke log, under ``model``'s Ph."""
    decisions = [s.decision for s in log.strokes if s.decision is not None]
    if not decisions:
        raise ValueError(f"{log.source}: field 'decision': no stroke records its decision; γh needs them")
    return gamma_likelihood(decision_options(decisions, model, backend, params), gammas)


# --------------------------------------------------------------------------- the whole model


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

    def to_dict(self) -> dict[str, Any]:
        return {
            "player": self.player, "model": self.model.to_dict(),
            "difficulty_fit": None if self.difficulty is None else self.difficulty.to_dict(),
            "pocket_fit": None if self.pocket is None else self.pocket.to_dict(),
            "gamma_fit": None if self.gamma is None else self.gamma.to_dict(),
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
) -> HumanModelFit:
    """Fit what the data allows, on top of ``base`` (default ``HumanModel()``):

    1. κh's coefficients from ``experiments`` (§IV-1).  The planner evaluates κh in the
       κ5 form, so it takes the κ5 row even when another form wins (noted).
    2. fp from ``strokes`` of ``player`` (needed when the log holds several players),
       with that κh (§IV-2).
    3. γh (18) from the decisions recorded in those strokes, under that κh and fp; needs
       a simulation ``backend``.
    """
    if strokes is None and experiments is None:
        raise ValueError("nothing to fit: give a stroke log, experiment files or both")
    model = base or HumanModel()
    notes: list[str] = []
    difficulty = pocket = gamma = None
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
        if not any(s.decision is not None for s in log.strokes):
            notes.append("no recorded decisions: γh keeps its default")
        elif backend is None:
            notes.append("no simulation backend: γh keeps its default")
        else:
            gamma = fit_gamma(log, model, backend, gammas=gammas)
            model = replace(model, gamma=gamma.gamma)
    else:
        notes.append("no stroke log: fp and γh keep their defaults")
    return HumanModelFit(model, player, difficulty, pocket, gamma, tuple(notes))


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


def _atomic(path: Path, write: Callable[[Path], Any]) -> Path:
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


# --------------------------------------------------------------------------- plots


_MEASURE_STYLE = {"aad": ("AAD", "tab:blue", "s"), "kappa": ("κ (8)", "tab:orange", "^"),
                  "kappa_h": ("κh", "tab:green", "o")}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_pocket_probability(fit: PocketFit, out: str | Path) -> Path:
    """Fig. 4: normalised difficulty vs pocket rate per bin for each measure, with the
    regression lines; (a) all strokes, (b) without the easiest bin.  Writes a PNG."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, without, title in ((axes[0], False, "(a) all strokes"), (axes[1], True, "(b) without easy strokes")):
        for key, m in fit.measures.items():
            label, colour, marker = _MEASURE_STYLE[key]
            x = np.array(m.mean_difficulty)
            y = np.array(m.pocket_rate)
            if without:
                x, y = x[:-1], y[:-1]
            line = m.line_without_easiest if without else m.line_all
            r = m.r_without_easiest if without else m.r_all
            ax.plot(x, y, marker, color=colour, label=f"{label}  r = {r:.3f}")
            if line is not None:
                xs = np.linspace(0.0, x.max() if x.size else 1.0, 50)
                ax.plot(xs, line.slope * xs + line.intercept, "-", color=colour, lw=1)
        ax.set_title(title)
        ax.set_xlabel("normalised stroke difficulty (larger = easier)")
        ax.set_xlim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=9)
    axes[0].set_ylabel("pocket probability")
    axes[0].set_ylim(0.0, 1.05)
    fp = fit.fp
    fig.suptitle(f"player {fit.player}: {fit.n_strokes} strokes; fp(κh) = min(1, {fp.slope:.3f} κh + "
                 f"{fp.intercept:.3f}), 1 from κh = {fp.saturation:.2f}")
    fig.tight_layout()
    return _save(fig, plt, out)


def plot_rank_fit(fit: HumanDifficultyFit, out: str | Path) -> Path:
    """Observed β_k,25 against each form's predicted absolute rank κ̂_k (stage 2)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    beta = np.array(fit.observed_ranks)
    n = beta.size
    ax.plot([1, n], [1, n], "k:", lw=1)
    for row in fit.forms:
        if row.equivalent_to:
            continue
        mark = "o" if row.form == fit.winner else "x"
        ax.plot(row.predicted_ranks, beta, mark, label=f"{row.form}: Γ1 = {row.gamma1:.0f}, Γ2 = {row.gamma2:.2f}")
    ax.set_xlabel("predicted absolute rank κ̂_k")
    ax.set_ylabel("observed β_k,25 (1 = easiest)")
    ax.set_title(f"human stroke difficulty fit; winner {fit.winner}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, plt, out)


def plot_gamma_likelihood(
    gammas, likelihood: np.ndarray | Mapping[str, np.ndarray], out: str | Path, *, title: str | None = None
) -> Path:
    """Fig. 5: the likelihood L(γh) of (18) — the share of recorded decisions predicted —
    against γh, the maximum marked.  ``likelihood`` is one curve (same length as
    ``gammas``) or a mapping label -> curve for several players.  Writes a PNG."""
    plt = _pyplot()
    g = np.asarray(gammas, dtype=np.float64)
    curves = likelihood if isinstance(likelihood, Mapping) else {"": likelihood}
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, curve in curves.items():
        c = np.asarray(curve, dtype=np.float64)
        if c.shape != g.shape:
            raise ValueError(f"likelihood {label!r}: shape {c.shape} differs from gammas {g.shape}")
        k = int(np.nanargmax(c))
        (h,) = ax.plot(g, c, "-", label=(f"{label}: " if label else "") + f"γ̂h = {g[k]:.2f}")
        ax.plot([g[k]], [c[k]], "o", color=h.get_color())
    ax.set_xlabel("human discount factor γh")
    ax.set_ylabel("share of decisions predicted")
    ax.set_title(title or "MLE of the human discount factor (18)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return _save(fig, plt, out)


def _save(fig, plt, out: str | Path) -> Path:
    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p

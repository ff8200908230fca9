"""The human stroke difficulty κh from the two psychological experiments (SPEC §7; paper
§IV-1, eqs. (12)–(15)): the five κ forms, their two-stage fit to choices and rankings, and
the winner by BIC or by Γ2 (see ``planner.human.fit``'s docstring for the decisions)."""


from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.polynomial.hermite_e import hermegauss
from scipy.optimize import differential_evolution
from scipy.special import ndtr

from planner.human.data.experiments import TRIM_PROPORTION, Experiment1, Experiment2, average_ranks
from planner.shots.difficulty import (
    HUMAN_DIFFICULTY_DEFAULT,
    HumanDifficultyCoeffs,
    human_difficulty,
)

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
_QUADRATURE_NODES = 10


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
    by ``planner.shots.difficulty.human_difficulty``.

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
            "perception_noise": self.noise, "score": json_float(self.score),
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
        """The winner as ``planner.shots.difficulty`` coefficients (only when it is κ5)."""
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
    with all their rankings), averaged over the scenarios.  0 with a single participant.
    Where participants rank different sets, a resample that leaves a scenario unranked
    has no β_k,25 for it and is drawn again (at most ``n_boot`` redraws in all)."""
    by: dict[str, list] = {}
    for r in exp2.rankings:
        by.setdefault(r.participant, []).append(r)
    people = list(by.values())
    ranked = [{sid for r in rankings for sid in r.easiest_to_hardest} for rankings in people]
    every = {sc.id for sc in exp2.scenarios}
    rng = np.random.default_rng(seed)
    draws = []
    redraws = 0
    while len(draws) < n_boot:
        pick = rng.integers(0, len(people), len(people))
        if set().union(*(ranked[i] for i in pick)) != every:
            redraws += 1
            if redraws > n_boot:
                raise ValueError(f"{exp2.source}: rank_variance: {redraws} bootstrap resamples of the participants "
                                 "left a scenario unranked; too few participants rank each scenario")
            continue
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


def json_float(v: float) -> float | None:
    return None if not math.isfinite(v) else v


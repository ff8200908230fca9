"""Ps over the simulated pot set (SPEC §5, eq. (10)).

``AADResult.pocket_probability`` assumes the strokes that pot form one interval of angles,
the same at every impulse the player may execute.  On clean shots that holds
(tests/planner/shots/test_probability.py); where it does not — a dead-straight shot whose
cue ball follows the object ball in when struck a little harder, a scratch lane that opens
inside the AAD at a higher impulse, islands of potting angles beside it on thin cuts, a
cue ball so close that the AAD spans holes — ``pot_set_probability`` integrates eq. (10)
over the simulated pot set itself: per Gauss–Hermite node of the impulse noise, a grid of
stroke angles across μθ ± 4 σθ, every change between pot and miss bisected, the potting
intervals integrated exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.special import ndtr

from physics import DEFAULT_PARAMS, Params, Table, TableState
from planner.game.skill import IMPULSE_FLOOR, PlayerSkill
from planner.shots.candidates import ShotCandidates, wrap_angle
from planner.shots.geometric_aad import AADResult
from planner.shots.probability import (
    MATCHED_SIGMA_RANGE,
    matching_sigma,
    pocket_probability,
    pocket_probability_within,
)
from planner.shots.simulated_aad import PotTester
from planner.simulation import LocalBackend, SimulationBackend

POT_SET_SPAN = 4.0  # pot_set_probability: stroke angles within μθ ± this many σθ
POT_SET_STEP = 0.25  # its grid step, in σθ (a hole narrower than this may be missed)

POT_SET_TOL = 0.005  # its bisection tolerance at each pot/miss change, in σθ
POT_SET_NODES = 5  # its Gauss–Hermite nodes over the impulse noise
MATCHED_STEP = 0.125  # matched_noise's grid step, in units of its grid's σ


@dataclass(frozen=True, eq=False)
class PotSet:
    """The strokes that pot near each candidate's aim, for one player's noise.

    rows: (m,) candidate rows; mu_theta, mu_p: (m,) the planned stroke (rad, N·s);
    impulses: (m, J) the executed impulse at each Gauss–Hermite node of the impulse noise
    (clipped like ``players.noisy_strokes``), weights: (J,) their weights (sum 1);
    intervals: per row, per node, a (q, 2) array of potting stroke-angle intervals within
    μθ ± ``POT_SET_SPAN`` σθ (rad, unwrapped around μθ); sigma_theta: the player's σθ;
    n_simulations, n_calls: the simulation cost.
    """

    rows: np.ndarray
    mu_theta: np.ndarray
    mu_p: np.ndarray
    impulses: np.ndarray
    weights: np.ndarray
    intervals: tuple
    sigma_theta: float
    n_simulations: int
    n_calls: int

    def probability(self, admissible: np.ndarray | None = None) -> np.ndarray:
        """(m,) Ps (10): Σ_j w_j Σ_intervals [Φ((hi − μθ)/σθ) − Φ((lo − μθ)/σθ)], over the
        intervals ∩ ``admissible`` (the robot's admissible angles (k, 2)) if given."""
        out = np.zeros(len(self.rows))
        for i, per_node in enumerate(self.intervals):
            for w, iv in zip(self.weights, per_node, strict=True):
                if admissible is None:
                    p = pocket_probability(iv[:, 0], iv[:, 1], self.mu_theta[i], self.sigma_theta).sum()
                else:
                    p = sum(pocket_probability_within(lo, hi, self.mu_theta[i], self.sigma_theta, admissible) for lo, hi in iv)
                out[i] += w * p
        return np.minimum(out, 1.0)


def pot_set_probability(
    table: Table,
    state: TableState,
    cands: ShotCandidates,
    aad: AADResult,
    skill: PlayerSkill,
    params: Params = DEFAULT_PARAMS,
    *,
    rows: np.ndarray | None = None,
    mu_theta: np.ndarray | None = None,
    nodes: int = POT_SET_NODES,
    step: float = POT_SET_STEP,
    threads: int = 1,
    backend: SimulationBackend | None = None,
) -> PotSet:
    """The simulated pot set of the candidates ``rows`` (default: every non-empty AAD) for
    a player with ``skill``, played at ``mu_theta`` (default θm) and μp = ``aad.impulse``,
    and Ps over it (``PotSet.probability``) — eq. (10) integrated over the strokes that
    really pot instead of the rectangle [θl, θu] × [pl, pu].

    Per candidate and per Gauss–Hermite node of N(μp, σp²) (``nodes`` of them; one when
    σp = 0): one grid of stroke angles μθ + σθ·{−4, −4 + ``step``, …, 4} on the full table, then
    every pot/miss change between neighbours bisected to ``POT_SET_TOL`` σθ; the potting
    runs are integrated exactly against N(μθ, σθ²).  All candidates share each
    ``simulate_batch`` call.  Holes or islands narrower than the grid step may be missed;
    the mass beyond ±4 σθ (6e-5) is dropped; hit-offset noise is not integrated (zero for
    the SPEC §9 players).  Raises ValueError for σθ = 0 (then Ps is just whether the aim
    pots) or a bad ``nodes``.
    """
    if not skill.sigma_theta > 0:
        raise ValueError("pot_set_probability needs skill.sigma_theta > 0 (a noiseless aim pots or not)")
    if not (isinstance(nodes, int | np.integer) and nodes >= 1):
        raise ValueError(f"nodes must be an int ≥ 1, got {nodes!r}")
    if not (math.isfinite(step) and 0 < step <= POT_SET_SPAN):
        raise ValueError(f"step must lie in (0, {POT_SET_SPAN}] (units of σθ), got {step!r}")
    n = len(cands)
    sel = np.flatnonzero(~aad.empty) if rows is None else np.asarray(rows, dtype=np.int64).reshape(-1)
    if len(sel) and (sel.min() < 0 or sel.max() >= n):
        raise ValueError("rows refers to a candidate that does not exist")
    mu = aad.theta_m if mu_theta is None else np.broadcast_to(np.asarray(mu_theta, dtype=np.float64), (n,))
    if not np.isfinite(mu[sel]).all():
        raise ValueError("mu_theta: no aim for some rows (an empty AAD); pass mu_theta or drop those rows")
    if skill.sigma_p > 0 and nodes > 1:
        x, w = np.polynomial.hermite_e.hermegauss(nodes)
        w = w / w.sum()
    else:
        x, w = np.zeros(1), np.ones(1)
    m, J = len(sel), len(x)
    sig = skill.sigma_theta
    grid = np.linspace(-POT_SET_SPAN, POT_SET_SPAN, round(2 * POT_SET_SPAN / step) + 1)
    G = len(grid)
    imp = np.clip(aad.impulse[sel, None] + x[None, :] * skill.sigma_p, IMPULSE_FLOOR, skill.p_max)
    search = PotTester(table, state.positions[None, :, :], np.zeros(n, np.int64), cands.ball, cands.pocket,
                       cands.first_ball, aad.impulse, params, backend or LocalBackend(threads))
    angles = np.broadcast_to(mu[sel, None, None] + sig * grid[None, None, :], (m, J, G))
    cand = np.broadcast_to(sel[:, None, None], (m, J, G))
    imps = np.broadcast_to(imp[:, :, None], (m, J, G))
    flags = search.run(cand.ravel(), angles.ravel(), imps.ravel()).reshape(m, J, G)
    # Every change between neighbouring grid angles, bisected: (pot side, miss side).
    i, j, g = np.nonzero(flags[:, :, 1:] != flags[:, :, :-1])
    pot_first = flags[i, j, g]
    a = np.where(pot_first, angles[i, j, g], angles[i, j, g + 1])
    b = np.where(pot_first, angles[i, j, g + 1], angles[i, j, g])
    while len(a) and np.abs(a - b).max() > POT_SET_TOL * sig:
        open_ = np.flatnonzero(np.abs(a - b) > POT_SET_TOL * sig)
        mid = 0.5 * (a[open_] + b[open_])
        hit = search.run(sel[i[open_]], mid, imp[i[open_], j[open_]])
        a[open_[hit]] = mid[hit]
        b[open_[~hit]] = mid[~hit]
    edge = np.full((m, J, G - 1), np.nan)
    edge[i, j, g] = 0.5 * (a + b)
    intervals = tuple(
        tuple(_runs_of(flags[r, q], angles[r, q], edge[r, q]) for q in range(J)) for r in range(m)
    )
    return PotSet(
        rows=sel, mu_theta=mu[sel].copy(), mu_p=aad.impulse[sel].copy(), impulses=imp, weights=w,
        intervals=intervals, sigma_theta=sig, n_simulations=search.n_sims, n_calls=search.n_calls,
    )


def _runs_of(flags: np.ndarray, angles: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """(q, 2) potting intervals of one grid row: ``flags`` (G,) at ``angles`` (G,), with
    the bisected change ``edge`` (G − 1,) between neighbours where the flag changes; a run
    touching the grid's end stops there."""
    ext = np.concatenate([[False], flags, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(ext) == 1)  # first potting index of each run
    stops = np.flatnonzero(np.diff(ext) == -1) - 1  # last potting index
    lo = np.where(starts > 0, edge[np.maximum(starts - 1, 0)], angles[starts])
    hi = np.where(stops < len(flags) - 1, edge[np.minimum(stops, len(edge) - 1)], angles[stops])
    return np.column_stack([lo, hi])


def matched_noise(
    table: Table,
    state: TableState,
    cands: ShotCandidates,
    aad: AADResult,
    row: int,
    p: float,
    skill: PlayerSkill,
    params: Params = DEFAULT_PARAMS,
    *,
    sigma_range: tuple[float, float] = MATCHED_SIGMA_RANGE,
    backend: SimulationBackend | None = None,
) -> tuple[float, float] | None:
    """The aim (rad) and angle noise σ* (rad) under which a player with ``skill``'s impulse
    noise pots candidate ``row`` (non-empty ``aad``, at its impulse) with probability ``p``
    (SPEC §10's matched opponent); None when no stroke near the AAD pots at any executed
    impulse (nothing to aim at).

    The aim is the centre of the widest potting interval at the node nearest the planned
    impulse (θm, unless a hole — a scratch lane, say — splits the AAD; at another node's
    widest interval when that node has none).  σ* solves Ps(σ*) = p over the simulated pot
    set (eq. (10) with the impulse noise integrated, ``pot_set_probability``) on a grid
    spanning ±4 σg around θm, step ``MATCHED_STEP`` σg; σg starts at max(the one-interval
    σ* of ``matching_sigma``, half the AAD's half-width) and doubles (up to the range's high
    end) while Ps(σg) still exceeds p, so that the root lies on the grid.  σ* is clamped
    into ``sigma_range``; where even the range's low end pots less often than ``p``
    (impulse noise that moves the pot set off the aim), σ* is that low end.
    """
    if aad.empty[row]:
        raise ValueError(f"matched_noise: candidate {row} has an empty AAD (nothing to aim at)")
    if not (isinstance(p, float | int) and math.isfinite(p) and 0.0 <= p <= 1.0):
        raise ValueError(f"matched_noise: p must be a probability in [0, 1], got {p!r}")
    half = 0.5 * float(aad.width[row])
    grid_sigma = max(float(matching_sigma(half, p, sigma_range)), 0.5 * half, sigma_range[0])
    while True:
        pots = pot_set_probability(table, state, cands, aad, replace(skill, sigma_theta=grid_sigma), params,
                                   rows=np.array([row]), step=MATCHED_STEP, backend=backend)
        per_node = pots.intervals[0]
        order = np.argsort(np.abs(pots.impulses[0] - aad.impulse[row]), kind="stable")  # nearest the plan first
        potting = [per_node[j] for j in order if len(per_node[j])]
        if not potting:
            return None
        widest = potting[0][int(np.argmax(potting[0][:, 1] - potting[0][:, 0]))]
        aim = 0.5 * float(widest[0] + widest[1])
        ps = PsBySigma(pots, aim)
        high = min(sigma_range[1], grid_sigma)
        if ps(high) <= p or grid_sigma >= sigma_range[1]:
            break
        grid_sigma = min(2.0 * grid_sigma, sigma_range[1])
    out = float(wrap_angle(aim))
    low = sigma_range[0]
    if ps(low) <= p:
        return out, low
    if ps(high) >= p:
        return out, high
    for _ in range(60):  # Ps(low) > p ≥ Ps(high): bisect
        mid = 0.5 * (low + high)
        low, high = (mid, high) if ps(mid) > p else (low, mid)
    return out, 0.5 * (low + high)


class PsBySigma:
    """σ ↦ eq. (10) over the one candidate's pot set ``pots`` aimed at ``aim``: the number
    ``PotSet.probability`` gives with that aim and σθ = σ, operation for operation (Φ of
    every interval at once, then the same sums in the same order), without rebuilding
    the PotSet at each of the bisection's ~60 steps."""

    def __init__(self, pots: PotSet, aim: float) -> None:
        per_node = pots.intervals[0]
        self.lo = np.concatenate([iv[:, 0] for iv in per_node])
        self.hi = np.concatenate([iv[:, 1] for iv in per_node])
        self.ends = np.cumsum([len(iv) for iv in per_node])
        self.weights = pots.weights
        self.mu = np.float64(aim)

    def __call__(self, sigma: float) -> float:
        sigma = np.float64(sigma)
        p = np.clip(ndtr((self.hi - self.mu) / sigma) - ndtr((self.lo - self.mu) / sigma), 0.0, 1.0)
        out = np.zeros(1)
        start = 0
        for w, end in zip(self.weights, self.ends, strict=True):
            out[0] += w * p[start:end].sum()
            start = end
        return float(np.minimum(out, 1.0)[0])

"""Allowed angular deviation (AAD) of candidate shots (SPEC §4; paper §III-A, Fig. 2(a)):
the result type and the fast geometric estimate.

The AAD of a shot is the interval [θl, θu] of stroke angles (centre-ball hit, impulse μp)
for which the stroke pots: the target ball drops in the intended pocket, the cue ball is
not pocketed, and the first ball the cue ball hits is the target (for a combination, the
``via`` ball).  θm = (θl + θu)/2.  ``AADResult.pocket_probability`` is the paper's Ps (11)
over [θl, θu].

``geometric_aad`` is the fast estimate: the jaw-tangent window of the object ball (the
pocket's effective width seen from it, ``ShotCandidates.window``) mapped back through the
ghost-ball geometry to stroke angles — exact for frictionless balls on straight paths —
optionally corrected for throw (the ball–ball friction of the physics, SPEC §2.4).  The
simulated AAD is ``planner.shots.simulated_aad``; Ps over the simulated pot set is
``planner.shots.pot_set``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from physics import (
    CUE,
    DEFAULT_PARAMS,
    MAX_IMPULSE,
    BallBallModel,
    Params,
    Table,
    TableState,
    slip_friction,
)
from planner.game.skill import PlayerSkill
from planner.shots.banks import cushion_lines, object_window
from planner.shots.candidates import ShotCandidates, wrap_angle
from planner.shots.probability import pocket_probability, pocket_probability_within

AAD_TOL = 1e-5  # rad: bracket width at which bisection stops
BANK_RESTITUTION = 0.8  # a bank's speed kept through the cushion, for its default impulse
ARRIVE_SPEED = 0.5  # m/s: Decision — the default impulse lets the pocketed ball arrive this fast
COS_CUT_FLOOR = math.cos(math.radians(80.0))  # thinner cuts are sized as if they were 80°
JAW_OVERLAP = 0.008  # m: a ball clipping a jaw arc this deeply still drops (fitted to the physics)

BLOCK_WIDEN = 2.0  # blocked_throughout: widen the effective window this many times


@dataclass(frozen=True, eq=False)
class AADResult:
    """Per candidate (n,): the simulated AAD and how it was found.

    theta_l ≤ theta_m ≤ theta_u (rad, theta_m in (−π, π], the bounds unwrapped around it;
    NaN where ``empty``); ``aim_pots``: the geometric aim (the first angle tried) potted;
    ``empty``: no potting angle was found near the aim (or the candidate was not searched);
    ``searched``: the candidate was searched; ``impulse``: μp used (N·s);
    ``geo_l``, ``geo_u``: the geometric estimate that seeded the search (NaN where not searched);
    ``n_simulations``, ``n_calls``: simulated strokes and ``simulate_batch`` calls in all.
    """

    theta_l: np.ndarray
    theta_u: np.ndarray
    theta_m: np.ndarray
    aim_pots: np.ndarray
    empty: np.ndarray
    searched: np.ndarray
    impulse: np.ndarray
    geo_l: np.ndarray
    geo_u: np.ndarray
    n_simulations: int
    n_calls: int

    @property
    def width(self) -> np.ndarray:
        """θu − θl (rad), 0 where empty."""
        return np.where(self.empty, 0.0, self.theta_u - self.theta_l)

    def pocket_probability(
        self, skill: PlayerSkill, mu_theta: np.ndarray | None = None, admissible: np.ndarray | None = None
    ) -> np.ndarray:
        """(n,) Ps (11) of each candidate played at ``mu_theta`` (default θm) by a player
        with ``skill``'s σθ, over [θl, θu] ∩ ``admissible`` when the robot's admissible
        intervals (k, 2) are given (SPEC §5).  0 where empty."""
        mu = self.theta_m if mu_theta is None else np.broadcast_to(np.asarray(mu_theta, dtype=np.float64), self.theta_m.shape)
        if admissible is None:
            return pocket_probability(self.theta_l, self.theta_u, mu, skill.sigma_theta)
        return np.array([
            pocket_probability_within(lo, hi, m, skill.sigma_theta, admissible)
            for lo, hi, m in zip(self.theta_l, self.theta_u, mu, strict=True)
        ])


# ---------------------------------------------------------------------------------------------
# Stroke impulse and throw: closed-form ball motion (SPEC §2.2, §2.7 facts 1, 2 and 7)


def _launch_speed(v_at: np.ndarray, distance: np.ndarray, params: Params) -> np.ndarray:
    """Initial speed of a ball set off without spin (it slides, then rolls at 5/7 of it) so
    that it still has ``v_at`` after rolling ``distance`` (sliding distance counted as rolling,
    which errs on the fast side)."""
    return 1.4 * np.sqrt(v_at**2 + 2.0 * params.mu_roll * params.g * np.maximum(distance, 0.0))


def default_impulse(
    cands: ShotCandidates,
    params: Params = DEFAULT_PARAMS,
    skill: PlayerSkill | None = None,
    arrive_speed: float = ARRIVE_SPEED,
) -> np.ndarray:
    """(n,) stroke impulse μp (N·s) that sends the pocketed ball into the pocket at
    ``arrive_speed`` m/s: a function of the path lengths (d1 + d2, plus d_via for a
    combination) and the cut angles, worked back through each collision, where the struck
    ball takes (1 + e)/2 · v cos θc.  Clipped into [p_min, p_max] of ``skill`` if given."""
    if not (math.isfinite(arrive_speed) and arrive_speed > 0):
        raise ValueError(f"arrive_speed must be a positive speed (m/s), got {arrive_speed!r}")
    R, e = params.radius, params.e_ball
    transfer = lambda cut: 0.5 * (1.0 + e) * np.maximum(np.cos(cut), COS_CUT_FLOOR)
    v = _launch_speed(np.full(len(cands), arrive_speed), cands.d2, params)
    v = np.where(cands.bank >= 0, v / BANK_RESTITUTION, v)  # the cushion takes part of a bank's speed
    combo = cands.is_combination
    if combo.any():
        v_combo = _launch_speed(v / transfer(cands.cut_angle2), cands.d_via - 2 * R, params)
        v = np.where(combo, v_combo, v)
    travel = np.hypot(cands.ghost[:, 0] - cands.cue_xy[:, 0], cands.ghost[:, 1] - cands.cue_xy[:, 1])
    v0 = _launch_speed(v / transfer(cands.cut_angle), travel, params)
    p = np.minimum(params.mass * v0, MAX_IMPULSE)
    return p if skill is None else skill.clip_impulse(p)


def throw_angle(v0: np.ndarray, travel: np.ndarray, cut: np.ndarray, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """Throw (rad, ≥ 0) of a struck ball: how far its direction turns from the line of
    centres towards the striker's direction.  The striker set off without spin at ``v0``
    (m/s) and travelled ``travel`` (m) to the contact, cut angle ``cut``.  The physics'
    own ball–ball friction (``physics.slip_friction``: Coulomb friction opposing the slip,
    integrated over the impact, K = diag(7, 5)/m, SPEC §2.4) on the slip the striker
    arrives with; 0 for the frictionless model."""
    v0, travel, cut = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (v0, travel, cut)))
    if params.ball_ball == BallBallModel.FRICTIONLESS:
        return np.zeros(v0.shape)
    mg = params.mu_slide * params.g
    s_slide = 12.0 * v0**2 / (49.0 * mg)
    sliding = travel < s_slide
    with np.errstate(invalid="ignore"):
        t = (v0 - np.sqrt(np.maximum(v0**2 - 2.0 * mg * travel, 0.0))) / mg
    v_roll = np.sqrt(np.maximum((5.0 / 7.0 * v0) ** 2 - 2.0 * params.mu_roll * params.g * (travel - s_slide), 0.0))
    v = np.where(sliding, v0 - mg * t, v_roll)
    r_omega = np.where(sliding, 2.5 * mg * t, v_roll)
    s1 = v * np.sin(cut)
    s2 = r_omega * np.cos(cut)
    c0, c1, c2 = params.mu_ball
    mu = c0 + c1 * np.exp(-c2 * np.hypot(s1, s2))
    jn = 0.5 * (1.0 + params.e_ball) * v * np.cos(cut)  # normal impulse per unit mass
    m = params.mass
    f1 = _tangential_impulses(s1.ravel(), s2.ravel(), mu.ravel(), (jn * m).ravel(), 7.0 / m, 5.0 / m).reshape(v0.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        tan = np.where(jn > 0, -f1 / (m * jn), 0.0)
    return np.arctan(tan)


@njit(nogil=True, cache=True)
def _tangential_impulses(s1, s2, mu, p, k1, k2):
    """The horizontal friction impulse of each contact (``slip_friction``'s f1), (n,)."""
    out = np.zeros(s1.shape[0])
    for i in range(s1.shape[0]):
        if p[i] > 0.0:
            out[i] = slip_friction(s1[i], s2[i], k1, k2, mu[i], p[i])[0]
    return out


# ---------------------------------------------------------------------------------------------
# Geometric estimate


def _stroke_for_travel(striker: np.ndarray, struck: np.ndarray, phi: np.ndarray, v0, params: Params, R: float):
    """Direction (rad) the striker must travel so that the struck ball leaves along ``phi``
    (with throw when ``v0`` is given), and the striker's travel distance to the contact."""
    phi_c = phi.copy()
    for _ in range(3 if v0 is not None else 1):
        ghost = struck - 2 * R * np.stack([np.cos(phi_c), np.sin(phi_c)], axis=-1)
        rel = ghost - striker
        theta = np.arctan2(rel[..., 1], rel[..., 0])
        travel = np.hypot(rel[..., 0], rel[..., 1])
        if v0 is None:
            break
        off = wrap_angle(theta - phi_c)
        phi_c = phi - np.sign(off) * throw_angle(v0, travel, np.abs(off), params)
    return theta, travel


def _strokes_for_object_direction(cands: ShotCandidates, phi: np.ndarray, impulse, params: Params) -> np.ndarray:
    """(n, k) stroke angles that send the pocketed ball along ``phi`` (n, k)."""
    R = params.radius
    cue = np.broadcast_to(cands.cue_xy[:, None, :], phi.shape + (2,))
    obj = np.broadcast_to(cands.object_xy[:, None, :], phi.shape + (2,))
    combo = cands.is_combination
    v_cue = None if impulse is None else np.broadcast_to((np.asarray(impulse) / params.mass)[:, None], phi.shape)
    if not combo.any():
        theta, _ = _stroke_for_travel(cue, obj, phi, v_cue, params, R)
        return theta
    via = np.where(combo[:, None, None], np.broadcast_to(cands.via_xy[:, None, :], phi.shape + (2,)), cue)
    v_via = None
    if v_cue is not None:
        v_via = 0.5 * (1.0 + params.e_ball) * v_cue * np.maximum(np.cos(cands.cut_angle), COS_CUT_FLOOR)[:, None]
    psi, _ = _stroke_for_travel(via, obj, phi, v_via, params, R)
    theta_combo, _ = _stroke_for_travel(cue, via, psi, v_cue, params, R)
    theta_direct, _ = _stroke_for_travel(cue, obj, phi, v_cue, params, R)
    return np.where(combo[:, None], theta_combo, theta_direct)


def geometric_aad(
    table: Table,
    cands: ShotCandidates,
    params: Params = DEFAULT_PARAMS,
    impulse: np.ndarray | None = None,
    jaw_overlap: float = JAW_OVERLAP,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fast AAD estimate (θl, θu, θaim), each (n,) rad, unwrapped around ``aim_angle``.

    The pocket's effective width seen from the pocketed ball — the directions whose line
    passes the jaw-arc centres at R + jaw radius − ``jaw_overlap`` (``object_window``; a ball
    that clips a jaw by up to about ``JAW_OVERLAP`` still drops in this physics; 0 gives the
    clean window ``cands.window``) — is mapped to stroke angles through the ghost-ball
    geometry, θ(φ) = angle of (object − 2R φ̂ − cue), composed twice for a combination.
    Without ``impulse`` this is frictionless geometry (exact for the frictionless model on
    straight paths); with impulses (n,) N·s and frictional ball–ball params each contact's
    throw (``throw_angle``) is compensated.  θaim sends the ball along the window's centre
    line.  NaN where the window is empty.
    """
    if not (math.isfinite(jaw_overlap) and 0.0 <= jaw_overlap < params.radius):
        raise ValueError(f"jaw_overlap must lie in [0, R) metres, got {jaw_overlap!r}")
    window = object_window(cands, table, params, jaw_overlap)
    lo, hi = window[:, 0], window[:, 1]
    phi = np.stack([lo, hi, 0.5 * (lo + hi)], axis=1)
    ok = ~np.isnan(lo)
    phi = np.where(ok[:, None], phi, cands.object_angle[:, None])
    theta = _strokes_for_object_direction(cands, phi, impulse, params)
    theta = cands.aim_angle[:, None] + wrap_angle(theta - cands.aim_angle[:, None])
    theta = np.where(ok[:, None], theta, np.nan)
    t_lo = np.minimum(theta[:, 0], theta[:, 1])
    t_hi = np.maximum(theta[:, 0], theta[:, 1])
    return t_lo, t_hi, theta[:, 2]


def blocked_throughout(
    table: Table,
    state: TableState,
    cands: ShotCandidates,
    params: Params = DEFAULT_PARAMS,
    impulse: np.ndarray | None = None,
    widen: float = BLOCK_WIDEN,
) -> np.ndarray:
    """(n,) True where another ball lies in the cue ball's or the pocketed ball's path for
    every direction of the effective window widened ``widen`` times about its centre — the
    shot cannot pot, and a partly blocked shot is never flagged.  A ball blocks a straight
    path when its centre is closer than 2R to it, ahead of the moving ball and short of
    its end (ghost ball, mouth).  Geometric; False where the window is empty."""
    R = params.radius
    pos = state.positions
    window = object_window(cands, table, params, JAW_OVERLAP)
    centre = 0.5 * (window[:, 0] + window[:, 1])
    half = 0.5 * widen * (window[:, 1] - window[:, 0])
    phi = np.stack([centre - half, centre + half], axis=1)
    ok = ~np.isnan(centre)
    phi = np.where(ok[:, None], phi, cands.object_angle[:, None])
    theta = _strokes_for_object_direction(cands, phi, impulse, params)
    ids = np.arange(16)[None, :]
    other = (ids != CUE) & (ids != cands.ball[:, None]) & (ids != cands.via[:, None])
    cue = cands.cue_xy
    first_xy = np.where(cands.is_combination[:, None], cands.via_xy, cands.object_xy)
    reach_cue = np.hypot(*(first_xy - cue).T)
    cue_blocked = _ray_blocked(cue, theta, reach_cue, pos, other, R)
    # a bank's first leg only: its length along the aim (the second leg is not checked)
    leg = np.where(cands.bank >= 0, _first_leg(table, cands, R), cands.d2)
    obj_blocked = _ray_blocked(cands.object_xy, phi, leg, pos, other, R)
    return ok & (cue_blocked | obj_blocked)


def _first_leg(table: Table, cands: ShotCandidates, R: float) -> np.ndarray:
    """(n,) the distance from each pocketed ball to its cushion line along ``object_angle``
    (banks; inf where it never gets there, and for the other rows)."""
    out = np.full(len(cands), np.inf)
    rows = np.flatnonzero(cands.bank >= 0)
    if len(rows):
        lines = cushion_lines(table, R)[cands.bank[rows]]
        axis = lines[:, 0].astype(np.int64)
        step = np.where(axis == 0, np.cos(cands.object_angle[rows]), np.sin(cands.object_angle[rows]))
        with np.errstate(divide="ignore"):
            t = (lines[:, 1] - cands.object_xy[rows, axis]) / step
        out[rows] = np.where(t > 0, t, np.inf)
    return out


def _ray_blocked(origin: np.ndarray, angles: np.ndarray, length: np.ndarray, pos: np.ndarray, other: np.ndarray, R: float) -> np.ndarray:
    """(n,) some ball of ``other`` (n, 16) blocks the paths from origin (n, 2) along every
    one of ``angles`` (n, k) within ``length`` (n,)."""
    rel = pos[None, :, :] - origin[:, None, :]  # (n, 16, 2)
    blocked = np.ones(other.shape, dtype=bool)
    for k in range(angles.shape[1]):
        cx, cy = np.cos(angles[:, k])[:, None], np.sin(angles[:, k])[:, None]
        along = rel[..., 0] * cx + rel[..., 1] * cy
        perp = np.abs(rel[..., 1] * cx - rel[..., 0] * cy)
        with np.errstate(invalid="ignore"):
            blocked &= (perp < 2 * R) & (along > 0) & (along < length[:, None])
    return (blocked & other).any(axis=1)

"""Allowed angular deviation (AAD) of candidate shots (SPEC §4; paper §III-A, Fig. 2(a)).

The AAD of a shot is the interval [θl, θu] of stroke angles (centre-ball hit, impulse μp)
for which the stroke pots: the target ball drops in the intended pocket, the cue ball is
not pocketed, and the first ball the cue ball hits is the target (for a combination, the
``via`` ball).  θm = (θl + θu)/2.

``simulated_aad`` finds [θl, θu] with the simulator for all candidates of a table at once:
a bracketing step seeded by the geometric estimate, then bisection outward from the aim
to ``tol``; every step is ONE ``simulate_batch`` call over all still-open searches (both
sides of every candidate), each search running from its own start state (``start_index``).
Reported bounds are angles that were simulated and pot; the true edge lies within ``tol``
outside them.

``AADResult.pocket_probability`` is the paper's Ps (11) over [θl, θu].  It assumes the
strokes that pot form one interval of angles, the same at every impulse the player may
execute.  On clean shots that holds (tests/planner/test_probability.py); where it does not
— a dead-straight shot whose cue ball follows the object ball in when struck a little
harder, a scratch lane that opens inside the AAD at a higher impulse, islands of potting
angles beside it on thin cuts, a cue ball so close that the AAD spans holes —
``pot_set_probability`` integrates eq. (10) over the simulated pot set itself: per
Gauss–Hermite node of the impulse noise, a grid of stroke angles across μθ ± 4 σθ, every
change between pot and miss bisected, the potting intervals integrated exactly.

``geometric_aad`` is the fast estimate: the jaw-tangent window of the object ball (the
pocket's effective width seen from it, ``ShotCandidates.window``) mapped back through the
ghost-ball geometry to stroke angles — exact for frictionless balls on straight paths —
optionally corrected for throw (the ball–ball friction of the physics, SPEC §2.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from physics import CUE, DEFAULT_PARAMS, BallBallModel, Params, Table, TableState, simulate_batch
from physics.state import MAX_IMPULSE

from .players import IMPULSE_FLOOR, PlayerSkill
from .probability import pocket_probability, pocket_probability_within
from .shots import ShotCandidates, jaw_window, pocket_jaws, wrap_angle

AAD_TOL = 1e-5  # rad: bracket width at which bisection stops
ARRIVE_SPEED = 0.5  # m/s: Decision — the default impulse lets the pocketed ball arrive this fast
COS_CUT_FLOOR = math.cos(math.radians(80.0))  # thinner cuts are sized as if they were 80°
JAW_OVERLAP = 0.008  # m: a ball clipping a jaw arc this deeply still drops (fitted to the physics)
BLOCK_WIDEN = 2.0  # blocked_throughout: widen the effective window this many times
BRACKET_FRACTION = 0.3  # first bracket half-width as a share of the seeded half-window
BRACKET_MIN = 4e-5  # rad
SEARCH_SPAN = 0.25  # rad: an edge this far from the aim is taken as open (no bound found)
NEIGHBOURHOOD_POINTS = 9  # stroke angles tried around an aim that does not pot
NEIGHBOURHOOD_MIN = 1e-3  # rad: half-width of that neighbourhood at least
POT_SET_SPAN = 4.0  # pot_set_probability: stroke angles within μθ ± this many σθ
POT_SET_STEP = 0.25  # its grid step, in σθ (a hole narrower than this may be missed)
POT_SET_TOL = 0.005  # its bisection tolerance at each pot/miss change, in σθ
POT_SET_NODES = 5  # its Gauss–Hermite nodes over the impulse noise


@dataclass(frozen=True, eq=False)
class AADResult:
    """Per candidate (n,): the simulated AAD and how it was found.

    theta_l ≤ theta_m ≤ theta_u (rad, theta_m in (−π, π], the bounds unwrapped around it;
    NaN where ``empty``); ``aim_pots``: the geometric aim (the first angle tried) potted;
    ``empty``: no potting angle was found near the aim (or the candidate was not searched);
    ``searched``: the candidate was searched; ``impulse``: μp used (N·s);
    ``geo_l``, ``geo_u``: the geometric estimate that seeded the search;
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
    combo = cands.is_combination
    if combo.any():
        v_combo = _launch_speed(v / transfer(cands.cut_angle2), cands.d_via - 2 * R, params)
        v = np.where(combo, v_combo, v)
    travel = np.hypot(cands.ghost[:, 0] - cands.cue_xy[0], cands.ghost[:, 1] - cands.cue_xy[1])
    v0 = _launch_speed(v / transfer(cands.cut_angle), travel, params)
    p = np.minimum(params.mass * v0, MAX_IMPULSE)
    return p if skill is None else skill.clip_impulse(p)


def throw_angle(v0: np.ndarray, travel: np.ndarray, cut: np.ndarray, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """Throw (rad, ≥ 0) of a struck ball: how far its direction turns from the line of
    centres towards the striker's direction.  The striker set off without spin at ``v0``
    (m/s) and travelled ``travel`` (m) to the contact, cut angle ``cut``.  Mirrors the
    physics' ball–ball friction (sticking impulse K⁻¹·slip scaled to μb·Jn, SPEC §2.4);
    0 for the frictionless model."""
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
    smag = np.hypot(s1, s2)
    c0, c1, c2 = params.mu_ball
    mu = c0 + c1 * np.exp(-c2 * smag)
    jn = 0.5 * (1.0 + params.e_ball) * v * np.cos(cut)  # per unit mass
    fmag = np.hypot(s1 / 7.0, s2 / 5.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.minimum(1.0, mu * jn / fmag)
        tan = np.where((jn > 0) & (fmag > 0), lam * s1 / 7.0 / jn, 0.0)
    return np.arctan(tan)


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
    cue = np.broadcast_to(cands.cue_xy, phi.shape + (2,))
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
    passes the jaw-arc centres at R + jaw radius − ``jaw_overlap`` (``jaw_window``; a ball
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
    window = jaw_window(cands.object_xy, cands.pocket, cands.object_angle, table, params, jaw_overlap)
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
    window = jaw_window(cands.object_xy, cands.pocket, cands.object_angle, table, params, JAW_OVERLAP)
    centre = 0.5 * (window[:, 0] + window[:, 1])
    half = 0.5 * widen * (window[:, 1] - window[:, 0])
    phi = np.stack([centre - half, centre + half], axis=1)
    ok = ~np.isnan(centre)
    phi = np.where(ok[:, None], phi, cands.object_angle[:, None])
    theta = _strokes_for_object_direction(cands, phi, impulse, params)
    ids = np.arange(16)[None, :]
    other = (ids != CUE) & (ids != cands.ball[:, None]) & (ids != cands.via[:, None])
    cue = np.broadcast_to(cands.cue_xy, (len(cands), 2))
    first_xy = np.where(cands.is_combination[:, None], cands.via_xy, cands.object_xy)
    reach_cue = np.hypot(*(first_xy - cue).T)
    cue_blocked = _ray_blocked(cue, theta, reach_cue, pos, other, R)
    obj_blocked = _ray_blocked(cands.object_xy, phi, cands.d2, pos, other, R)
    return ok & (cue_blocked | obj_blocked)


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


def pot_mask(batch, ball: np.ndarray, pocket: np.ndarray, first: np.ndarray) -> np.ndarray:
    """(K,) the AAD's pot criterion per simulated stroke: ``ball`` (K,) dropped in
    ``pocket`` (K,), the cue ball stayed on the table, and ``first`` (K,) was hit first."""
    rows = np.arange(len(ball))
    return (
        (batch.pocket_of[rows, ball] == pocket)
        & (batch.pocket_of[:, CUE] < 0)
        & (batch.first_contact.astype(np.int64) == first)
    )


def _dist_to_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, 16) distance from ball centres ``points`` (16, 2) to segments a → b (n, 2)."""
    seg = b - a
    L2 = np.einsum("ij,ij->i", seg, seg)
    rel = points[None, :, :] - a[:, None, :]
    t = np.einsum("nbk,nk->nb", rel, seg) / np.where(L2 > 0, L2, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    dx = rel[..., 0] - t * seg[:, None, 0]
    dy = rel[..., 1] - t * seg[:, None, 1]
    return np.hypot(dx, dy)


def _in_triangle(points: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    def side(p, q, r):
        return (q[:, None, 0] - p[:, None, 0]) * (r[None, :, 1] - p[:, None, 1]) - (q[:, None, 1] - p[:, None, 1]) * (
            r[None, :, 0] - p[:, None, 0]
        )

    s1, s2, s3 = side(a, b, points), side(b, c, points), side(c, a, points)
    return ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))


def corridor_states(table: Table, state: TableState, cands: ShotCandidates, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """(n, 16, 2) per candidate: the table reduced to the balls that can take part in the
    pot — the cue ball, the object ball(s), and every ball within 4R of the cue ball's path
    to the ghost ball (and of the via ball's path) or within 3R of the triangle between the
    object ball and the pocket's two jaws.  Other balls are removed (NaN)."""
    R = params.radius
    pos = state.positions
    n = len(cands)
    keep = np.zeros((n, 16), dtype=bool)
    keep[:, CUE] = True
    rows = np.arange(n)
    keep[rows, cands.ball] = True
    combo = cands.is_combination
    keep[rows[combo], cands.via[combo]] = True
    cue = np.broadcast_to(cands.cue_xy, (n, 2))
    with np.errstate(invalid="ignore"):
        near = _dist_to_segments(pos, cue, cands.ghost) < 4 * R
        jaws = pocket_jaws(table, R)[cands.pocket]
        obj = cands.object_xy
        tri = _in_triangle(pos, obj, jaws[:, 0], jaws[:, 1])
        for a, b in ((obj, jaws[:, 0]), (obj, jaws[:, 1]), (jaws[:, 0], jaws[:, 1])):
            tri |= _dist_to_segments(pos, a, b) < 3 * R
        near |= tri
        if combo.any():
            via = np.where(combo[:, None], cands.via_xy, obj)
            near |= _dist_to_segments(pos, via, obj) < 4 * R
    keep |= near & ~np.isnan(pos[None, :, 0])
    out = np.broadcast_to(pos, (n, 16, 2)).copy()
    out[~keep] = np.nan
    return out


class _Searcher:
    """Runs pot tests in batches: one ``simulate_batch`` call per ``run``."""

    def __init__(self, table, starts, start_of, ball, pocket, first, impulse, params, threads):
        self.table, self.starts, self.start_of = table, starts, start_of
        self.ball, self.pocket, self.first, self.impulse = ball, pocket, first, impulse
        self.params, self.threads = params, threads
        self.n_sims = 0
        self.n_calls = 0
        # Candidates whose object ball dropped while the cue ball scratched on a reduced
        # table: the removed balls may have stopped the cue ball, so that edge is suspect.
        self.scratched = np.zeros(len(ball), dtype=bool)

    def run(self, cand: np.ndarray, angles: np.ndarray, impulses: np.ndarray | None = None) -> np.ndarray:
        """Pot flags for candidate rows ``cand`` (K,) struck at ``angles`` (K,) with
        ``impulses`` (K,) N·s (default: each candidate's μp)."""
        if len(cand) == 0:
            return np.zeros(0, dtype=bool)
        self.n_calls += 1
        strokes = np.zeros((len(cand), 4))
        strokes[:, 0] = angles
        strokes[:, 1] = self.impulse[cand] if impulses is None else impulses
        self.n_sims += len(cand)
        batch = simulate_batch(
            self.table, self.starts, strokes, self.params, start_index=self.start_of[cand],
            threads=self.threads, validate=False,
        )
        ball, pocket, first = self.ball[cand], self.pocket[cand], self.first[cand]
        pots = pot_mask(batch, ball, pocket, first)
        dropped = (batch.pocket_of[np.arange(len(cand)), ball] == pocket) & (batch.first_contact.astype(np.int64) == first)
        self.scratched[cand[dropped & ~pots & (self.start_of[cand] != 0)]] = True
        return pots


def _grid_brackets(grid: np.ndarray, pots: np.ndarray, centre: np.ndarray):
    """From sorted trial angles ``grid`` (m, G) with pot flags, pick per row the potting
    trial nearest index ``centre`` (m,) and the run of potting trials around it.  Returns
    found (m,), inner (m, 2) outermost potting angle of the run [low side, high side],
    outer (m, 2) the neighbouring non-potting trial (NaN beyond the grid)."""
    m, G = grid.shape
    idx = np.arange(G)[None, :]
    cost = np.abs(idx - centre[:, None]) + np.where(pots, 0, 10 * G)
    c = np.argmin(cost, axis=1)
    found = pots[np.arange(m), c]
    miss_lo = np.where(~pots & (idx < c[:, None]), idx, -1).max(axis=1)
    miss_hi = np.where(~pots & (idx > c[:, None]), idx, G).min(axis=1)
    rows = np.arange(m)
    inner = np.stack([grid[rows, miss_lo + 1], grid[rows, miss_hi - 1]], axis=1)
    outer = np.stack(
        [
            np.where(miss_lo >= 0, grid[rows, np.maximum(miss_lo, 0)], np.nan),
            np.where(miss_hi < G, grid[rows, np.minimum(miss_hi, G - 1)], np.nan),
        ],
        axis=1,
    )
    return found, inner, outer


def _refine(search: _Searcher, cand: np.ndarray, inner: np.ndarray, outer: np.ndarray, step: np.ndarray, tol: float):
    """Bisection (and outward expansion where no miss is known yet) of both edges of the
    candidates ``cand`` (m,) from ``inner`` (m, 2) potting and ``outer`` (m, 2) missing
    angles (NaN: none known).  One simulate_batch call per iteration, over every edge still
    open; expansion stops ``SEARCH_SPAN`` from the start (the edge stays open there).
    Returns the final ``inner`` (m, 2)."""
    inner, outer = inner.copy(), outer.copy()
    sign = np.array([-1.0, 1.0])[None, :]
    step = np.broadcast_to(step[:, None], inner.shape).copy()
    limits = inner.mean(axis=1, keepdims=True) + sign * SEARCH_SPAN
    while True:
        expand = np.isnan(outer) & (sign * (limits - inner) > 0)
        bisect = ~np.isnan(outer) & (np.abs(outer - inner) > tol)
        r, s = np.nonzero(expand | bisect)
        if len(r) == 0:
            return inner
        grow = expand[r, s]
        out = inner[r, s] + sign[0, s] * step[r, s]
        out = np.where(sign[0, s] > 0, np.minimum(out, limits[r, s]), np.maximum(out, limits[r, s]))
        trial = np.where(grow, out, 0.5 * (inner[r, s] + outer[r, s]))
        ok = search.run(cand[r], trial)
        inner[r[ok], s[ok]] = trial[ok]
        outer[r[~ok], s[~ok]] = trial[~ok]
        step[r[grow], s[grow]] *= 2.0


def simulated_aad(
    table: Table,
    state: TableState,
    cands: ShotCandidates,
    params: Params = DEFAULT_PARAMS,
    *,
    impulse: np.ndarray | float | None = None,
    skill: PlayerSkill | None = None,
    rows: np.ndarray | None = None,
    tol: float = AAD_TOL,
    reduce: bool = True,
    skip_blocked: bool = True,
    threads: int = 1,
) -> AADResult:
    """The simulated AAD [θl, θu] of the candidates (SPEC §4), found for all at once.

    impulse: μp per candidate (n,) or one value (N·s); default ``default_impulse`` (clipped
        to ``skill``'s range if given).
    rows: boolean mask or indices of the candidates to search (default: ``cands.playable``);
        the others come back empty with ``searched`` False.
    tol: bracket width (rad) at which an edge is final; bounds are potting angles within
        ``tol`` of the edge.
    reduce: search on the table reduced to each candidate's corridor (``corridor_states``,
        far cheaper to simulate), then confirm θm on the full table; a candidate whose θm
        does not pot there, or for which some reduced-table stroke dropped the object ball
        but scratched the cue ball (the removed balls could have stopped it), is searched
        again on the full table.  ``reduce=False`` searches on the full table throughout.
    skip_blocked: candidates ``blocked_throughout`` are not simulated (empty, searched).
    threads: numba threads per ``simulate_batch`` call (results do not depend on it).

    Procedure: one call tries every candidate's aim (``geometric_aad`` with throw); one
    call tries a bracket around each seeded edge where the aim potted and a neighbourhood of
    ``NEIGHBOURHOOD_POINTS`` angles where it did not (the potting angle nearest the aim is
    the new start; none: AAD empty); then expansion/bisection, one call per iteration
    over every open edge.
    """
    n = len(cands)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive angle (rad), got {tol!r}")
    if impulse is None:
        imp = default_impulse(cands, params, skill)
    else:
        imp = np.broadcast_to(np.asarray(impulse, dtype=np.float64), (n,)).copy()
        if not (np.isfinite(imp).all() and (imp > 0).all() and (imp <= MAX_IMPULSE).all()):
            raise ValueError(f"impulse must lie in (0, {MAX_IMPULSE}] N·s for every candidate")
    if rows is None:
        sel = np.flatnonzero(cands.playable)
    else:
        rows = np.asarray(rows)
        if rows.dtype == bool:
            if rows.shape != (n,):
                raise ValueError(f"rows mask must have shape ({n},), got {rows.shape}")
            sel = np.flatnonzero(rows)
        else:
            sel = np.unique(rows.astype(np.int64))
            if len(sel) and (sel.min() < 0 or sel.max() >= n):
                raise ValueError("rows refers to a candidate that does not exist")
    geo_l, geo_u, geo_aim = geometric_aad(table, cands, params, imp)
    theta_l = np.full(n, np.nan)
    theta_u = np.full(n, np.nan)
    aim_pots = np.zeros(n, dtype=bool)
    searched = np.zeros(n, dtype=bool)
    searched[sel] = True
    if skip_blocked and len(sel):
        sel = sel[~blocked_throughout(table, state, cands.take(sel), params, imp[sel])]
    first = cands.first_ball
    full = state.positions[None, :, :]
    start_of = np.zeros(n, np.int64)
    reduced = np.zeros(n, dtype=bool)
    starts = full
    if reduce and len(sel):
        corridor = corridor_states(table, state, cands.take(sel), params)
        starts = np.concatenate([full, corridor])
        start_of[sel] = 1 + np.arange(len(sel))
        reduced[sel] = np.isnan(corridor[:, :, 0]).sum(axis=1) > np.isnan(full[0, :, 0]).sum()
    search = _Searcher(table, starts, start_of, cands.ball, cands.pocket, first, imp, params, threads)
    _search_rows(search, sel, geo_l, geo_u, geo_aim, cands, tol, theta_l, theta_u, aim_pots, first_pass=True)
    check = sel[reduced[sel] & ~np.isnan(theta_l[sel]) & ~search.scratched[sel]]
    if len(check) or search.scratched.any():
        search.start_of = np.zeros(n, np.int64)
        redo = check[~search.run(check, 0.5 * (theta_l[check] + theta_u[check]))]
        redo = np.union1d(redo, sel[reduced[sel] & search.scratched[sel]])
        if len(redo):
            theta_l[redo] = theta_u[redo] = np.nan
            _search_rows(search, redo, geo_l, geo_u, geo_aim, cands, tol, theta_l, theta_u, aim_pots, first_pass=False)
    empty = np.isnan(theta_l)
    mid = 0.5 * (theta_l + theta_u)
    wrapped = wrap_angle(mid)
    shift = np.where(empty, 0.0, wrapped - mid)
    return AADResult(
        theta_l=theta_l + shift, theta_u=theta_u + shift, theta_m=np.where(empty, np.nan, wrapped),
        aim_pots=aim_pots, empty=empty, searched=searched, impulse=imp, geo_l=geo_l, geo_u=geo_u,
        n_simulations=search.n_sims, n_calls=search.n_calls,
    )


def _search_rows(search, sel, geo_l, geo_u, geo_aim, cands, tol, theta_l, theta_u, aim_pots, first_pass):
    """Search the candidates ``sel``; fills theta_l/theta_u (NaN: empty) and aim_pots."""
    if len(sel) == 0:
        return
    gl, gu, aim = geo_l[sel], geo_u[sel], geo_aim[sel]
    seeded = ~np.isnan(gl)
    aim = np.where(seeded, aim, cands.aim_angle[sel])
    gl = np.where(seeded, gl, aim - NEIGHBOURHOOD_MIN / 2)
    gu = np.where(seeded, gu, aim + NEIGHBOURHOOD_MIN / 2)
    half = np.maximum(0.5 * (gu - gl), BRACKET_MIN)
    m = len(sel)
    hit = search.run(sel, aim)
    if first_pass:
        aim_pots[sel] = hit
    # Potting aims: a bracket [seed − h, seed + h] at each seeded edge.
    h = np.maximum(BRACKET_FRACTION * half, BRACKET_MIN)
    h_lo = np.minimum(h, 0.45 * np.maximum(aim - gl, 2 * BRACKET_MIN))
    h_hi = np.minimum(h, 0.45 * np.maximum(gu - aim, 2 * BRACKET_MIN))
    bgrid = np.stack([gl - h_lo, gl + h_lo, aim, gu - h_hi, gu + h_hi], axis=1)
    # Missing aims: a neighbourhood of k angles centred on the aim.
    k = NEIGHBOURHOOD_POINTS
    span = np.maximum(2.0 * half, NEIGHBOURHOOD_MIN)
    ngrid = aim[:, None] + np.linspace(-1.0, 1.0, k)[None, :] * span[:, None]
    good, lost = np.flatnonzero(hit), np.flatnonzero(~hit)
    trial_b = bgrid[good][:, [0, 1, 3, 4]]
    trial_n = ngrid[lost]
    flags = search.run(
        np.concatenate([np.repeat(sel[good], 4), np.repeat(sel[lost], k)]),
        np.concatenate([trial_b.ravel(), trial_n.ravel()]),
    )
    found = np.zeros(m, dtype=bool)
    inner = np.full((m, 2), np.nan)
    outer = np.full((m, 2), np.nan)
    step = np.zeros(m)
    if len(good):
        pots_b = np.ones((len(good), 5), dtype=bool)
        pots_b[:, [0, 1, 3, 4]] = flags[: 4 * len(good)].reshape(len(good), 4)
        found[good], inner[good], outer[good] = _grid_brackets(bgrid[good], pots_b, np.full(len(good), 2))
        step[good] = h[good]
    if len(lost):
        pots_n = flags[4 * len(good):].reshape(len(lost), k)
        found[lost], inner[lost], outer[lost] = _grid_brackets(ngrid[lost], pots_n, np.full(len(lost), k // 2))
        step[lost] = span[lost] / (k - 1)
    live = np.flatnonzero(found)
    inner = _refine(search, sel[live], inner[live], outer[live], step[live], tol)
    theta_l[sel[live]] = inner[:, 0]
    theta_u[sel[live]] = inner[:, 1]


# ---------------------------------------------------------------------------------------------
# Ps over the simulated pot set (eq. (10) without the one-interval assumption)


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
    search = _Searcher(table, state.positions[None, :, :], np.zeros(n, np.int64), cands.ball, cands.pocket,
                       cands.first_ball, aad.impulse, params, threads)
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

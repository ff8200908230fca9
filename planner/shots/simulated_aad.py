"""The simulated AAD (SPEC §4): [θl, θu] found with the simulator for all candidates of a
table at once.

A bracketing step seeded by the geometric estimate (``planner.shots.geometric_aad``), then
bisection outward from the aim to ``tol``; every step is ONE backend call over all
still-open searches (both sides of every candidate), each search running from its own
start state (``start_index``).  Reported bounds are angles that were simulated and pot;
the true edge lies within ``tol`` outside them.  Simulations go through the
``SimulationBackend`` seam (in-process ``LocalBackend`` unless one is passed).
"""

from __future__ import annotations

import math

import numpy as np

from physics import CUE, DEFAULT_PARAMS, MAX_IMPULSE, Params, Table, TableState
from planner.game.skill import PlayerSkill
from planner.shots.candidates import ShotCandidates, pocket_jaws, wrap_angle
from planner.shots.geometric_aad import (
    AAD_TOL,
    AADResult,
    blocked_throughout,
    default_impulse,
    geometric_aad,
)
from planner.simulation import LocalBackend, SimulationBackend

BRACKET_FRACTION = 0.3  # first bracket half-width as a share of the seeded half-window
BRACKET_MIN = 4e-5  # rad
SEARCH_SPAN = 0.25  # rad: an edge this far from the aim is taken as open (no bound found)

NEIGHBOURHOOD_POINTS = 9  # stroke angles tried around an aim that does not pot
NEIGHBOURHOOD_MIN = 1e-3  # rad: half-width of that neighbourhood at least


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
    object ball and the pocket's two jaws.  Other balls are removed (NaN).  A bank keeps the
    whole table (its path turns at the cushion)."""
    R = params.radius
    pos = state.positions
    n = len(cands)
    keep = np.zeros((n, 16), dtype=bool)
    keep[:, CUE] = True
    rows = np.arange(n)
    keep[rows, cands.ball] = True
    combo = cands.is_combination
    keep[rows[combo], cands.via[combo]] = True
    cue = cands.cue_xy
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
    near[cands.bank >= 0] = True
    keep |= near & ~np.isnan(pos[None, :, 0])
    out = np.broadcast_to(pos, (n, 16, 2)).copy()
    out[~keep] = np.nan
    return out


class PotTester:
    """Runs pot tests in batches: one ``backend.run`` call per ``run``."""

    def __init__(self, table, starts, start_of, ball, pocket, first, impulse, params, backend: SimulationBackend):
        self.table, self.starts, self.start_of = table, starts, start_of
        self.ball, self.pocket, self.first, self.impulse = ball, pocket, first, impulse
        self.params, self.backend = params, backend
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
        batch = self.backend.run(self.table, self.params, self.starts, self.start_of[cand], strokes)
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


def _refine(search: PotTester, cand: np.ndarray, inner: np.ndarray, outer: np.ndarray, step: np.ndarray, tol: float):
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
    backend: SimulationBackend | None = None,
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
    threads: numba threads of the in-process backend used when ``backend`` is None;
    backend: where the strokes are simulated (results do not depend on either).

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
    geo_l, geo_u, geo_aim = (np.full(n, np.nan) for _ in range(3))
    if len(sel):  # row by row: only the searched rows' estimates are needed
        geo_l[sel], geo_u[sel], geo_aim[sel] = geometric_aad(table, cands.take(sel), params, imp[sel])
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
    search = PotTester(table, starts, start_of, cands.ball, cands.pocket, first, imp, params,
                       backend or LocalBackend(threads))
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

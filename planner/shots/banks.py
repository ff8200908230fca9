"""One-rail banks (SPEC §4; issue 26): the object ball off one cushion into a pocket, in
the ``ShotCandidates`` structure of ``planner.shots.candidates``.  ``bank`` is the cushion
line the object ball's centre bounces on (``cushion_lines``: 0 x = R, 1 x = L − R, 2 y = R,
3 y = W − R; −1 for every other shot); the object ball is aimed at the pocket's aim point
mirrored in that line (ideal reflection: the simulated AAD finds where the real rebound
pots), ``d2`` is the whole path, and ``window`` the directions from the object ball whose
mirror images pass the jaws (``object_window``).  Lengths in metres, angles in radians.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from physics import CUE, DEFAULT_PARAMS, Params, Table, TableState
from planner.shots.candidates import (
    MAX_CUT_DEFAULT,
    ShotCandidates,
    angle_between,
    jaw_window,
    legal_positions,
    pocket_reachable,
    pocket_rows,
    segment_blocked,
    target_ids,
    unit_vectors,
    wrap_angle,
)

BANK_MOUTH_CLEAR = 0.15  # m: a bank's bounce this far from every pocket's mouth at least
BANK_POCKET_OFF = 0.1  # m: the pocket's aim point this far from the cushion line banked off


def cushion_lines(table: Table, radius: float) -> np.ndarray:
    """(4, 2) the lines a ball's centre bounces on: (axis, coordinate) — x = R, x = L − R,
    y = R, y = W − R."""
    return np.array([(0, radius), (0, table.length - radius), (1, radius), (1, table.width - radius)])


def _mirror(xy: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """(n, 2) points ``xy`` (n, 2) mirrored in cushion lines (n, 2) (axis, coordinate)."""
    out = xy.copy()
    axis = lines[:, 0].astype(np.int64)
    rows = np.arange(len(xy))
    out[rows, axis] = 2 * lines[:, 1] - xy[rows, axis]
    return out


def _mirror_angle(phi: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Directions mirrored in a line of constant x (axis 0: φ → π − φ) or y (axis 1: φ → −φ)."""
    return np.where(axis == 0, np.pi - phi, -phi)


def object_window(cands: ShotCandidates, table: Table, params: Params, overlap: float = 0.0) -> np.ndarray:
    """(n, 2) ``jaw_window`` of every candidate from its pocketed ball (unwrapped around
    ``object_angle``); for a bank the directions whose mirror images in its cushion line,
    from the mirrored ball, pass the jaws."""
    window = jaw_window(cands.object_xy, cands.pocket, cands.object_angle, table, params, overlap)
    banks = np.flatnonzero(cands.bank >= 0)
    if len(banks):
        lines = cushion_lines(table, params.radius)[cands.bank[banks]]
        window[banks] = _bank_window(cands.object_xy[banks], cands.pocket[banks], cands.object_angle[banks], lines,
                                     table, params, overlap)
    return window


def _bank_window(obj, pocket, phi0, lines, table: Table, params: Params, overlap: float = 0.0) -> np.ndarray:
    """The jaw window of banks: seen from the ball's mirror image, mirrored back."""
    axis = lines[:, 0].astype(np.int64)
    seen = jaw_window(_mirror(obj, lines), pocket, _mirror_angle(phi0, axis), table, params, overlap)
    return phi0[:, None] + wrap_angle(np.sort(_mirror_angle(seen, axis[:, None]), axis=1) - phi0[:, None])


def bank_shots(
    table: Table,
    state: TableState,
    targets: Iterable[int],
    params: Params = DEFAULT_PARAMS,
    *,
    max_cut: float = MAX_CUT_DEFAULT,
) -> ShotCandidates:
    """The one-rail banks at ``targets`` (object ball off one cushion into a pocket):
    target-major, then pocket, then cushion line; only where the bounce falls on the
    cushion proper, clear of every pocket's mouth (``BANK_MOUTH_CLEAR``), and the pocket
    does not lie on that cushion."""
    return _banks(table, state.positions, target_ids(state, targets, max_cut), params, max_cut)


def _banks(table: Table, pos: np.ndarray, targets: np.ndarray, params: Params, max_cut: float) -> ShotCandidates:
    R = params.radius
    geo = table.geometry(R)
    ball, pocket, aim = pocket_rows(table, targets, R)
    n_lines = 4
    ball, pocket, aim = np.repeat(ball, n_lines), np.repeat(pocket, n_lines), np.repeat(aim, n_lines, axis=0)
    bank = np.tile(np.arange(n_lines, dtype=np.int64), len(targets) * geo.mouths.shape[0])
    lines = cushion_lines(table, R)[bank]
    axis = lines[:, 0].astype(np.int64)
    rows = np.arange(len(ball))
    obj = pos[ball]
    image = _mirror(aim, lines)
    span = image[rows, axis] - obj[rows, axis]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (lines[:, 1] - obj[rows, axis]) / span
    bounce = obj + s[:, None] * (image - obj)
    mouth_gap = np.hypot(bounce[:, None, 0] - geo.mouths[None, :, 0], bounce[:, None, 1] - geo.mouths[None, :, 1])
    on_cushion = ((s > 0) & (s < 1) & (np.abs(aim[rows, axis] - lines[:, 1]) > BANK_POCKET_OFF)
                  & (mouth_gap.min(axis=1) > BANK_MOUTH_CLEAR))
    keep = np.flatnonzero(on_cushion)
    ball, pocket, aim, bank, lines, axis, obj, image, bounce = (
        a[keep] for a in (ball, pocket, aim, bank, lines, axis, obj, image, bounce))
    n = len(ball)
    cue = np.tile(pos[CUE], (n, 1))
    u, _ = unit_vectors(image - obj)
    ghost = obj - 2 * R * u
    v, dist_cg = unit_vectors(ghost - cue)
    v = np.where((dist_cg > 1e-12)[:, None], v, u)
    aim_angle = np.arctan2(v[:, 1], v[:, 0])
    cut = angle_between(v, u)
    d1 = np.hypot(obj[:, 0] - cue[:, 0], obj[:, 1] - cue[:, 1])
    d2 = np.hypot(*(bounce - obj).T) + np.hypot(*(aim - bounce).T)
    ids = np.arange(16)
    not_obj = (ids[None, :] == ball[:, None]) | (ids == CUE)[None, :]
    cue_blocked = segment_blocked(cue, ghost, pos, not_obj, 2 * R)
    object_blocked = segment_blocked(obj, bounce, pos, not_obj, 2 * R) | segment_blocked(bounce, aim, pos, not_obj, 2 * R)
    phi0 = np.arctan2(u[:, 1], u[:, 0])
    window = _bank_window(obj, pocket, phi0, lines, table, params)
    reachable = pocket_reachable(table, R, bounce, pocket, window)
    ghost_legal = legal_positions(table, R, ghost)
    playable = (cut < max_cut) & reachable & ghost_legal
    feasible = playable & ~cue_blocked & ~object_blocked
    return ShotCandidates(
        ball=ball, pocket=pocket, via=np.full(n, -1, np.int64), bank=bank, aim_angle=aim_angle, cut_angle=cut,
        cut_angle2=np.zeros(n), object_angle=phi0, window=window, d1=d1, d2=d2, d_via=np.zeros(n),
        cue_xy=cue, object_xy=obj, via_xy=np.full((n, 2), np.nan), ghost=ghost, aim_point=aim,
        cue_blocked=cue_blocked, object_blocked=object_blocked, reachable=reachable, ghost_legal=ghost_legal,
        playable=playable, feasible=feasible,
    )

"""Direct shots of many table states at once: the search tree's fast path (SPEC §4, §8).

A depth-2 tree has ~90 000 leaves, each valued by its best shot (24)/(25).  Building
``shots.candidate_shots`` and ``aad.geometric_aad`` per leaf would cost milliseconds of
Python each; ``shot_grid`` computes the same frictionless geometry for N states in one
compiled call:

- ghost-ball aim at the jaw-gap midpoint, cut angle θc, d1 (cue–object), d2 (object–aim);
- feasible: the table side of the mouth, θc < max_cut, a non-empty jaw window, a ghost ball
  where a ball may stand (``shots`` ghost legality: at the aim point or, for a ball frozen
  on a rail, at an edge of the jaw window), and no other ball centre within 2R of the cue
  ball's path to the ghost ball or of the object ball's path to the aim point (as
  ``ShotCandidates.feasible``);
- the geometric AAD: the jaw window seen from the object ball (``shots.jaw_window`` with the
  overlap of ``aad.JAW_OVERLAP``) mapped to stroke angles through the ghost ball, and the
  stroke angle θaim that sends the object ball along the window's centre line (as
  ``aad.geometric_aad`` without impulse: no throw);
- reach (optional, per state): whether the robot can play θaim (the rule of
  ``kinematics.admissible``).

``best_shot`` keeps only each state's best pot probability; ``best_shot_hand`` does the same
for ball-in-hand trials (a state with its cue ball at several spots), computing the shots'
cue-independent half once per state.  Both finish the shots highest upper bound first and
skip those whose bound cannot beat the best so far (``_pre_bound``, ``_bound``,
``_ph_bound``: exact, so the maxima are the same bit for bit).  tests/planner/shots/test_shot_grid.py holds them to
the reference implementations and to each other.

One compiled kernel set (≈ 640 lines, with the exact bounds that prune it): the kernels
share the inlined shot tests, the bounds and the table constants of
``GridGeometry.kernel_args``, so they stay in one module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from physics import DEFAULT_PARAMS, N_BALLS, OVERLAP_TOL, Params, Table, outside_depth
from planner.robot.reach import DEFAULT_PROFILE, RobotProfile
from planner.shots.candidates import MAX_CUT_DEFAULT, pocket_jaws, pocket_outward
from planner.shots.geometric_aad import JAW_OVERLAP

N_POCKETS = 6
# m: the Ps bounds are claimed only for a cue ball this far beyond contact with the object
# ball (d1 > 2R + gap), where the stroke angles' rounding (~1e-15 / (d1 − 2R) rad) stays far
# below the bounds' 1e-10 rad margin
BOUND_GAP = 1e-5

# A judge's kernel code: the pot measure ``best_shot`` maximises, as a flat float array
# (numba takes it as one argument).  Built by ``ps_code`` / ``ph_code``, read by ``_best``.
MEASURE_PS = 0.0  # code[CODE_MEASURE]: eq. (11) with σθ = code[CODE_SIGMA]
MEASURE_PH = 1.0  # code[CODE_MEASURE]: fp(κh) (16), κh of (15) with the coefficients below
CODE_MEASURE, CODE_SIGMA = 0, 1
CODE_C1, CODE_C2, CODE_C30, CODE_C31, CODE_SLOPE, CODE_INTERCEPT, CODE_CEILING = 1, 2, 3, 4, 5, 6, 7


def ps_code(sigma_theta: float) -> np.ndarray:
    """The kernel code of Ps (11) with angle noise ``sigma_theta`` (rad)."""
    return np.array([MEASURE_PS, sigma_theta])


def ph_code(c1: float, c2: float, c30: float, c31: float, slope: float, intercept: float,
            ceiling: float = 1.0) -> np.ndarray:
    """The kernel code of Ph = fp(κh) (16): κh's coefficients of (15), fp's slope,
    intercept and ceiling."""
    return np.array([MEASURE_PH, c1, c2, c30, c31, slope, intercept, ceiling])


@dataclass(frozen=True)
class GridGeometry:
    """Table constants the kernel needs, built once per (table, params, profile)."""

    mouths: np.ndarray  # (6, 2) jaw-gap midpoints (aim points)
    outward: np.ndarray  # (6, 2) unit vectors from the mouth into the pocket
    jaws: np.ndarray  # (6, 2, 2) the two jaw-arc centres of each pocket
    jaw_clear: float  # R + jaw radius − JAW_OVERLAP
    legal: tuple  # (cushions, jaws (J, 3), mouths (6, 3), R + jaw radius, box clear of jaws): where a ball may stand
    jaw_tip: float  # jaw radius + cue tip radius (reach check)
    radius: float
    length: float
    width: float
    max_cut: float
    reach: np.ndarray  # (4,) l_min, l_max, cue_length, tip_radius

    @classmethod
    def build(
        cls,
        table: Table,
        params: Params = DEFAULT_PARAMS,
        profile: RobotProfile = DEFAULT_PROFILE,
        max_cut: float = MAX_CUT_DEFAULT,
    ) -> GridGeometry:
        R = params.radius
        geo = table.geometry(R)
        jaw_r = float(geo.jaws[0, 2])
        return cls(
            mouths=np.ascontiguousarray(geo.mouths[:, :2]),
            outward=np.ascontiguousarray(pocket_outward(table, R)),
            jaws=np.ascontiguousarray(pocket_jaws(table, R)),
            jaw_clear=R + jaw_r - JAW_OVERLAP,
            legal=(np.ascontiguousarray(geo.cushions), np.ascontiguousarray(geo.jaws),
                   np.ascontiguousarray(geo.mouths), R + jaw_r, _box_clear_of_jaws(table, R, geo.jaws)),
            jaw_tip=jaw_r + profile.tip_radius,
            radius=R,
            length=table.length,
            width=table.width,
            max_cut=max_cut,
            reach=np.array([profile.l_min, profile.l_max, profile.cue_length, profile.tip_radius]),
        )


    def kernel_args(self) -> tuple:
        """The table constants in the order every kernel here takes them."""
        return (self.mouths, self.outward, self.jaws, self.jaw_clear, self.jaw_tip, self.radius, self.length,
                self.width, self.max_cut, self.reach, self.legal)


def _box_clear_of_jaws(table: Table, R: float, jaws: np.ndarray) -> bool:
    """Every point of the rectangle shrunk by R keeps R + ρ from every jaw centre."""
    near = np.stack([np.clip(jaws[:, 0], R, table.length - R), np.clip(jaws[:, 1], R, table.width - R)], axis=1)
    return bool((np.hypot(*(jaws[:, :2] - near).T) >= R + jaws[:, 2] - OVERLAP_TOL).all())


@dataclass(frozen=True, eq=False)
class ShotGrid:
    """Per state n, ball b, pocket p (N, 16, 6): the shot of ball b into pocket p.

    ok: feasible (and reachable at θaim where reach was asked); aim, lo, hi: θaim and the
    geometric AAD [θl, θu] (rad, lo/hi unwrapped around aim); cut: θc; d1, d2: metres.
    Rows of balls that are not targets are not ok.
    """

    ok: np.ndarray
    aim: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    cut: np.ndarray
    d1: np.ndarray
    d2: np.ndarray


def shot_grid(
    geom: GridGeometry, positions: np.ndarray, target_masks: np.ndarray, check_reach: np.ndarray | None = None
) -> ShotGrid:
    """Evaluate every target × pocket of N states (positions (N, 16, 2), NaN = off the
    table; target_masks (N,) int64 bit b = ball b may be played; check_reach (N,) bool)."""
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    masks = np.ascontiguousarray(target_masks, dtype=np.int64)
    n = pos.shape[0]
    reach = np.zeros(n, np.bool_) if check_reach is None else np.ascontiguousarray(check_reach, dtype=np.bool_)
    out = np.zeros((7, n, N_BALLS, N_POCKETS))
    _grid(pos, masks, reach, *geom.kernel_args(), out)
    return ShotGrid(out[0] > 0.5, out[1], out[2], out[3], out[4], out[5], out[6])


def best_shot(
    geom: GridGeometry, positions: np.ndarray, target_masks: np.ndarray, check_reach: np.ndarray, judge: np.ndarray,
    threads: int = 1,
) -> np.ndarray:
    """(N,) the best pot probability of each state's shots, computed in the kernel
    without materialising the grid; ``judge`` encodes the measure (see ``_best``).
    ``threads`` > 1 splits the states over numba threads (the same numbers)."""
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    out = np.empty(pos.shape[0])
    args = (pos, np.ascontiguousarray(target_masks, dtype=np.int64), np.ascontiguousarray(check_reach, dtype=np.bool_),
            *geom.kernel_args(), np.ascontiguousarray(judge, dtype=np.float64), out)
    chunks = max(1, min(len(pos), threads))
    if chunks == 1:
        _best(*args)
    else:
        _best_parallel(*args, chunks)
    return out


def best_shot_hand(
    geom: GridGeometry, positions: np.ndarray, target_masks: np.ndarray, check_reach: np.ndarray, judge: np.ndarray,
    owner: np.ndarray, spots: np.ndarray, threads: int = 1,
) -> np.ndarray:
    """(M,) ``best_shot`` of the states positions[owner[t]] with the cue ball moved to
    spots[t] (ball-in-hand trials; owner sorted, so each state's trials are contiguous),
    without building the M moved states: the shots' object sides are computed once per
    state.  The same numbers as ``best_shot`` over the moved states."""
    owner = np.ascontiguousarray(owner, dtype=np.int64)
    if len(owner) > 1 and (np.diff(owner) < 0).any():
        raise ValueError("owner must be sorted (each state's trials contiguous)")
    out = np.empty(len(owner))
    if len(owner) == 0:
        return out
    args = (np.ascontiguousarray(positions, dtype=np.float64), np.ascontiguousarray(target_masks, dtype=np.int64),
            np.ascontiguousarray(check_reach, dtype=np.bool_), owner, np.ascontiguousarray(spots, dtype=np.float64))
    tail = (*geom.kernel_args(), np.ascontiguousarray(judge, dtype=np.float64), out)
    chunks = max(1, min(len(owner), threads))
    if chunks == 1:
        _best_hand(*args, 0, len(owner), *tail)
    else:
        _best_hand_parallel(*args, *tail, chunks)
    return out


@njit(nogil=True, cache=True, inline="always")
def _seg_clear(pos, ax, ay, bx, by, skip1, skip2, clearance) -> bool:
    """No ball centre (other than skip1, skip2) closer than clearance to segment a→b."""
    sx = bx - ax
    sy = by - ay
    L2 = sx * sx + sy * sy
    for k in range(N_BALLS):
        if k == skip1 or k == skip2:
            continue
        px = pos[k, 0]
        if math.isnan(px):
            continue
        rx = px - ax
        ry = pos[k, 1] - ay
        t = (rx * sx + ry * sy) / L2 if L2 > 0.0 else 0.0
        t = min(1.0, max(0.0, t))
        dx = rx - t * sx
        dy = ry - t * sy
        if dx * dx + dy * dy < clearance * clearance - 1e-18:
            return False
    return True


@njit(nogil=True, cache=True, inline="always")
def _stroke_angle(cx, cy, ox, oy, phi, R) -> float:
    """Stroke angle that sends the object ball at (ox, oy) along phi (frictionless)."""
    gx = ox - 2.0 * R * math.cos(phi)
    gy = oy - 2.0 * R * math.sin(phi)
    return math.atan2(gy - cy, gx - cx)


@njit(nogil=True, cache=True, inline="always")
def _window(a0, a1, dj0, dj1, clear):
    """The directions between two jaw arcs (centres at angles a0 < a1, distances dj0, dj1)
    that pass each centre at ``clear`` (as ``shots.jaw_window``); open when hi > lo."""
    return a0 + math.asin(min(1.0, clear / dj0)), a1 - math.asin(min(1.0, clear / dj1))


@njit(nogil=True, cache=True, inline="always")
def _may_stand(x, y, R, length, width, legal) -> bool:
    """A ball centre may stand at (x, y) (``shots._legal_positions``: inside the rectangle
    shrunk by R without asking when no jaw reaches into it, else ``outside_depth``)."""
    if legal[4] and R <= x <= length - R and R <= y <= width - R:
        return True  # no jaw reaches into the box (jaw arcs tangent to the nose lines)
    return outside_depth(x, y, R, length, width, legal[0], legal[1], legal[2]) <= OVERLAP_TOL


@njit(nogil=True, cache=True)
def _ghost_legal(ox, oy, gx, gy, phi0, a0, a1, dj0, dj1, R, length, width, legal) -> bool:
    """``shots`` ghost legality: a ball may stand at the ghost (gx, gy), or at the ghost of
    an edge of the jaw window without overlap (a0, a1: the jaw-centre angles around phi0 at
    distances dj0, dj1) when that window is open."""
    if _may_stand(gx, gy, R, length, width, legal):
        return True
    lo, hi = _window(a0, a1, dj0, dj1, legal[3])
    if not hi > lo:
        return False
    for edge in (lo, hi):
        phi = phi0 + edge
        if _may_stand(ox - 2.0 * R * math.cos(phi), oy - 2.0 * R * math.sin(phi), R, length, width, legal):
            return True
    return False


@njit(nogil=True, cache=True, inline="always")
def _wrap(a) -> float:
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(nogil=True, cache=True)
def _reachable(pos, theta, length, width, reach, jaws, jaw_tip, R) -> bool:
    """kinematics.admissible for one angle: robot distance to the cushion along −θ in
    [l_min, l_max] and the cue segment behind the ball clear of balls and jaws."""
    x = pos[0, 0]
    y = pos[0, 1]
    if x < 0.0 or x > length or y < 0.0 or y > width:
        return False
    ux = -math.cos(theta)
    uy = -math.sin(theta)
    tx = x / -ux if ux < 0.0 else ((length - x) / ux if ux > 0.0 else math.inf)
    ty = y / -uy if uy < 0.0 else ((width - y) / uy if uy > 0.0 else math.inf)
    t = min(tx, ty)
    if t < reach[0] or t > reach[1]:
        return False
    s = min(reach[2], t)
    clear_ball = R + reach[3]
    for k in range(1, N_BALLS):
        px = pos[k, 0]
        if math.isnan(px):
            continue
        wx = px - x
        wy = pos[k, 1] - y
        p = min(s, max(0.0, wx * ux + wy * uy))
        if (wx - p * ux) ** 2 + (wy - p * uy) ** 2 < clear_ball * clear_ball:
            return False
    for p_ in range(jaws.shape[0]):
        for e in range(2):
            wx = jaws[p_, e, 0] - x
            wy = jaws[p_, e, 1] - y
            p = min(s, max(0.0, wx * ux + wy * uy))
            if (wx - p * ux) ** 2 + (wy - p * uy) ** 2 < jaw_tip * jaw_tip:
                return False
    return True


# The scratch row of a shot: res[0:6] what ``_shot`` reports (aim, lo, hi, cut, d1, d2),
# res[6:13] what its object side leaves for its cue side (ux, uy, gx, gy, phi0, w_lo, w_hi).
RES_LEN = 13


@njit(nogil=True, cache=True, inline="always")
def _object_side(pos, b, p, mouths, outward, jaws, jaw_clear, R, length, width, legal, res) -> bool:
    """The tests of ball b into pocket p that do not involve the cue ball (table side of
    the mouth, an open jaw window, the object ball's path, ghost legality); fills res[5]
    (d2) and res[6:13]."""
    ox = pos[b, 0]
    oy = pos[b, 1]
    ax = mouths[p, 0]
    ay = mouths[p, 1]
    if (ox - ax) * outward[p, 0] + (oy - ay) * outward[p, 1] >= 0.0:
        return False
    ux = ax - ox
    uy = ay - oy
    d2 = math.sqrt(ux * ux + uy * uy)
    ux /= d2
    uy /= d2
    gx = ox - 2.0 * R * ux
    gy = oy - 2.0 * R * uy
    if not _seg_clear(pos, ox, oy, ax, ay, 0, b, 2.0 * R):  # (the cheap test first)
        return False
    # the jaw window seen from the object ball, as angles around phi0
    phi0 = math.atan2(uy, ux)
    a0 = _wrap(math.atan2(jaws[p, 0, 1] - oy, jaws[p, 0, 0] - ox) - phi0)
    a1 = _wrap(math.atan2(jaws[p, 1, 1] - oy, jaws[p, 1, 0] - ox) - phi0)
    dj0 = math.hypot(jaws[p, 0, 0] - ox, jaws[p, 0, 1] - oy)
    dj1 = math.hypot(jaws[p, 1, 0] - ox, jaws[p, 1, 1] - oy)
    if a1 < a0:
        a0, a1 = a1, a0
        dj0, dj1 = dj1, dj0
    if a1 - a0 >= math.pi:
        return False
    w_lo, w_hi = _window(a0, a1, dj0, dj1, jaw_clear)
    if not w_hi > w_lo:
        return False
    near_rail = not legal[4] or not (3.0 * R <= ox <= length - 3.0 * R and 3.0 * R <= oy <= width - 3.0 * R)
    if near_rail and not _ghost_legal(ox, oy, gx, gy, phi0, a0, a1, dj0, dj1, R, length, width, legal):
        return False  # (an object ball 3R inside the cushions has its ghost ball inside them)
    res[5] = d2
    res[6] = ux
    res[7] = uy
    res[8] = gx
    res[9] = gy
    res[10] = phi0
    res[11] = w_lo
    res[12] = w_hi
    return True


@njit(nogil=True, cache=True, inline="always")
def _cue_side(pos, b, reach_flag, jaws, jaw_tip, R, length, width, max_cut, reach, res) -> bool:
    """The rest of the shot of ball b from the cue ball at pos[0], given its object side in
    res[5:13] (the cut, the cue ball's path to the ghost ball, the stroke angles, reach);
    fills res[0:5]."""
    cx = pos[0, 0]
    cy = pos[0, 1]
    ox = pos[b, 0]
    oy = pos[b, 1]
    ux = res[6]
    uy = res[7]
    gx = res[8]
    gy = res[9]
    phi0 = res[10]
    w_lo = res[11]
    w_hi = res[12]
    vx = gx - cx
    vy = gy - cy
    dcg = math.sqrt(vx * vx + vy * vy)
    if dcg > 1e-12:
        vx /= dcg
        vy /= dcg
    else:
        vx = ux
        vy = uy
    if not _seg_clear(pos, cx, cy, gx, gy, 0, b, 2.0 * R):
        return False
    cut = abs(math.atan2(vx * uy - vy * ux, vx * ux + vy * uy))
    if cut >= max_cut:
        return False
    t_aim = math.atan2(vy, vx)
    th_a = t_aim + _wrap(_stroke_angle(cx, cy, ox, oy, phi0 + 0.5 * (w_lo + w_hi), R) - t_aim)
    th_l = t_aim + _wrap(_stroke_angle(cx, cy, ox, oy, phi0 + w_lo, R) - t_aim)
    th_h = t_aim + _wrap(_stroke_angle(cx, cy, ox, oy, phi0 + w_hi, R) - t_aim)
    if th_l > th_h:
        th_l, th_h = th_h, th_l
    if reach_flag and not _reachable(pos, th_a, length, width, reach, jaws, jaw_tip, R):
        return False
    res[0] = th_a
    res[1] = th_l
    res[2] = th_h
    res[3] = cut
    res[4] = math.hypot(ox - cx, oy - cy)
    return True


@njit(nogil=True, cache=True, inline="always")
def _shot(pos, b, p, reach_flag, mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut, reach, legal,
          res):
    """Shot of ball b into pocket p (see the module docstring); fills res[0:6] = aim, lo,
    hi, cut, d1, d2 (``res`` has RES_LEN rows) and returns whether it is ok.  Its tests
    only reject, so splitting them into an object and a cue side changes no result."""
    return (_object_side(pos, b, p, mouths, outward, jaws, jaw_clear, R, length, width, legal, res)
            and _cue_side(pos, b, reach_flag, jaws, jaw_tip, R, length, width, max_cut, reach, res))


@njit(nogil=True, cache=True, inline="always")
def _prunable(judge, max_cut) -> bool:
    """Whether the bounds (``_pre_bound``, ``_bound``, ``_ph_bound``) hold for this measure:
    for Ps (11) when σθ > 0; for fp(κh) when fp
    rises with κh and cos θc's exponent c30 + c31 θc is ≥ 0 on [0, max_cut]."""
    if judge[CODE_MEASURE] == MEASURE_PS:
        return judge[CODE_SIGMA] > 0.0  # (σθ = 0: every bound would be infinite)
    return judge[CODE_SLOPE] >= 0.0 and min(judge[CODE_C30], judge[CODE_C30] + judge[CODE_C31] * max_cut) >= 0.0


@njit(nogil=True, cache=True)
def _pocket_spans(mouths, jaws):
    """(6, 2) per pocket: the distance between its two jaw-arc centres, and the farthest
    either lies from the aim point (what ``_pre_bound`` needs)."""
    out = np.empty((N_POCKETS, 2))
    for p in range(N_POCKETS):
        out[p, 0] = math.hypot(jaws[p, 0, 0] - jaws[p, 1, 0], jaws[p, 0, 1] - jaws[p, 1, 1])
        out[p, 1] = max(math.hypot(jaws[p, 0, 0] - mouths[p, 0], jaws[p, 0, 1] - mouths[p, 1]),
                        math.hypot(jaws[p, 1, 0] - mouths[p, 0], jaws[p, 1, 1] - mouths[p, 1]))
    return out


@njit(nogil=True, cache=True, inline="always")
def _pre_bound(pos, b, p, mouths, spans, jaw_clear, R, judge) -> float:
    """An upper bound of the shot's ``_value`` from the positions alone, before its object
    side (``_bound``'s reasoning, cheaper):

    Ps: the jaw centres, L apart and at least m = d2 − (their farthest from the aim point)
    from the object ball, subtend at most 2 asin(L / 2m) ≤ 2x / √(1 − x²), x = L / 2m; the
    window loses at least 2 · clear / (d2 + that farthest) of it; its stroke angles and Ps
    are bounded as in ``_bound``.
    fp(κh) (``_prunable``): κh ≤ 1 / (d1^c1 d2^c2)."""
    ox = pos[b, 0]
    oy = pos[b, 1]
    d1 = math.sqrt((ox - pos[0, 0]) ** 2 + (oy - pos[0, 1]) ** 2)
    d2 = math.sqrt((mouths[p, 0] - ox) ** 2 + (mouths[p, 1] - oy) ** 2)
    if judge[CODE_MEASURE] != MEASURE_PS:
        return _ph_bound(d1, d2, judge)
    sig = judge[CODE_SIGMA] * math.sqrt(2.0)
    m = d2 - spans[p, 1]
    x = 0.5 * spans[p, 0] / m if m > 0.0 else 1.0
    if not sig > 0.0 or not d1 > 2.0 * R + BOUND_GAP or not x < 0.99:
        return math.inf
    window = 2.0 * x / math.sqrt(1.0 - x * x) - 2.0 * min(1.0, jaw_clear / (d2 + spans[p, 1]))
    width = (max(window, 0.0) * 2.0 * R / (d1 - 2.0 * R) + 1e-10) * (1.0 + 1e-9)
    return math.erf(0.5 * width / sig) + 1e-12


@njit(nogil=True, cache=True, inline="always")
def _ph_bound(d1, d2, judge) -> float:
    """An upper bound of fp(κh) (16) of a shot at distances d1, d2 where ``_prunable``:
    cos θc^(c30 + c31 θc) ≤ 1, so κh ≤ 1 / (d1^c1 d2^c2)."""
    if not (d1 > 0.0 and d2 > 0.0):
        return math.inf
    kappa = 1.0 / (d1 ** judge[CODE_C1] * d2 ** judge[CODE_C2])
    bound = min(judge[CODE_CEILING], max(0.0, judge[CODE_SLOPE] * kappa * (1.0 + 1e-9) + judge[CODE_INTERCEPT])) + 1e-12
    return math.inf if math.isnan(bound) else bound  # (NaN: no bound)


@njit(nogil=True, cache=True, inline="always")
def _bound(res, d1, R, judge) -> float:
    """An upper bound of ``_value`` of a Ps (11) shot from its object side (res[11:13]) and
    d1, above any rounding of ``_value``: a shot whose bound does not beat the best so far
    cannot change the maximum, and its cue side is skipped (the same maximum, bit for bit).
    The stroke angles of the window [w_lo, w_hi] span at most (w_hi − w_lo) · 2R / (d1 − 2R)
    (the ghost ball turns about the object ball at 2R, seen from at least d1 − 2R), and Ps
    of an interval of width W is at most erf(W / (2√2 σθ)), its value when centred."""
    sig = judge[CODE_SIGMA] * math.sqrt(2.0)
    if not sig > 0.0 or not d1 > 2.0 * R + BOUND_GAP:
        return math.inf
    width = ((res[12] - res[11]) * 2.0 * R / (d1 - 2.0 * R) + 1e-10) * (1.0 + 1e-9)
    return math.erf(0.5 * width / sig) + 1e-12


@njit(nogil=True, cache=True, inline="always")
def _highest_first(bound, shot, done, n) -> float:
    """Swap the highest of bound[done:n] (and its shot) into place ``done``; return it (a
    selection step: the kernels finish shots highest bound first and stop early)."""
    k = done
    for i in range(done + 1, n):
        if bound[i] > bound[k]:
            k = i
    shot[k], shot[done] = shot[done], shot[k]
    bound[k], bound[done] = bound[done], bound[k]
    return bound[done]


@njit(nogil=True, cache=True, inline="always")
def _value(res, judge) -> float:
    """The pot probability of a shot (res[0:6]) under the kernel code ``judge``
    (``ps_code``: eq. (11); ``ph_code``: fp(κh) (16))."""
    if judge[CODE_MEASURE] == MEASURE_PS:
        sig = judge[CODE_SIGMA] * math.sqrt(2.0)
        if sig > 0.0:
            return 0.5 * (math.erf((res[2] - res[0]) / sig) - math.erf((res[1] - res[0]) / sig))
        return 1.0 if res[1] <= res[0] <= res[2] else 0.0
    c = math.cos(res[3])
    kappa = (c ** (judge[CODE_C30] + judge[CODE_C31] * res[3])
             / (res[4] ** judge[CODE_C1] * res[5] ** judge[CODE_C2]))
    return min(judge[CODE_CEILING], max(0.0, judge[CODE_SLOPE] * kappa + judge[CODE_INTERCEPT]))


@njit(nogil=True, cache=True)
def _grid(pos_all, masks, reach_flags, mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut, reach, legal,
          out):
    res = np.empty(RES_LEN)
    for s in range(pos_all.shape[0]):
        pos = pos_all[s]
        if math.isnan(pos[0, 0]):
            continue
        for b in range(1, N_BALLS):
            if not (masks[s] >> b) & 1 or math.isnan(pos[b, 0]):
                continue
            for p in range(N_POCKETS):
                if _shot(pos, b, p, reach_flags[s], mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width,
                         max_cut, reach, legal, res):
                    out[0, s, b, p] = 1.0
                    for c in range(6):
                        out[1 + c, s, b, p] = res[c]


@njit(nogil=True, cache=True)
def _best(pos_all, masks, reach_flags, mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut, reach,
          legal, judge, out):
    """out[s] = the best pot probability of state s under the kernel code ``judge``
    (``ps_code``: eq. (11); ``ph_code``: fp(κh) (16)).  Where the measure has bounds
    (``_prunable``) the shots are finished in the order of their ``_pre_bound``, highest
    first, and the state is done when the highest left does not beat the best (``_bound``
    also guards each cue side); the maximum is the same bit for bit."""
    res = np.empty(RES_LEN)
    prune = _prunable(judge, max_cut)
    ps = prune and judge[CODE_MEASURE] == MEASURE_PS
    spans = _pocket_spans(mouths, jaws)
    shot = np.empty(N_BALLS * N_POCKETS, np.int64)
    pre = np.empty(N_BALLS * N_POCKETS)
    for s in range(pos_all.shape[0]):
        pos = pos_all[s]
        out[s] = 0.0
        if math.isnan(pos[0, 0]):
            continue
        n = 0
        for b in range(1, N_BALLS):
            if not (masks[s] >> b) & 1 or math.isnan(pos[b, 0]):
                continue
            for p in range(N_POCKETS):
                shot[n] = b * N_POCKETS + p
                pre[n] = _pre_bound(pos, b, p, mouths, spans, jaw_clear, R, judge) if prune else math.inf
                n += 1
        best = 0.0
        for done in range(n):
            if prune and _highest_first(pre, shot, done, n) <= best:
                break
            b = shot[done] // N_POCKETS
            p = shot[done] % N_POCKETS
            if not _object_side(pos, b, p, mouths, outward, jaws, jaw_clear, R, length, width, legal, res):
                continue
            if ps and _bound(res, math.hypot(pos[b, 0] - pos[0, 0], pos[b, 1] - pos[0, 1]), R, judge) <= best:
                continue
            if _cue_side(pos, b, reach_flags[s], jaws, jaw_tip, R, length, width, max_cut, reach, res):
                best = max(best, _value(res, judge))
        out[s] = best


@njit(nogil=True, cache=True)
def _best_hand(pos_all, masks, reach_flags, owner, spots, lo, hi, mouths, outward, jaws, jaw_clear, jaw_tip, R,
               length, width, max_cut, reach, legal, judge, out):
    """out[t] for trials lo..hi−1: ``_best`` of state owner[t] with the cue ball moved to
    spots[t] (a ball-in-hand spot).  Trials of one state are contiguous; the object sides
    of its shots do not depend on the cue ball, so they are computed once per run of a
    state and reused; each trial's shots are finished highest bound first (``_bound``,
    ``_ph_bound``): the same numbers as ``_best`` over the moved states."""
    tab = np.empty((N_BALLS * N_POCKETS, RES_LEN))
    ok = np.zeros(N_BALLS * N_POCKETS, np.bool_)
    trial = np.empty((N_BALLS, 2))
    prune = _prunable(judge, max_cut)
    ps = judge[CODE_MEASURE] == MEASURE_PS
    shot = np.empty(N_BALLS * N_POCKETS, np.int64)
    bound = np.empty(N_BALLS * N_POCKETS)
    for t in range(lo, hi):
        k = owner[t]
        if t == lo or owner[t - 1] != k:
            pos = pos_all[k]
            for i in range(N_BALLS):
                trial[i, 0] = pos[i, 0]
                trial[i, 1] = pos[i, 1]
            for b in range(N_BALLS):
                for p in range(N_POCKETS):
                    ok[b * N_POCKETS + p] = (b > 0 and ((masks[k] >> b) & 1) != 0 and not math.isnan(pos[b, 0])
                                             and _object_side(pos, b, p, mouths, outward, jaws, jaw_clear, R, length,
                                                              width, legal, tab[b * N_POCKETS + p]))
        trial[0, 0] = spots[t, 0]
        trial[0, 1] = spots[t, 1]
        n = 0
        for r in range(N_BALLS * N_POCKETS):
            if ok[r]:
                b = r // N_POCKETS
                d1 = math.hypot(trial[b, 0] - trial[0, 0], trial[b, 1] - trial[0, 1])
                shot[n] = r
                bound[n] = (_bound(tab[r], d1, R, judge) if ps else _ph_bound(d1, tab[r, 5], judge)) if prune else math.inf
                n += 1
        best = 0.0
        for done in range(n):  # highest bound first, as in ``_best``
            if prune and _highest_first(bound, shot, done, n) <= best:
                break
            r = shot[done]
            if _cue_side(trial, r // N_POCKETS, reach_flags[k], jaws, jaw_tip, R, length, width, max_cut, reach, tab[r]):
                best = max(best, _value(tab[r], judge))
        out[t] = best


@njit(nogil=True, cache=True, parallel=True)
def _best_hand_parallel(pos_all, masks, reach_flags, owner, spots, mouths, outward, jaws, jaw_clear, jaw_tip, R,
                        length, width, max_cut, reach, legal, judge, out, nchunks):
    """``_best_hand`` with the trials split into ``nchunks`` ranges run on numba threads."""
    n = owner.shape[0]
    for c in prange(nchunks):
        _best_hand(pos_all, masks, reach_flags, owner, spots, c * n // nchunks, (c + 1) * n // nchunks, mouths,
                   outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut, reach, legal, judge, out)


@njit(nogil=True, cache=True, parallel=True)
def _best_parallel(pos_all, masks, reach_flags, mouths, outward, jaws, jaw_clear, jaw_tip, R, length, width, max_cut,
                   reach, legal, judge, out, nchunks):
    """``_best`` with the states split into ``nchunks`` ranges run on numba threads."""
    n = pos_all.shape[0]
    for c in prange(nchunks):
        lo = c * n // nchunks
        hi = (c + 1) * n // nchunks
        _best(pos_all[lo:hi], masks[lo:hi], reach_flags[lo:hi], mouths, outward, jaws, jaw_clear, jaw_tip, R, length,
              width, max_cut, reach, legal, judge, out[lo:hi])

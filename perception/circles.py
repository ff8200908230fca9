"""Finding balls in a foreground score image: candidates from the distance transform of
the foreground (touching balls keep one peak each), then a sub-pixel fit of each ball to
the edges found along rays from its centre.

Edges: along each of ``N_RAYS`` rays the score is sampled (bilinear) and the edge is
where it falls below half its value just inside the expected rim — the silhouette's
antialiased step.  A ray with no such fall near the expected radius (into a touching
ball, under a cue, into an arm) gives no edge.

Fits, known ball radius: with a camera (``fit_on_camera``), the ball centre (X, Y) at
z = R whose tangent cone meets every edge ray, plus a small common offset δ for the edge
detector's bias; without one (``fit_in_image``), a circle (u, v, r) with r held near the
expected radius.  Both are Gauss–Newton with one round of outlier rejection.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .camera import Camera
from .scene import R

N_RAYS = 48
STEP_PX = 0.25
INNER, OUTER = 0.45, 1.45  # ray samples span these multiples of the expected radius
EDGE_BAND = 0.3  # an edge counts within ± this share of the expected radius
PRIOR_PX = 0.5  # σ of the edge offset δ (camera fit) or of the radius (image fit), px


@dataclass(frozen=True)
class Edges:
    """(K, N_RAYS, 2) edge pixels and (K, N_RAYS) which rays found one."""

    points: np.ndarray
    valid: np.ndarray


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """The mask with every enclosed hole filled (a ball whose centre matches the cloth)."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = np.zeros_like(mask)
    cv2.drawContours(out, contours, -1, 255, cv2.FILLED)
    return out


def candidates(mask: np.ndarray, r_min_px: float) -> np.ndarray:
    """(K, 2) pixel centres: local maxima of the foreground's distance transform at least
    0.55 ``r_min_px`` deep, strongest first, none within 0.8 ``r_min_px`` of a stronger one."""
    dt = cv2.distanceTransform(mask, cv2.DIST_L2, 5)
    k = max(3, int(r_min_px) | 1)
    peak = (dt >= cv2.dilate(dt, np.ones((k, k), np.uint8))) & (dt >= 0.55 * r_min_px)
    vs, us = np.nonzero(peak)
    order = np.argsort(-dt[vs, us], kind="stable")
    pts = np.column_stack([us[order], vs[order]]).astype(np.float64)
    kept: list[np.ndarray] = []
    for p in pts:
        if all(np.hypot(*(p - q)) >= 0.8 * r_min_px for q in kept):
            kept.append(p)
    return np.array(kept).reshape(-1, 2)


HOUGH_MIN = 0.2  # of a ball's circumference: the least rim that votes a candidate in


def score_gradient(score: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The lightly smoothed score's gradient (x, y), for ``rim_candidates``."""
    smooth = cv2.GaussianBlur(score, (0, 0), 1.0)
    return cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3)


def rim_candidates(gradient: tuple[np.ndarray, np.ndarray], mask: np.ndarray, radius_map: np.ndarray,
                   r_min_px: float) -> np.ndarray:
    """(K, 2) pixel centres voted by the foreground's outline (a circular Hough transform
    at the known radius): each outline pixel votes one radius inward along the score's
    gradient.  Balls in a cluster, whose foreground is one blob, keep a peak each while
    some of their rim faces the cloth.  ``gradient``: ``score_gradient`` of the score;
    ``radius_map``: the expected radius (px) at each of its pixels."""
    outline = (mask > 0) & (cv2.erode(mask, np.ones((3, 3), np.uint8)) == 0)
    vs, us = np.nonzero(outline)
    if len(vs) == 0:
        return np.zeros((0, 2))
    gx, gy = gradient[0][vs, us], gradient[1][vs, us]
    norm = np.hypot(gx, gy)
    ok = norm > 1e-3
    vs, us, gx, gy, norm = vs[ok], us[ok], gx[ok], gy[ok], norm[ok]
    r = radius_map[vs, us]
    cu = np.rint(us + r * gx / norm).astype(int)
    cv = np.rint(vs + r * gy / norm).astype(int)
    h, w = mask.shape
    inside = (cu >= 0) & (cu < w) & (cv >= 0) & (cv < h)
    acc = np.bincount(cv[inside] * w + cu[inside], minlength=h * w).astype(np.float32).reshape(h, w)
    acc = cv2.boxFilter(acc, -1, (3, 3), normalize=False)
    k = max(3, int(r_min_px) | 1)
    peak = (acc >= cv2.dilate(acc, np.ones((k, k), np.uint8))) & (acc >= HOUGH_MIN * 2 * np.pi * r_min_px)
    pv, pu = np.nonzero(peak)
    order = np.argsort(-acc[pv, pu], kind="stable")
    kept: list[np.ndarray] = []
    for p in np.column_stack([pu[order], pv[order]]).astype(np.float64):
        if all(np.hypot(*(p - q)) >= 0.8 * r_min_px for q in kept):
            kept.append(p)
    return np.array(kept).reshape(-1, 2)


def find_edges(score: np.ndarray, centres: np.ndarray, radii: np.ndarray, min_level: float) -> Edges:
    """Edges along ``N_RAYS`` rays from each of ``centres`` (K, 2) for expected ``radii``
    px: (K,) one per ball, or (K, N_RAYS) one per ray (a ball's image is no circle off the
    optical axis or through a lens: ``silhouette_radii``)."""
    k = len(centres)
    radii = np.asarray(radii, dtype=np.float64)
    if radii.ndim == 1:
        radii = np.repeat(radii[:, None], N_RAYS, axis=1)
    theta = np.arange(N_RAYS) * (2 * np.pi / N_RAYS)
    direction = np.stack([np.cos(theta), np.sin(theta)], -1)  # (N, 2)
    n_s = int(np.ceil((OUTER - INNER) * radii.max() / STEP_PX)) + 1
    rho = (INNER * radii[..., None] + np.arange(n_s)[None, None, :] * STEP_PX).astype(np.float32)  # (K, N, S)
    c = centres.astype(np.float32)
    d = direction.astype(np.float32)
    mx = (c[:, None, None, 0] + rho * d[None, :, None, 0]).reshape(k * N_RAYS, n_s)
    my = (c[:, None, None, 1] + rho * d[None, :, None, 1]).reshape(k * N_RAYS, n_s)
    prof = cv2.remap(score, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    prof = prof.reshape(k, N_RAYS, n_s)
    rim = np.clip(np.rint((radii - 2.0 - INNER * radii) / STEP_PX).astype(int), 0, n_s - 2)  # (K, N)
    ref = np.take_along_axis(prof, rim[..., None], 2)[..., 0]  # (K, N)
    level = 0.5 * ref
    idx = np.arange(n_s)[None, None, :]
    below = (prof < level[..., None]) & (idx > rim[..., None])
    j = np.argmax(below, axis=2)  # first sample below the level past the rim
    found = below.any(axis=2) & (ref >= min_level)
    jm = np.clip(j - 1, 0, n_s - 1)
    s0 = np.take_along_axis(prof, jm[..., None], 2)[..., 0]
    s1 = np.take_along_axis(prof, j[..., None], 2)[..., 0]
    frac = np.clip((s0 - level) / np.maximum(s0 - s1, 1e-6), 0.0, 1.0)
    r_edge = INNER * radii + (jm + frac) * STEP_PX
    found &= np.abs(r_edge - radii) <= EDGE_BAND * radii
    points = centres[:, None, :] + r_edge[..., None] * direction[None, :, :]
    return Edges(points, found)


def silhouette_radii(camera: Camera, xy: np.ndarray, n_rays: int = N_RAYS) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) projected centres and (K, ``n_rays``) distances (px) from them to the image
    of the silhouette of balls centred R above the table at ``xy`` (K, 2), along the rays
    of ``find_edges``: the tangent cone from the camera, projected through its lens."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    k, m = len(xy), 64
    centres = np.column_stack([xy, np.full(k, R)])
    v = centres - camera.centre
    d = np.linalg.norm(v, axis=1, keepdims=True)
    v /= d
    e1 = np.cross(v, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(v, e1)
    phi = np.arange(m) * (2 * np.pi / m)
    ring_c = centres - (R * R / d) * v  # the tangent circle's centre and radius on the sphere
    ring_r = R * np.sqrt(1 - (R / d) ** 2)
    ring = ring_c[:, None, :] + ring_r[:, None, :] * (np.cos(phi)[None, :, None] * e1[:, None, :]
                                                     + np.sin(phi)[None, :, None] * e2[:, None, :])
    px = camera.project(np.concatenate([centres, ring.reshape(-1, 3)])).astype(np.float64)
    c_px, ring_px = px[:k], px[k:].reshape(k, m, 2)
    rel = ring_px - c_px[:, None, :]
    ang = np.mod(np.arctan2(rel[..., 1], rel[..., 0]), 2 * np.pi)
    rad = np.hypot(rel[..., 0], rel[..., 1])
    order = np.argsort(ang, axis=1)
    ang, rad = np.take_along_axis(ang, order, 1), np.take_along_axis(rad, order, 1)
    # each row closed round the circle, the rows laid end to end 4π apart: one interpolation for all
    ang = np.concatenate([ang[:, -1:] - 2 * np.pi, ang, ang[:, :1] + 2 * np.pi], axis=1)
    rad = np.concatenate([rad[:, -1:], rad, rad[:, :1]], axis=1)
    shift = 4 * np.pi * np.arange(k)[:, None]
    theta = np.arange(n_rays) * (2 * np.pi / n_rays)
    out = np.interp((theta[None, :] + shift).ravel(), (ang + shift).ravel(), rad.ravel()).reshape(k, n_rays)
    return c_px, out


def angular_gaps(valid: np.ndarray) -> np.ndarray:
    """(K,) the largest run of rays without an edge in each row of ``valid`` (K, N), as an
    angle (rad; 2π when none has one): from each ray with an edge back to the one before
    it, round the circle."""
    n = valid.shape[1]
    twice = np.concatenate([valid, valid], axis=1)
    last = np.maximum.accumulate(np.where(twice, np.arange(2 * n), -1), axis=1)  # the last edge at or before each ray
    steps = np.where(twice[:, n:], np.arange(n, 2 * n) - last[:, n - 1:2 * n - 1], 0).max(axis=1)
    return np.where(valid.any(axis=1), steps, n) * (2 * np.pi / n)


@dataclass(frozen=True)
class BallFit:
    """One fitted ball: table ``xy`` (m), image ``centre_px`` (the projected centre),
    apparent ``radius_px``, edge residual ``rms_px``, rays with an edge used ``edges``."""

    xy: np.ndarray
    centre_px: np.ndarray
    radius_px: float
    rms_px: float
    edges: int


def _gauss_newton(residual, x0: np.ndarray, steps: np.ndarray, iterations: int = 8) -> np.ndarray:
    x = x0.astype(np.float64)
    for _ in range(iterations):
        r0 = residual(x)
        J = np.empty((len(r0), len(x)))
        for i, h in enumerate(steps):
            e = np.zeros_like(x)
            e[i] = h
            J[:, i] = (residual(x + e) - r0) / h
        dx, *_ = np.linalg.lstsq(J, -r0, rcond=None)
        x = x + dx
        if np.all(np.abs(dx) < steps * 1e-2):
            break
    return x


def _robust(fit, points: np.ndarray):
    """Fit, drop edges whose residual exceeds max(3 MAD, 0.6 px), fit again."""
    params, res = fit(points, None)
    bad = np.abs(res) > max(3.0 * 1.4826 * np.median(np.abs(res - np.median(res))), 0.6)
    keep = ~bad
    if keep.sum() >= 6 and bad.any():
        params, res = fit(points[keep], params)
    else:
        keep = np.ones(len(points), bool)
    return params, res, keep


def fit_on_camera(camera: Camera, points: np.ndarray, xy0: np.ndarray) -> BallFit | None:
    """The ball centre (X, Y, R) whose silhouette passes through edge ``points`` (M, 2) px."""
    points = np.asarray(points, dtype=np.float64).reshape(1, -1, 2)
    return fit_balls_on_camera(camera, points, np.ones(points.shape[:2], bool), np.asarray(xy0)[None])[0]


def fit_balls_on_camera(camera: Camera, points: np.ndarray, valid: np.ndarray, xy0: np.ndarray) -> list[BallFit | None]:
    """``fit_on_camera`` for K balls at once: edge ``points`` (K, N, 2) px of which
    ``valid`` (K, N) count, starting from table ``xy0`` (K, 2); None for a ball with fewer
    than 6 edges.  Each ball is its own Gauss–Newton (its 3 × 3 normal equations), the
    K of them stepped together."""
    points = np.asarray(points, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool) & (valid.sum(axis=1, keepdims=True) >= 6)
    k, n = valid.shape
    w = np.zeros((k, n, 3))
    if valid.any():
        w[valid] = camera.rays(points[valid])
    x = np.column_stack([np.asarray(xy0, dtype=np.float64).reshape(k, 2), np.zeros(k)])
    x = _camera_gauss_newton(camera, w, valid, x)
    res = _silhouette_residual(camera, w, x)[0]
    # one round of outlier rejection: edges whose residual exceeds max(3 MAD, 0.6 px), then fit again
    mad = _row_medians(np.abs(res - _row_medians(res, valid)[:, None]), valid)[:, None]
    bad = valid & (np.abs(res) > np.maximum(3.0 * 1.4826 * mad, 0.6))
    keep = valid & ~bad
    again = (keep.sum(axis=1) >= 6) & bad.any(axis=1)
    keep[~again] = valid[~again]
    if again.any():
        x[again] = _camera_gauss_newton(camera, w[again], keep[again], x[again])
        res[again] = _silhouette_residual(camera, w[again], x[again])[0]
    centres = np.column_stack([x[:, :2], np.full(k, R)])
    px = camera.project(centres)
    d = np.linalg.norm(centres - camera.centre, axis=1)
    radius = camera.focal_px * np.tan(np.arcsin(R / d))
    used = keep.sum(axis=1)
    rms = np.sqrt(np.where(keep, res * res, 0.0).sum(axis=1) / np.maximum(used, 1))
    return [BallFit(x[i, :2].copy(), px[i], float(radius[i]), float(rms[i]), int(used[i])) if valid[i].any() else None
            for i in range(k)]


def _row_medians(values: np.ndarray, use: np.ndarray) -> np.ndarray:
    """(K,) the median of each row of ``values`` (K, N) over its ``use``; 0 where none."""
    n = use.sum(axis=1)
    ordered = np.sort(np.where(use, values, np.inf), axis=1)
    lo, hi = np.maximum((n - 1) // 2, 0), np.maximum(n // 2, 0)
    rows = np.arange(len(values))
    return np.where(n > 0, 0.5 * (ordered[rows, lo] + ordered[rows, hi]), 0.0)


def _silhouette_residual(camera: Camera, w: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, N) px residuals of edge rays ``w`` (K, N, 3) from the silhouettes of balls
    ``x`` (K, 3: X, Y, the edge offset δ rad) and their Jacobian (K, N, 3):
    the angle between ray and ball centre less the tangent cone's half-angle and δ."""
    o, f = camera.centre, camera.focal_px
    oc = np.column_stack([x[:, :2], np.full(len(x), R)]) - o
    d = np.linalg.norm(oc, axis=1)
    u = oc / d[:, None]
    cos_a = np.clip(np.einsum("kni,ki->kn", w, u), -1.0, 1.0)
    res = (np.arccos(cos_a) - np.arcsin(R / d)[:, None] - x[:, 2:3]) * f
    # d alpha/dX = -(w - cos_a u)·e_X / (d sin a); d asin(R/d)/dX = -R u_X / (d^2 sqrt(1 - R^2/d^2))
    sin_a = np.sqrt(np.maximum(1.0 - cos_a * cos_a, 1e-12))
    cone = R / (d * d * np.sqrt(1.0 - (R / d) ** 2))
    J = np.empty(w.shape)
    for j in range(2):
        J[..., j] = f * (-(w[..., j] - cos_a * u[:, None, j]) / (d[:, None] * sin_a) + (cone * u[:, j])[:, None])
    J[..., 2] = -f
    return res, J


def _camera_gauss_newton(camera: Camera, w: np.ndarray, use: np.ndarray, x: np.ndarray,
                         iterations: int = 8) -> np.ndarray:
    """Gauss–Newton on each ball's edges ``use`` (K, N) with the prior δ ~ N(0, PRIOR_PX / f);
    a ball stops once its step is below (1e-7 m, 1e-7 m, 1e-8 rad)."""
    f = camera.focal_px
    x = x.copy()
    active = use.any(axis=1)
    m = use.astype(np.float64)
    prior = np.zeros((3, 3))
    prior[2, 2] = (f / PRIOR_PX) ** 2
    for _ in range(iterations):
        if not active.any():
            break
        res, J = _silhouette_residual(camera, w[active], x[active])
        mk = m[active]
        A = np.einsum("kni,knj,kn->kij", J, J, mk) + prior
        b = np.einsum("kni,kn,kn->ki", J, res, mk)
        b[:, 2] += (f / PRIOR_PX) ** 2 * x[active, 2]
        dx = np.linalg.solve(A, -b[..., None])[..., 0]
        idx = np.flatnonzero(active)
        x[idx] += dx
        active[idx[np.all(np.abs(dx) < [1e-7, 1e-7, 1e-8], axis=1)]] = False
    return x


def fit_in_image(points: np.ndarray, uv0: np.ndarray, r_expected: float) -> tuple[np.ndarray, float, float, int] | None:
    """A circle (centre, radius) through edge ``points`` (M, 2) px, radius held near
    ``r_expected``: (centre, radius, rms px, edges used)."""
    if len(points) < 6:
        return None

    def fit(pts: np.ndarray, start):
        def residual(p: np.ndarray) -> np.ndarray:
            return np.concatenate([np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]) - p[2],
                                   [(p[2] - r_expected) / PRIOR_PX]])

        x0 = np.array([*uv0, r_expected]) if start is None else start
        p = _gauss_newton(residual, x0, np.array([1e-3, 1e-3, 1e-3]))
        return p, residual(p)[:-1]

    p, res, keep = _robust(fit, points)
    return p[:2], float(p[2]), float(np.sqrt(np.mean(res**2))), int(keep.sum())

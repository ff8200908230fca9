"""The pipeline on one frame (STYLE principle 11): segment → candidates → fit circles →
lift to the table frame → identify.  ``Detector`` holds what the calibration fixes (the
lift, the table region, the empty table's colours and light); ``detect`` is the rest.

Nothing here reads anything but the frame's pixels and the calibration."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from physics import Table

from . import colours
from .calibration import Calibration
from .circles import (
    N_RAYS,
    BallFit,
    angular_gaps,
    candidates,
    fill_holes,
    find_edges,
    fit_balls_on_camera,
    fit_in_image,
    rim_candidates,
    score_gradient,
    silhouette_radii,
)
from .clusters import best_place, residual_blobs, tangent_places, touching
from .identify import Palette, assign, disc_view, logliks, posteriors, sphere_view
from .lift import Lift, PnPLift, lift_from
from .scene import R
from .segment import difference, lab, table_region

FOREGROUND = 12.0  # ΔE above which a pixel is not the empty table
MIN_EDGES = 12  # of circles.N_RAYS rays
MAX_GAP = np.radians(200.0)  # the edges found must surround the ball this well
MAX_RMS_PX = 1.0
MIN_CONFIDENCE = 0.9  # below this an identity is ambiguous
ROUNDS = 3
DARK_L = 15.0  # Lab lightness below which the empty table is a pocket's dark
BLIND_BEYOND_PX = 1.5  # a ray is blind where it meets the dark at the expected rim or this far beyond
MIN_MOVE_EDGES = 6  # a first fit this short of edges only moves its candidate towards its ball
MIN_LEFT = 0.3  # of a ball's disc: a later round looks only in windows with this much foreground left (clusters.MIN_BLOB)
COARSE = 2  # where balls may be is looked for in the frame shrunk this many times
COARSE_LEVEL = 0.5  # of FOREGROUND: a shrunk pixel this far from the empty table may hold part of a ball


@dataclass(frozen=True, eq=False)
class Detections:
    """The balls found in one frame, K of them: table ``xy`` (K, 2) m, image
    ``centre_px`` (K, 2), ``radius_px``, fit ``rms_px`` and ``edges`` (K,), the assigned
    ``ids`` (K,; −1 none), their ``confidence`` (K,) and the ``posterior`` (K, 16);
    ``method``: "pnp" or "homography"."""

    xy: np.ndarray
    centre_px: np.ndarray
    radius_px: np.ndarray
    rms_px: np.ndarray
    edges: np.ndarray
    ids: np.ndarray
    confidence: np.ndarray
    posterior: np.ndarray
    method: str

    def __len__(self) -> int:
        return len(self.xy)

    def certain(self, min_confidence: float = MIN_CONFIDENCE) -> np.ndarray:
        """Which detections have an identity at least ``min_confidence`` sure."""
        return (self.ids >= 0) & (self.confidence >= min_confidence)


class Detector:
    """Detects balls in frames of one calibrated camera; ``background`` is an empty-table
    frame from that camera (8-bit BGR)."""

    def __init__(self, calibration: Calibration, table: Table, background: np.ndarray) -> None:
        self.calibration, self.table = calibration, table
        self.size = calibration.image_size
        check_frame(background, self.size, "background")
        self.lift: Lift = lift_from(calibration, table)
        region = table_region(self.lift, table, self.size)
        vs, us = np.nonzero(region)
        self.box = (int(us.min()), int(vs.min()), int(us.max()) + 1, int(vs.max()) + 1)
        u0, v0, u1, v1 = self.box
        self.region = region[v0:v1, u0:u1] > 0
        self.background = background
        self.background_lab = lab(background[v0:v1, u0:u1])
        self.dark = (self.background_lab[..., 0] < DARK_L).astype(np.float32)
        light = colours.srgb_to_linear(background.astype(np.float64) / 255.0)[..., ::-1]
        self.light = cv2.GaussianBlur(light.astype(np.float32), (0, 0), 4.0)
        centre_px = self.lift.to_image(np.array([[table.length / 2, table.width / 2]]), 0.0)[0]
        cu, cv = np.rint(centre_px).astype(int)
        self.reference = np.median(light[cv - 10:cv + 11, cu - 10:cu + 11].reshape(-1, 3), axis=0)
        self.palettes = {w: Palette.standard(self.reference, w) for w in ("deep", "rim")}
        probe = np.array([[0, 0], [table.length, 0], [table.length, table.width], [0, table.width],
                          [table.length / 2, table.width / 2]], dtype=np.float64)
        self.r_min = float(self.lift.radius_px(probe).min())
        self.radius_map = _radius_map(self.lift, self.box)
        self.pad = int(np.ceil(self.lift.radius_px(probe).max())) + 2
        self.small = ((u1 - u0) // COARSE, (v1 - v0) // COARSE)
        sw, sh = self.small
        self.background_small = lab(cv2.resize(background[v0:v0 + COARSE * sh, u0:u0 + COARSE * sw], self.small,
                                               interpolation=cv2.INTER_AREA))
        self.region_small = cv2.resize(self.region[:COARSE * sh, :COARSE * sw].astype(np.uint8), self.small,
                                       interpolation=cv2.INTER_AREA) > 0
        self.rays = self.lift.camera.pixel_rays().astype(np.float32) if isinstance(self.lift, PnPLift) else None

    def windows(self, frame: np.ndarray) -> list[tuple[slice, slice]]:
        """The parts of the box (rows, columns) where a ball may be: the frame shrunk
        ``COARSE`` times against the empty table shrunk alike, the pixels more than
        ``COARSE_LEVEL`` × ``FOREGROUND`` from it grown by a ball's radius and a margin
        (the rays of the edge search reach 0.45 radii beyond the rim), one window around each
        group of them."""
        u0, v0, _, _ = self.box
        sw, sh = self.small
        shrunk = cv2.resize(frame[v0:v0 + COARSE * sh, u0:u0 + COARSE * sw], (sw, sh), interpolation=cv2.INTER_AREA)
        near = ((difference(lab(shrunk), self.background_small) > COARSE_LEVEL * FOREGROUND)
                & self.region_small).astype(np.uint8)
        k = 2 * int(np.ceil(self.pad / COARSE)) + 1
        n, _, stats, _ = cv2.connectedComponentsWithStats(cv2.dilate(near, np.ones((k, k), np.uint8)), connectivity=8)
        h, w = self.region.shape
        return [(slice(y * COARSE, min((y + hh) * COARSE, h)), slice(x * COARSE, min((x + ww) * COARSE, w)))
                for x, y, ww, hh, _ in stats[1:n]]

    def score(self, frame: np.ndarray, windows: list[tuple[slice, slice]] | None = None) -> np.ndarray:
        """(h, w) ΔE of the frame from the empty table inside the table region's box:
        within ``windows`` (default ``windows(frame)``), 0 elsewhere."""
        u0, v0, u1, v1 = self.box
        inner = frame[v0:v1, u0:u1]
        s = np.zeros(self.region.shape, np.float32)
        for w in self.windows(frame) if windows is None else windows:
            s[w] = difference(lab(inner[w]), self.background_lab[w]) * self.region[w]
        return s

    def detect(self, frame: np.ndarray) -> Detections:
        check_frame(frame, self.size, "frame")
        u0, v0, _, _ = self.box
        offset = np.array([u0, v0], dtype=np.float64)
        windows = self.windows(frame)
        score = self.score(frame, windows)
        mask = (score > FOREGROUND).astype(np.uint8) * 255
        mask = fill_holes(cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)))
        foreground = mask.copy()
        gradients = [score_gradient(score[w]) for w in windows]
        fits: list[tuple] = []
        tried = [np.zeros((0, 2))]
        for r in range(ROUNDS):  # each round looks again where the balls found so far leave foreground
            cands = self._candidates(mask, windows, gradients, MIN_LEFT * np.pi * self.r_min**2 if r else 0) + offset
            cands = np.array([c for c in cands if all(np.hypot(*(c - f[1])) > f[2] for f in fits)]).reshape(-1, 2)
            tried.append(cands)
            new = _dedupe(fits, self._fit(score, offset, cands))
            if not new:
                break
            fits += new
            for f in new:
                _paint_out(mask, f, offset)
        fits += self._complete(score, offset, foreground, mask, fits, windows, np.vstack(tried))
        if not fits:
            return _empty(self.lift.method)
        xy = np.array([f[0] for f in fits])
        centre = np.array([f[1] for f in fits])
        radius = np.array([f[2] for f in fits])
        ll = logliks(frame, self.background, np.array([self._light_at(c) for c in centre]),
                     [self._view(p, c, r) for p, c, r in zip(xy, centre, radius, strict=True)], self.palettes)
        post = posteriors(ll)
        ids, conf = assign(post)
        return Detections(xy, centre, radius, np.array([f[3] for f in fits]), np.array([f[4] for f in fits]),
                          ids, conf, post, self.lift.method)

    def _candidates(self, mask: np.ndarray, windows: list[tuple[slice, slice]], gradients: list,
                    min_left: float) -> np.ndarray:
        """(K, 2) box px: the distance transform's and the rim's candidates in each window
        whose mask has more than ``min_left`` pixels of foreground left."""
        out = [np.zeros((0, 2))]
        for w, gradient in zip(windows, gradients, strict=True):
            m = mask[w]
            if cv2.countNonZero(m) <= min_left:
                continue
            corner = np.array([w[1].start, w[0].start], dtype=np.float64)
            out.append(_merge(candidates(m, self.r_min), rim_candidates(gradient, m, self.radius_map[w], self.r_min),
                              0.8 * self.r_min) + corner)
        return np.vstack(out)

    def _complete(self, score: np.ndarray, offset: np.ndarray, foreground: np.ndarray, residual: np.ndarray,
                  fits: list[tuple], windows: list[tuple[slice, slice]], tried: np.ndarray) -> list[tuple]:
        """The balls in what ``fits`` leave of the foreground (perception.clusters),
        window by window: each blob to the edge fit from its centre, else a ball placed
        touching its neighbours (no edges: ``rms`` NaN, ``edges`` 0)."""
        added: list[tuple] = []
        for w in windows:
            corner = offset + [w[1].start, w[0].start]
            for _ in range(16):
                progress = False
                for centroid, blob in residual_blobs(residual[w], self.r_min) if residual[w].any() else ():
                    new = _dedupe(fits + added, self._fit(score, offset, (centroid + corner)[None]))
                    if not new:  # a ball showing only part of its rim (the 8 over a pocket): the rounds' candidates by it
                        new = _dedupe(fits + added, self._fit(score, offset, _beside(tried, blob, corner, self.r_min),
                                                              move=True))
                    f = new[0] if new else self._place(foreground[w], blob, corner, fits + added, centroid + corner)
                    if f is None:
                        residual[w][blob] = 0
                        continue
                    added.append(f)
                    _paint_out(residual, f, offset)
                    progress = True
                    break  # the blobs change with each ball
                if not progress:
                    break
        return added

    def _place(self, foreground: np.ndarray, blob: np.ndarray, offset: np.ndarray, fits: list[tuple],
               centroid_px: np.ndarray) -> tuple | None:
        found = np.array([f[0] for f in fits]).reshape(-1, 2)
        near = found[np.hypot(*(found - self.lift.to_table(centroid_px[None])[0]).T) < 4 * R]
        places = tangent_places(near, self.lift.to_table(centroid_px[None])[0])
        if len(places) == 0:
            return None
        places = np.array([touching(p, found) for p in places])
        centres = self.lift.to_image(places)
        radii = self.lift.radius_px(places)
        m = best_place(places, found, blob, foreground, centres - offset, radii)
        if m is None:
            return None
        return (places[m], centres[m], float(radii[m]), float("nan"), 0)

    def _view(self, xy: np.ndarray, centre_px: np.ndarray, radius_px: float):
        """The ball's pixels and the sphere's normals they see (identify.sphere_view with a
        camera, identify.disc_view without)."""
        if isinstance(self.lift, PnPLift):
            cam = self.lift.camera
            return sphere_view(self.rays, cam.centre, cam.focal_px, np.array([xy[0], xy[1], R]), centre_px, radius_px)
        return disc_view(centre_px, radius_px, self.size)

    def _light_at(self, centre_px: np.ndarray) -> np.ndarray:
        u, v = np.clip(np.rint(centre_px).astype(int), 0, np.array(self.size) - 1)
        return self.light[v, u] / np.maximum(self.reference, 1e-6)

    def _fit(self, score: np.ndarray, offset: np.ndarray, cands: np.ndarray, move: bool = False) -> list[tuple]:
        """(xy, centre px, radius px, rms px, edges) of each candidate that fits a ball;
        with ``move``, a candidate whose first edges are too few or too one-sided to judge
        is fitted to them anyway, and judged from where that fit moves it."""
        if len(cands) == 0:
            return []
        lift = self.lift
        xy = lift.to_table(cands)
        radius = lift.radius_px(xy)
        centre = cands.copy()
        out: list[tuple | None] = [None] * len(cands)
        for first in (True, False):  # edges from the candidate, then again from the first fit
            rims = radius
            if isinstance(lift, PnPLift):  # the silhouette as the camera sees it, ray by ray
                centre, rims = silhouette_radii(lift.camera, xy)
            edges = find_edges(score, centre - offset, rims, FOREGROUND)
            valid = edges.valid
            enough = (valid.sum(axis=1) >= MIN_EDGES) & (angular_gaps(valid | self._blind(centre - offset, rims)) <= MAX_GAP)
            if first and move:  # a candidate off its ball's centre sees only some of its rim
                enough = valid.sum(axis=1) >= MIN_MOVE_EDGES
            if isinstance(lift, PnPLift):
                fits = fit_balls_on_camera(lift.camera, edges.points + offset, valid & enough[:, None], xy)
            else:
                fits = [fit_in_image(edges.points[i][valid[i]] + offset, centre[i], radius[i]) if enough[i] else None
                        for i in range(len(cands))]
            for i, fit in enumerate(fits):
                if fit is None or not enough[i]:
                    out[i] = None
                    continue
                if isinstance(fit, BallFit):
                    out[i] = (fit.xy, fit.centre_px, fit.radius_px, fit.rms_px, fit.edges)
                else:
                    c, r, rms, n = fit
                    out[i] = (lift.to_table(c[None])[0], c, r, rms, n)
                xy[i], centre[i], radius[i] = out[i][0], out[i][1], out[i][2]
        return [f for f in out if f is not None and f[3] <= MAX_RMS_PX and f[4] >= MIN_EDGES]


    def _blind(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(K, N_RAYS) which rays of balls at box px ``centres`` (K, 2) with expected
        silhouette ``radii`` (K, N_RAYS; or (K,): a circle) px meet the rim where the empty table is dark (a
        pocket): a black ball shows no edge there, so the surround test counts them as
        covered (an edge found there still counts as an edge)."""
        radii = np.broadcast_to(np.asarray(radii, dtype=np.float64).reshape(len(centres), -1), (len(centres), N_RAYS))
        theta = np.arange(N_RAYS) * (2 * np.pi / N_RAYS)
        out = np.zeros(radii.shape, bool)
        for extra in (0.0, BLIND_BEYOND_PX):
            r = radii + extra
            mx = (centres[:, 0:1] + r * np.cos(theta)).astype(np.float32)
            my = (centres[:, 1:2] + r * np.sin(theta)).astype(np.float32)
            out |= cv2.remap(self.dark, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0) >= 0.5
        return out


def _beside(points: np.ndarray, blob: np.ndarray, corner: np.ndarray, reach: float) -> np.ndarray:
    """Those of ``points`` (K, 2; box px + offset) within ``reach`` px of a pixel of
    ``blob`` (a bool mask whose pixel (0, 0) is at ``corner``)."""
    vs, us = np.nonzero(blob)
    if len(points) == 0 or len(vs) == 0:
        return points[:0]
    rel = points - corner
    d2 = (rel[:, 0, None] - us[None]) ** 2 + (rel[:, 1, None] - vs[None]) ** 2
    return points[d2.min(axis=1) <= reach * reach]


def _radius_map(lift: Lift, box: tuple[int, int, int, int]) -> np.ndarray:
    """(h, w) float32 apparent ball radius (px) at each pixel of the box, from a coarse grid."""
    u0, v0, u1, v1 = box
    us, vs = np.linspace(u0, u1 - 1, 24), np.linspace(v0, v1 - 1, 16)
    uu, vv = np.meshgrid(us, vs)
    r = lift.radius_px(lift.to_table(np.column_stack([uu.ravel(), vv.ravel()]))).reshape(uu.shape)
    return cv2.resize(r.astype(np.float32), (u1 - u0, v1 - v0), interpolation=cv2.INTER_LINEAR)


def _merge(first: np.ndarray, second: np.ndarray, min_apart: float) -> np.ndarray:
    """``first`` and those of ``second`` at least ``min_apart`` from all of ``first``."""
    if len(first) == 0 or len(second) == 0:
        return np.vstack([first.reshape(-1, 2), second.reshape(-1, 2)])
    d = np.hypot(second[:, None, 0] - first[None, :, 0], second[:, None, 1] - first[None, :, 1])
    return np.vstack([first, second[d.min(axis=1) >= min_apart]])


def _paint_out(mask: np.ndarray, fit: tuple, offset: np.ndarray) -> None:
    cv2.circle(mask, tuple(np.rint(fit[1] - offset).astype(int)), int(np.ceil(fit[2] + 1.5)), 0, -1)


def _dedupe(found: list[tuple], fits: list[tuple]) -> list[tuple]:
    """The new ``fits`` that are other balls than ``found`` and each other: of fits whose
    centres lie within 1.2 radii, the one with most edges."""
    kept: list[tuple] = []
    for f in sorted(fits, key=lambda f: (-f[4], f[3])):
        if all(np.hypot(*(f[1] - g[1])) >= 1.2 * min(f[2], g[2]) for g in found + kept):
            kept.append(f)
    return kept


def _empty(method: str) -> Detections:
    z2, z1 = np.zeros((0, 2)), np.zeros(0)
    return Detections(z2, z2, z1, z1, np.zeros(0, int), np.zeros(0, int), z1, np.zeros((0, 16)), method)


def check_frame(frame: np.ndarray, size: tuple[int, int], name: str) -> None:
    """A ValueError naming ``name`` unless it is an 8-bit BGR image of ``size``."""
    if not isinstance(frame, np.ndarray) or frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"{name}: expected an 8-bit colour image")
    if (frame.shape[1], frame.shape[0]) != tuple(size):
        raise ValueError(f"{name}: {frame.shape[1]} × {frame.shape[0]} px, but the calibration is for "
                         f"{size[0]} × {size[1]}")

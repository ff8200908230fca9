"""The detector's per-frame shortcuts keep its answers: the search windows hold every
ball, the batched fit is each ball's own fit, and the batched likelihoods each ball's."""

from __future__ import annotations

import numpy as np
import pytest

from perception.circles import (
    N_RAYS,
    OUTER,
    angular_gaps,
    fit_balls_on_camera,
    fit_on_camera,
    silhouette_radii,
)
from perception.detect import Detector
from perception.identify import loglik, logliks, sphere_view
from perception.scene import R
from perception.segment import difference, lab


def test_every_ball_and_the_reach_of_its_rays_lies_inside_one_window(busy_shot):
    d = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background)
    windows = d.windows(busy_shot.frame)
    u0, v0, _, _ = d.box
    truth = busy_shot.scene.balls
    centres = d.lift.to_image(truth.positions[truth.on_table]) - [u0, v0]
    radii = d.lift.radius_px(truth.positions[truth.on_table])
    for (u, v), r in zip(centres, radii, strict=True):
        reach = OUTER * r
        inside = [w for w in windows if w[1].start <= max(u - reach, 0) and u + reach <= w[1].stop
                  and w[0].start <= max(v - reach, 0) and v + reach <= w[0].stop]
        assert inside, f"no window holds the ball at ({u:.0f}, {v:.0f}) px"
    covered = np.zeros(d.region.shape, bool)
    for w in windows:
        covered[w] = True
    assert covered.mean() < 0.5  # the point: most of the table is never looked at closely


def test_the_score_inside_the_windows_is_the_whole_frame_s_and_zero_outside(busy_shot):
    d = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background)
    u0, v0, u1, v1 = d.box
    full = difference(lab(busy_shot.frame[v0:v1, u0:u1]), d.background_lab) * d.region
    windows = d.windows(busy_shot.frame)
    score = d.score(busy_shot.frame, windows)
    inside = np.zeros(score.shape, bool)
    for w in windows:
        inside[w] = True
    assert np.array_equal(score[inside], full[inside])
    assert not score[~inside].any()
    assert (full[~inside] <= 12.0).mean() > 0.999  # what is left out is the empty table


def test_the_empty_table_has_no_window_and_no_ball(busy_shot):
    d = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background)
    assert d.windows(busy_shot.background) == []
    assert len(d.detect(busy_shot.background)) == 0


def _edges(camera, xy: np.ndarray, rng: np.random.Generator, outliers: int = 0) -> np.ndarray:
    """(N_RAYS, 2) px on the silhouette of the ball at ``xy``, 0.05 px of noise, the first
    ``outliers`` of them 4 px outwards (a touching ball's edge)."""
    centre, rims = silhouette_radii(camera, xy[None])
    theta = np.arange(N_RAYS) * (2 * np.pi / N_RAYS)
    r = rims[0] + rng.normal(0, 0.05, N_RAYS)
    r[:outliers] += 4.0
    return centre[0] + r[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])


def test_the_batched_fit_is_each_ball_s_own_fit_and_finds_the_centre(busy_shot):
    camera = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background).lift.camera
    rng = np.random.default_rng(3)
    xy = np.array([[0.3, 0.2], [1.1, 0.56], [2.0, 1.0], [1.5, 0.3]])
    points = np.stack([_edges(camera, p, rng, outliers=o) for p, o in zip(xy, (0, 5, 0, 9), strict=True)])
    valid = np.ones(points.shape[:2], bool)
    valid[2, 10:30] = False  # a ball half hidden
    valid[3, :] = False
    valid[3, :5] = True  # too few edges to fit
    start = xy + [[0.004, -0.003], [-0.005, 0.002], [0.003, 0.003], [0.0, 0.0]]
    batch = fit_balls_on_camera(camera, points, valid, start)
    assert batch[3] is None
    for i in range(3):
        alone = fit_on_camera(camera, points[i][valid[i]], start[i])
        assert batch[i].xy == pytest.approx(alone.xy, abs=1e-9)
        assert (batch[i].rms_px, batch[i].edges) == pytest.approx((alone.rms_px, alone.edges), abs=1e-9)
        assert np.hypot(*(batch[i].xy - xy[i])) < 1e-4  # 0.1 mm from 0.05 px of noise
    assert batch[1].edges == N_RAYS - 5  # the outliers dropped
    assert batch[0].edges == N_RAYS and batch[0].rms_px < 0.1


def test_likelihoods_of_many_balls_are_each_ball_s_own(busy_shot):
    d = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background)
    det = d.detect(busy_shot.frame)
    cam = d.lift.camera
    views = [sphere_view(d.rays, cam.centre, cam.focal_px, np.array([x, y, R]), c, r)
             for (x, y), c, r in zip(det.xy, det.centre_px, det.radius_px, strict=True)]
    lights = np.random.default_rng(0).uniform(0.8, 1.1, (len(det), 3))
    many = logliks(busy_shot.frame, d.background, lights, views, d.palettes)
    for k in range(len(det)):
        alone = loglik(busy_shot.frame, d.background, lights[k], views[k], d.palettes)
        assert np.allclose(many[k], alone, rtol=1e-9, atol=1e-9)
    assert np.isfinite(many).all(axis=1).sum() == len(det)


def test_the_largest_gap_between_edges_goes_round_the_circle():
    rng = np.random.default_rng(5)
    rows = rng.random((200, N_RAYS)) < rng.uniform(0.02, 0.9, (200, 1))
    rows[0] = False
    rows[1] = False
    rows[1, 7] = True
    for row, gap in zip(rows, angular_gaps(rows), strict=True):
        on = np.flatnonzero(row)
        expected = 2 * np.pi if len(on) == 0 else np.diff(np.append(on, on[0] + N_RAYS)).max() * 2 * np.pi / N_RAYS
        assert gap == pytest.approx(expected)
    assert angular_gaps(rows[:2]).tolist() == [2 * np.pi, 2 * np.pi]


def test_the_silhouette_radii_trace_rays_tangent_to_each_ball(busy_shot):
    """Each point ``silhouette_radii`` gives lies on a viewing ray that grazes its ball:
    the ray's angle to the ball's centre is the tangent cone's half-angle asin(R / d)."""
    camera = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background).lift.camera
    xy = np.array([[0.05, 0.05], [1.12, 0.56], [2.19, 1.07], [0.4, 1.0], [1.9, 0.2]])
    centres, radii = silhouette_radii(camera, xy)
    theta = np.arange(N_RAYS) * (2 * np.pi / N_RAYS)
    for c, r, p in zip(centres, radii, xy, strict=True):
        rays = camera.rays(c + r[:, None] * np.column_stack([np.cos(theta), np.sin(theta)]))
        to_ball = np.array([p[0], p[1], R]) - camera.centre
        d = np.linalg.norm(to_ball)
        angle = np.arccos(rays @ (to_ball / d))
        assert np.abs(angle - np.arcsin(R / d)).max() * camera.focal_px < 0.02  # px

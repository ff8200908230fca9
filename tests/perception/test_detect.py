"""The detector held to rendered truth: positions, identities, frozen balls, balls in the
jaws, a cue and an arm over the table, an ambiguous stripe, the homography's error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_scene, nearest, shoot

from perception.detect import Detector
from perception.scene import R, Scene, arm, cue_stick, overhead_camera, random_rotations
from perception.state import state_dict
from physics import TableState


def detect(shot):
    return Detector(shot.calibration, shot.scene.table, shot.background).detect(shot.frame)


def test_every_ball_is_found_to_a_millimetre_or_so_and_named(busy_shot):
    det = detect(busy_shot)
    truth = busy_shot.scene.balls
    assert len(det) == len(truth.on_table)
    matched = [nearest(truth, xy) for xy in det.xy]
    errors = np.array([e for _, e in matched])
    assert len({b for b, _ in matched}) == len(det)
    assert np.median(errors) < 0.001 and errors.max() < 0.005  # the worst: a frozen ball, its contact side blind
    certain = det.certain()
    assert certain.sum() >= 14  # any other is reported ambiguous, never guessed (bench/RESULTS.md: the rate)
    assert all(det.ids[k] == matched[k][0] for k in np.flatnonzero(certain))


def test_frozen_balls_are_two_balls(table):
    xy0 = np.array([1.2, 0.5])
    a = math.radians(35)
    balls = TableState.from_positions({3: tuple(xy0), 12: tuple(xy0 + (2 * R + 1e-6) * np.array([math.cos(a), math.sin(a)])),
                                       0: (0.5, 0.5)})
    shot = shoot(make_scene(balls, 3), 3)
    det = detect(shot)
    assert len(det) == 3
    for xy in det.xy:
        assert nearest(balls, xy)[1] < 0.002
    out = state_dict(det, table)
    assert set(out["balls"]) | {"0", "3", "12"} == {"0", "3", "12"}


def test_balls_in_the_jaws_are_kept(table):
    """Six balls as deep in the jaws as the rules allow, the 8 among them black over the
    black pocket: only a crescent of its rim shows against the cloth, the rays towards the
    pocket are blind, and it is fitted from the rounds' candidate beside its crescent."""
    from perception.scene import random_layout
    balls = random_layout(np.random.default_rng(5), table, 7, in_jaws=6)
    shot = shoot(make_scene(balls, 5), 5)
    det = detect(shot)
    assert len(det) == 7
    assert max(nearest(balls, xy)[1] for xy in det.xy) < 0.003


def test_a_cue_and_an_arm_over_the_table_are_not_balls(table):
    balls = TableState.from_positions({0: (0.6, 0.55), 1: (1.5, 0.3), 9: (1.7, 0.8), 8: (1.9, 0.5)})
    occluders = (cue_stick(table, (0.6, 0.55), 0.0), arm(table, (1.2, 0.75), math.pi / 2 + 0.3))
    shot = shoot(make_scene(balls, 6, occluders=occluders), 6)
    det = detect(shot)
    assert len(det) >= 3  # a ball may hide under the arm
    assert all(nearest(balls, xy)[1] < 0.003 for xy in det.xy)


def _stripe_with_its_axis_to_the_camera(size: tuple[int, int]):
    """Ball 9 below the camera with its band's axis pointing at it: the band shows only as
    a ring at the rim, R · (1 − sin 63°) ≈ 11 % of the radius wide; the cue ball and the 3 beside."""
    balls = TableState.from_positions({0: (0.5, 0.4), 9: (1.1176, 0.5588), 3: (1.6, 0.7)})
    rot = random_rotations(np.random.default_rng(1))
    rot[9] = np.eye(3)  # body z (the band's axis) straight up, at the camera above the centre
    scene = make_scene(balls, 7, orientations=rot)
    scene = Scene(scene.table, balls, overhead_camera(scene.table, size=size), rot, scene.lights)
    shot = shoot(scene, 7)
    det = detect(shot)
    assert len(det) == 3
    return balls, det, {nearest(balls, xy)[0]: k for k, xy in enumerate(det.xy)}


def test_a_stripe_whose_band_shows_only_at_the_rim_is_named(table):
    """At 1280 × 720 the ring is 1.4 px wide and yellow: read through the rim's unmixing."""
    _, det, at = _stripe_with_its_axis_to_the_camera((1280, 720))
    assert det.certain()[at[9]] and det.ids[at[9]] == 9
    assert det.certain()[at[0]] and det.ids[at[0]] == 0


def test_a_stripe_showing_no_band_and_the_cue_ball_are_both_reported_ambiguous(table):
    """At 640 × 360 the ring is under a pixel: two white balls, either may be the cue ball.
    Neither is named; both are listed with the cue ball among their candidates."""
    balls, det, at = _stripe_with_its_axis_to_the_camera((640, 360))
    out = state_dict(det, table)
    assert not det.certain()[at[0]] and not det.certain()[at[9]]
    assert "0" not in out["balls"] and "9" not in out["balls"]
    assert out["balls"]["3"] == pytest.approx(list(balls.positions[3]), abs=0.004)
    for b in (0, 9):
        listed = [a for a in out["ambiguous"] if np.hypot(*(np.array(a["xy"]) - balls.positions[b])) < 0.004]
        assert len(listed) == 1 and "0" in listed[0]["candidates"]


def test_the_homography_lift_misses_by_centimetres_at_the_corners_and_pnp_does_not(table):
    corners = {1: (0.1, 0.1), 2: (table.length - 0.1, table.width - 0.1), 3: (0.1, table.width - 0.1),
               4: (table.length - 0.1, 0.1), 0: (table.length / 2, table.width / 2 + 0.1)}
    balls = TableState.from_positions(corners)
    scene = make_scene(balls, 8)
    errors = {}
    for with_camera in (True, False):
        det = detect(shoot(scene, 8, with_camera))
        errors[with_camera] = {nearest(balls, xy)[0]: nearest(balls, xy)[1] for xy in det.xy}
    assert {1, 2, 3, 4} <= set(errors[True])
    assert all(errors[True][b] < 0.005 for b in (1, 2, 3, 4))
    # the image-only fit loses some corner balls (a known shortfall, bench/RESULTS.md); those it finds are off by ~2 cm
    found = {1, 2, 3, 4} & set(errors[False])
    assert len(found) >= 2
    assert all(0.012 < errors[False][b] < 0.03 for b in found)


def test_a_frame_of_the_wrong_size_is_refused(busy_shot):
    d = Detector(busy_shot.calibration, busy_shot.scene.table, busy_shot.background)
    with pytest.raises(ValueError, match="frame: 640 × 360 px, but the calibration is for 1280 × 720"):
        d.detect(np.zeros((360, 640, 3), np.uint8))


def test_a_racked_triangle_is_fifteen_balls_and_its_middle_ball_is_placed(table):
    """The rack: every ball frozen to its neighbours, the one in the middle of the third row
    with no rim against the cloth at all — placed where it touches the balls around it."""
    from physics import rack

    balls = rack(table, 4)
    shot = shoot(make_scene(balls, 4), 4)
    det = detect(shot)
    assert len(det) == 16
    matched = [nearest(balls, xy) for xy in det.xy]
    assert len({b for b, _ in matched}) == 16
    assert max(e for _, e in matched) < 0.003
    placed = np.isnan(det.rms_px)
    assert 1 <= placed.sum() <= 3  # the middle ball, and at most a ball or two whose rim shows too little
    assert all(det.ids[k] == matched[k][0] for k in np.flatnonzero(det.certain()))

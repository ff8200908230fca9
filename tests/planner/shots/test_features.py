"""The features of a stroke (planner.shots.features): each one against its definition on
hand-built tables, and the planner's candidate rows against the one-stroke helper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import CUE, DEFAULT_PARAMS, Table, TableState
from planner.shots.candidates import candidate_shots
from planner.shots.features import (
    FEATURES,
    StrokeFeatures,
    approach_angle,
    cushion_gap,
    distance_behind,
    played_shot_features,
    shot_features,
    stroke_features,
)

TABLE = Table.preset("8ft")
L, W = TABLE.length, TABLE.width
R = DEFAULT_PARAMS.radius


def test_the_room_behind_the_cue_ball_is_measured_back_along_the_stroke():
    cue = np.array([[0.5, 0.3], [0.5, 0.3], [0.5, 0.3], [0.5, 0.3], [L / 2, W / 2]])
    angle = np.array([0.0, math.pi, math.pi / 2, -math.pi / 2, math.atan2(W, L)])
    expected = [0.5, L - 0.5, 0.3, W - 0.3, math.hypot(L, W) / 2]  # the last: back to the corner
    np.testing.assert_allclose(distance_behind(TABLE, cue, angle), expected, rtol=1e-12)


def test_the_nearest_cushion_is_the_smallest_gap():
    xy = np.array([[0.1, 0.5], [1.0, W - 0.05], [L - 0.2, 0.3], [L / 2, W / 2]])
    np.testing.assert_allclose(cushion_gap(TABLE, xy), [0.1, 0.05, 0.2, W / 2], rtol=1e-12)


def test_the_approach_is_zero_along_a_pockets_axis_and_grows_off_it():
    mouth_side = TABLE.geometry(R).mouths[1, :2]  # bottom side pocket: its axis is −y
    straight = approach_angle(TABLE, [[mouth_side[0], 0.5]], [1])[0]
    slanted = approach_angle(TABLE, [[mouth_side[0] + 0.4, mouth_side[1] + 0.4]], [1])[0]
    assert straight == pytest.approx(0.0, abs=1e-9)
    assert slanted == pytest.approx(math.pi / 4, abs=1e-9)
    corner = approach_angle(TABLE, [[0.5, 0.5]], [0])[0]  # on the corner's diagonal
    assert corner == pytest.approx(0.0, abs=1e-6)


def test_a_stroke_row_has_every_feature_and_speed_is_impulse_over_mass():
    f = stroke_features(TABLE, [[0.5, 0.3]], [0.0], [0.68], [[1.0, 0.3]], [4], [0.5], [0.9], [0.2])
    row = f.row(0)
    assert set(row) == set(FEATURES)
    assert row["speed"] == pytest.approx(0.68 / DEFAULT_PARAMS.mass)
    assert row["side_pocket"] == 1.0 and row["object_rail"] == pytest.approx(0.3) and row["cue_rail"] == 0.3
    again = StrokeFeatures.from_rows(f.cue_xy, [row])
    assert again.row(0) == row


def test_candidate_rows_and_the_played_stroke_agree():
    state = TableState.from_positions({CUE: (0.6, 0.4), 1: (1.3, 0.7), 9: (1.8, 0.2)})
    cands = candidate_shots(TABLE, state, [1])
    rows = np.flatnonzero(cands.via < 0)
    aim = cands.aim_angle[rows]
    many = shot_features(TABLE, cands, rows, aim, 0.5)
    for k, r in enumerate(rows):
        one = played_shot_features(TABLE, state, 1, int(cands.pocket[r]), float(aim[k]), 0.5)
        assert one is not None and one.row(0) == many.row(k)
    assert played_shot_features(TABLE, state, 5, 0, 0.0, 0.5) is None  # ball 5 is not on the table

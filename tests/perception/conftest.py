"""Rendered frames with their ground truth, shared by the perception tests (a frame takes
about a second to render)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from perception.calibration import Calibration, table_corners
from perception.render import render, render_background
from perception.scene import (
    Scene,
    overhead_camera,
    overhead_lights,
    random_layout,
    random_rotations,
)
from physics import Table, TableState


@dataclass(frozen=True, eq=False)
class Shot:
    """A rendered frame, its empty-table frame, the exact calibration and the scene."""

    scene: Scene
    frame: np.ndarray
    background: np.ndarray
    calibration: Calibration


def shoot(scene: Scene, seed: int, with_camera: bool = True) -> Shot:
    rng = np.random.default_rng(seed)
    cam = scene.camera
    cal = Calibration(cam.project(table_corners(scene.table)), cam.size,
                      cam.K if with_camera else None, cam.dist if with_camera else None)
    return Shot(scene, render(scene, rng), render_background(scene, rng, 8), cal)


def make_scene(balls: TableState, seed: int, dist: np.ndarray | None = None, occluders=(), orientations=None,
               height: float = 1.6) -> Scene:
    table = Table.preset("8ft")
    rng = np.random.default_rng(seed)
    cam = overhead_camera(table, height=height, dist=dist)
    rot = random_rotations(rng) if orientations is None else orientations
    return Scene(table, balls, cam, rot, overhead_lights(table), tuple(occluders))


@pytest.fixture(scope="session")
def table() -> Table:
    return Table.preset("8ft")


@pytest.fixture(scope="session")
def busy_shot(table: Table) -> Shot:
    """All 16 balls, four frozen to another, two in the jaws, a distorting lens."""
    balls = random_layout(np.random.default_rng(11), table, 16, clusters=4, in_jaws=2)
    return shoot(make_scene(balls, 11, dist=np.array([-0.12, 0.03, 0.0, 0.0, 0.0])), 11)


def still_video(table: Table, path, states: tuple[TableState, ...], fps: float, frames_each: int, seed: int = 21):
    """An MJPG video at ``path`` (a directory) of each of ``states`` still for
    ``frames_each`` frames, with its exact calibration: (video, calibration file)."""
    import cv2

    from perception.render import expose, render_linear

    scene = make_scene(states[0], seed)
    rng = np.random.default_rng(seed)
    cv2.imwrite(str(path / "empty.png"), render_background(scene, rng, 8))
    cam = scene.camera
    Calibration(cam.project(table_corners(table)), cam.size, cam.K, cam.dist, "empty.png").save(path / "cal.json")
    video = path / "table.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), fps, cam.size)
    assert writer.isOpened()
    for balls in states:
        linear = render_linear(scene.with_balls(balls))
        for _ in range(frames_each):
            writer.write(expose(linear, scene, rng))
    writer.release()
    return video, path / "cal.json"


def nearest(truth: TableState, xy: np.ndarray) -> tuple[int, float]:
    """The true ball nearest ``xy`` and its distance (m)."""
    d = np.hypot(truth.positions[:, 0] - xy[0], truth.positions[:, 1] - xy[1])
    b = int(np.nanargmin(d))
    return b, float(d[b])

"""A ceiling camera for a simulated table (``robopool sim-robot --through-images``): the
balls are rendered as a camera would see them (perception.render) and read back by the
detector, so a simulated game runs render → detect → plan → execute.

One ``Eye`` is one camera over one table: a random ceiling camera, lens and lamps (from its
seed), the empty table recorded once, the exact calibration.  ``see`` renders the balls,
turned at random, and gives what the detector names with certainty — an ambiguous or
missed ball is absent, as it would be from a real camera's state file.
"""

from __future__ import annotations

import numpy as np

from physics import Table, TableState

from .calibration import Calibration, table_corners
from .detect import MIN_CONFIDENCE, Detector
from .render import render, render_background
from .scene import Scene, overhead_lights, random_camera, random_rotations
from .state import state_dict


class Eye:
    """A simulated ceiling camera over ``table``, its camera, lens and lamps drawn from
    ``seed``; frames of ``size`` px."""

    def __init__(self, table: Table, seed: int = 0, size: tuple[int, int] = (1280, 720)) -> None:
        self.table = table
        self.rng = np.random.default_rng(seed)
        self.camera = random_camera(self.rng, table, size)
        self.lights = overhead_lights(table, self.rng.uniform(0.8, 1.2))
        empty = Scene(table, TableState.from_positions({}), self.camera, random_rotations(self.rng), self.lights)
        background = render_background(empty, self.rng, 8)
        calibration = Calibration(self.camera.project(table_corners(table)), self.camera.size, self.camera.K,
                                  self.camera.dist)
        self.detector = Detector(calibration, table, background)
        self.frames = 0

    def see(self, balls: TableState) -> tuple[TableState, int]:
        """The balls the detector names with certainty in a frame of ``balls``, and how many
        it found but could not name."""
        scene = Scene(self.table, balls, self.camera, random_rotations(self.rng), self.lights)
        out = state_dict(self.detector.detect(render(scene, self.rng)), self.table, MIN_CONFIDENCE)
        self.frames += 1
        return TableState.from_positions({int(b): tuple(xy) for b, xy in out["balls"].items()}), len(out["ambiguous"])

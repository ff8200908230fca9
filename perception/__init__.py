"""robopool perception: ceiling-camera frames → table states (SPEC §12, docs/perception.md).

A pipeline of small steps over arrays (STYLE principle 11), each testable on one frame
with known truth: ``calibration`` (the file, PnP, checkerboards) and ``corners`` (the
playing surface's corners from an empty-table frame) → ``segment`` (difference from the
empty table) → ``circles`` (candidates, sub-pixel fits at the known radius) → ``lift``
(to the table frame: z = R through the camera, or the cloth homography) → ``identify``
(colour and the stripe's white share, confidences) → ``track`` (at rest over a stream);
``detect`` runs a frame through, ``state`` writes the state file, ``draw`` draws the
detections on the frame, ``eye`` is a simulated camera (render, then detect).  ``render``, ``scene``
and ``board`` make test frames with their ground truth.  Imports physics only.
"""

from .calibration import Calibration, calibrate_camera, camera_from
from .camera import Camera
from .corners import propose_corners
from .detect import Detections, Detector
from .draw import draw
from .eye import Eye
from .lift import HomographyLift, PnPLift, lift_from
from .render import render, render_background
from .scene import Scene, Sensor, random_camera, random_layout, random_rotations
from .state import settle, state_dict
from .track import RestDetector, rest_states

__all__ = [
    "Calibration",
    "Camera",
    "Detections",
    "Detector",
    "Eye",
    "HomographyLift",
    "PnPLift",
    "RestDetector",
    "Scene",
    "Sensor",
    "calibrate_camera",
    "camera_from",
    "draw",
    "lift_from",
    "propose_corners",
    "random_camera",
    "random_layout",
    "random_rotations",
    "render",
    "render_background",
    "rest_states",
    "settle",
    "state_dict",
]

"""Segmentation: how far each pixel's colour lies from the empty table's (background
difference in CIE Lab), and the region of the image where balls can be."""

from __future__ import annotations

import cv2
import numpy as np

from physics import Table

from .scene import R

L_WEIGHT = 0.5  # lightness counts half: a shadow changes lightness more than colour


def lab(image: np.ndarray) -> np.ndarray:
    """8-bit BGR → float32 CIE Lab (L 0–100)."""
    return cv2.cvtColor(image.astype(np.float32) * np.float32(1 / 255), cv2.COLOR_BGR2Lab)


def difference(frame_lab: np.ndarray, background_lab: np.ndarray) -> np.ndarray:
    """(H, W) float32 colour distance of the frame from the background (ΔE, lightness
    weighted by ``L_WEIGHT``)."""
    d = cv2.subtract(frame_lab, background_lab)
    d = cv2.multiply(d, d)
    w = np.array([[L_WEIGHT * L_WEIGHT, 1.0, 1.0]], dtype=np.float32)
    return cv2.sqrt(cv2.transform(d, w))


def table_region(lift, table: Table, size: tuple[int, int], margin: float = 2 * R) -> np.ndarray:
    """(H, W) uint8 mask of the playing surface grown by ``margin`` (balls in the jaws
    stand partly beyond the cushion noses), drawn through the lift's projection."""
    L, W, m = table.length, table.width, margin
    n = 40
    edge = np.concatenate([
        np.column_stack([np.linspace(-m, L + m, n), np.full(n, -m)]),
        np.column_stack([np.full(n, L + m), np.linspace(-m, W + m, n)]),
        np.column_stack([np.linspace(L + m, -m, n), np.full(n, W + m)]),
        np.column_stack([np.full(n, -m), np.linspace(W + m, -m, n)]),
    ])
    px = lift.to_image(edge, 0.0)
    mask = np.zeros((size[1], size[0]), np.uint8)
    cv2.fillPoly(mask, [np.rint(px).astype(np.int32)], 255)
    return mask

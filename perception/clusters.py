"""Balls the edge search leaves out: the middle of a frozen cluster shows no rim against
the cloth, and a stripe whose band is the cloth's colour splits into two white caps.

What the balls found so far leave of the foreground is looked at blob by blob
(``residual_blobs``).  A blob is first given to the edge fit from its centre; when that
finds no ball, the ball is placed where it would touch the balls beside it
(``tangent_places``): two found balls at most 4R apart have two places where a third
touches both, one found ball a place towards the blob.  A place is taken only when the
foreground covers its disc and the blob lies within it — an arm or a cue over the table
is a blob no disc holds.
"""

from __future__ import annotations

import cv2
import numpy as np

from .scene import R

MIN_BLOB = 0.3  # of a ball's disc area: smaller scraps are edges of the balls found
CLOSE = 0.9  # of the smallest radius: the residual is closed this much (a band that splits a ball)
GAP = 2e-4  # m between a placed ball and those it touches (frozen balls rest this close, or closer)
MIN_COVER = 0.97  # of a placed disc's pixels (0.85 of its radius) must be foreground
MIN_HELD = 0.6  # of the blob's pixels must lie inside a placed disc (its radius + 1.5 px); the rest: a cluster's filled interstices
MIN_IN_BLOB, MAX_BLOB = 0.9, 6.0  # or: this much of the disc (its radius − 1.5 px) in a blob of at most this many balls' area
MAX_OVERLAP = 2.5e-3  # m: a place (fitted to its neighbours) this much closer than 2R to a found ball is no place;
# frozen balls' fits err by up to ~2 mm on their blind contact side
CONTACT = 1.5e-3  # m: a found ball this near touching a place counts as its neighbour


def residual_blobs(residual: np.ndarray, r_min: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centroid px (2,), pixel mask) of each blob of the 8-bit ``residual`` (closed
    across a band's width) of at least ``MIN_BLOB`` of a ball's area, largest first."""
    k = max(3, int(CLOSE * r_min) | 1)
    closed = cv2.morphologyEx(residual, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    closed &= cv2.dilate(residual, np.ones((3, 3), np.uint8), iterations=k // 2)  # close, do not grow outwards
    n, labels, stats, cents = cv2.connectedComponentsWithStats(closed, connectivity=8)
    out = [(cents[i], labels == i, stats[i, cv2.CC_STAT_AREA]) for i in range(1, n)
           if stats[i, cv2.CC_STAT_AREA] >= MIN_BLOB * np.pi * r_min**2]
    return [(c, m) for c, m, _ in sorted(out, key=lambda t: -t[2])]


def tangent_places(found_xy: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """(M, 2) table places where a ball touches two of ``found_xy`` (K, 2) at once, and
    where it touches one on the side of ``toward`` (2,), m."""
    places = []
    d = 2 * R + GAP
    for i in range(len(found_xy)):
        a = found_xy[i]
        u = toward - a
        n = float(np.hypot(*u))
        if n > 0:
            places.append(a + d * u / n)
        for j in range(i + 1, len(found_xy)):
            b = found_xy[j]
            ab = b - a
            s = float(np.hypot(*ab))
            if not 0 < s < 2 * d:
                continue
            mid, h = a + ab / 2, np.sqrt(d * d - (s / 2) ** 2)
            perp = np.array([-ab[1], ab[0]]) / s
            places += [mid + h * perp, mid - h * perp]
    return np.array(places).reshape(-1, 2)


def disc(shape: tuple[int, int], centre: np.ndarray, radius: float) -> np.ndarray:
    """(H, W) bool of the pixels within ``radius`` of ``centre`` (px)."""
    m = np.zeros(shape, np.uint8)
    cv2.circle(m, tuple(int(v) for v in np.rint(centre * 16)), round(radius * 16), 1, -1, cv2.LINE_8, 4)
    return m > 0


def best_place(places: np.ndarray, found_xy: np.ndarray, blob: np.ndarray, foreground: np.ndarray,
               centres_px: np.ndarray, radii_px: np.ndarray) -> int | None:
    """The index of the place whose disc the foreground covers and that explains the blob
    best, None if none does: ``centres_px`` (M, 2) and ``radii_px`` (M,) are the places'
    images in the frame of the 8-bit ``foreground``, ``blob`` a bool mask there.  A disc
    explains a blob when it holds most of it (one ball and the interstices around it) or
    lies in it (one of a few balls the blob holds, the middle of a rack); of those, the
    place touching most found balls."""
    best, score_best = None, (0, 0.0)
    n_blob = int(blob.sum())
    small = n_blob <= MAX_BLOB * np.pi * float(np.median(radii_px)) ** 2
    for m, p in enumerate(places):
        if len(found_xy) and np.min(np.hypot(*(found_xy - p).T)) < 2 * R - MAX_OVERLAP:
            continue
        inner = disc(foreground.shape, centres_px[m], 0.85 * radii_px[m])
        if inner.sum() == 0 or (foreground[inner] > 0).mean() < MIN_COVER:
            continue
        held = (blob & disc(foreground.shape, centres_px[m], radii_px[m] + 1.5)).sum() / max(n_blob, 1)
        core = disc(foreground.shape, centres_px[m], radii_px[m] - 1.5)
        in_blob = (blob[core]).mean() if core.any() else 0.0
        ok = held >= MIN_HELD or (small and in_blob >= MIN_IN_BLOB)
        contacts = int((np.hypot(*(found_xy - p).T) < 2 * R + CONTACT).sum()) if len(found_xy) else 0
        if ok and (contacts, held + in_blob) > score_best:  # a ball in a cluster touches all it can
            best, score_best = m, (contacts, held + in_blob)
    return best


def touching(place: np.ndarray, found_xy: np.ndarray) -> np.ndarray:
    """``place`` moved (least squares) to touch, ``GAP`` apart, the found balls within
    2R + 2 mm of it: the neighbours' errors averaged rather than those of the two it was
    placed against."""
    near = found_xy[np.hypot(*(found_xy - place).T) < 2 * R + 2e-3] if len(found_xy) else found_xy
    p = np.array(place, dtype=np.float64)
    if len(near) < 2:
        return p
    for _ in range(10):
        d = p - near
        n = np.hypot(d[:, 0], d[:, 1])
        J = d / n[:, None]
        step, *_ = np.linalg.lstsq(J, -(n - (2 * R + GAP)), rcond=None)
        p += step
        if np.hypot(*step) < 1e-7:
            break
    return p if np.hypot(*(p - place)) < 2e-3 else np.array(place, dtype=np.float64)

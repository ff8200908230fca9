"""Which ball is which, from the pixels inside each fitted silhouette (SPEC §12).

Colours are compared in the light the cloth shows at the ball: each pixel's linear RGB is
divided by the empty table's light there relative to the table's centre (the cloth is
the grey card), then classed as white (bright, little chroma), black (dark, little
chroma), coloured, or unknown (a saturated highlight, or between white and black).

**Pattern.**  Each pixel inside the silhouette is given the unit normal n of the sphere
it sees: through the camera when the calibration has one (``sphere_view``: off the
optical axis a ball's image is stretched, and its pattern with it), else the disc as an
orthographic view of the visible hemisphere (``disc_view``).  Every ball's
markings are a function of one body axis a: a stripe is white where |n·a| ≥ 0.45 and
coloured in the band (but for its number circles, whose place on the band is not
searched: a share of white there); a solid (and the 8) is white in its two number circles
(|n·a| ≥ cos 24°, black ink within 9°) and its colour elsewhere; the cue ball is white.
For each pattern the axis is marginalised (its likelihood averaged over
the axes).  The pattern tells a stripe whose band faces the camera (white at
two opposite sides of the disc) from a solid showing its number circle (one white disc),
which the white share alone cannot.

**Colour.**  The coloured pixels' colour (Lab) against the standard set's
(``colours.SOLID_COLOURS``) in an unknown light, mixed with unknown shares of its white and of
the cloth (``Palette``); a Gaussian of ``COLOUR_SIGMA`` ΔE
with a heavy tail.

Posteriors over the 16 ids go to ``assign``: each id at most once (Hungarian assignment
on −log posterior), and each detection's confidence is the share its id has among the
frame's best assignments that give it another id (max-marginals): a ball that is blue or
purple is certain when the other one is seen elsewhere, and only then.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from . import colours
from .scene import R

WHITE_CHROMA, WHITE_L, BLACK_L = 20.0, 32.0, 22.0
GLARE = 250  # a pixel whose every channel reaches this is a highlight
STRIPE_HALF = 0.45  # the band covers |n·a| < 0.45 (perception.render draws the same standard ball)
NUMBER_CIRCLE = np.cos(np.radians(24.0))
NUMBER_INK = np.cos(np.radians(9.0))
RIM_PX = 0.7  # pixels nearer the silhouette than this are mostly cloth
EDGE_SIGMA_PX = 0.7  # the silhouette's blur (sensor and antialiasing)
COLOUR_SIGMA = 4.5  # ΔE spread of a colour under shading and the camera
COLOUR_TAIL = 1e-5  # the chance a colour is measured anywhere (a glint, a partial view)
TEMPER = 3.0  # neighbouring pixels are not independent (blur, JPEG): their log-likelihood counts 1/TEMPER
N_AXES = 400
WHITE, COLOUR, BLACK, UNKNOWN = 0, 1, 2, 3

# P(observed class | the pattern's class): rows predicted white, coloured, black; columns observed
# white, coloured, black (an unknown pixel says nothing).
_P = np.array([
    [0.90, 0.05, 0.05],
    [0.08, 0.87, 0.05],
    [0.05, 0.10, 0.85],
])
BAND_NUMBER = 0.19  # a stripe's two number circles (24°, white with black ink) cover this share of its band
_BAND = (1 - BAND_NUMBER) * _P[1] + BAND_NUMBER * (0.85 * _P[0] + 0.15 * _P[2])
_CONFUSION = np.log(np.vstack([_P, _BAND]))  # the fourth row: a stripe's band, its number circles unplaced


def _lab_of(rgb255: tuple[int, int, int]) -> np.ndarray:
    px = np.array([[rgb255[::-1]]], dtype=np.float32) / 255.0
    return cv2.cvtColor(px, cv2.COLOR_BGR2Lab)[0, 0]


PALETTE = np.array([_lab_of(colours.SOLID_COLOURS[c]) for c in range(1, 8)])  # (7, 3) Lab of 1–7
LAB_WEIGHT = np.array([0.5, 1.0, 1.0])  # lightness counts half: shading moves it most
SHADE = np.linspace(0.3, 1.2, 19)  # the light a ball's colour may be seen in, relative to the cloth's
MIX = np.linspace(0.4, 1.0, 7)  # the colour's share of a pixel, the rest the white beside it (a thin band, blurred)
# the cloth's share left in a pixel after unmixing, and its spread: deep inside the silhouette none;
# within DEEP_PX of the rim as much as a blur other than EDGE_SIGMA_PX leaves
CLOTH_LEFT = {"deep": (np.array([-0.05, 0.0, 0.05]), 0.05),
              "rim": (np.array([-0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), 0.4)}
DEEP_PX, DEEP_MIN = 2.0, 12  # a colour is measured deep inside when this many coloured pixels lie this far in


@dataclass(frozen=True, eq=False)
class Palette:
    """How the colours 1–7 may be seen: ``lab`` (7, M, 3) in each light of ``SHADE``, mix
    with white of ``MIX`` and share of the cloth of ``CLOTH_LEFT[where]``, and ``logprior`` (M,):
    mostly in full light, pure and clean; a band seen at the rim (in the ball's shade,
    blurred into its white and the cloth) less often.  A ball the cloth's colour leaks
    into is then as likely green as its own colour: ambiguous, not wrong."""

    lab: np.ndarray
    logprior: np.ndarray

    @classmethod
    def standard(cls, cloth: np.ndarray, where: str) -> Palette:
        """The standard set (``colours.SOLID_COLOURS``) beside a cloth of linear RGB ``cloth``
        (its light-corrected reflectance), measured ``where`` ("deep" or "rim")."""
        lefts, spread = CLOTH_LEFT[where]
        lin = colours.srgb_to_linear(np.array([colours.SOLID_COLOURS[c] for c in range(1, 8)]) / 255.0)
        white = colours.srgb_to_linear(np.array(colours.WHITE) / 255.0)
        shade, mix, left = (g.ravel() for g in np.meshgrid(SHADE, MIX, lefts, indexing="ij"))
        ball = (mix[None, :, None] * lin[:, None, :] + (1 - mix)[None, :, None] * white) * shade[None, :, None]
        seen = (1 - left)[None, :, None] * ball + left[None, :, None] * np.asarray(cloth, dtype=np.float64)
        srgb = colours.linear_to_srgb(np.clip(seen, 0.0, None)).astype(np.float32)
        lab = cv2.cvtColor(srgb.reshape(1, -1, 3)[..., ::-1], cv2.COLOR_BGR2Lab).reshape(7, len(shade), 3)
        prior = -0.5 * (np.log(shade / 0.85) / 0.2) ** 2 - 0.5 * ((1 - mix) / 0.3) ** 2 - 0.5 * (left / spread) ** 2
        return cls(lab, prior - np.log(np.exp(prior).sum()))


def _axes(n: int = N_AXES) -> np.ndarray:
    """(n, 3) directions spread over the hemisphere z ≥ 0 (a pattern is the same for ±a)."""
    i = np.arange(n) + 0.5
    z = i / n
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    s = np.sqrt(1 - z * z)
    return np.column_stack([s * np.cos(phi), s * np.sin(phi), z])


AXES = _axes()
AXES_F32 = AXES.T.astype(np.float32)  # (3, A)


def disc_view(centre: np.ndarray, radius: float, size: tuple[int, int]):
    """The pixels of a ball seen as the disc (``centre``, ``radius``) px, an orthographic
    view of its visible hemisphere (no camera model): (P,) rows, (P,) columns, (P, 3)
    unit normals (view frame), (P,) how far inside the silhouette (px)."""
    w, h = size
    r = radius - RIM_PX
    u0, u1 = int(max(np.floor(centre[0] - r), 0)), int(min(np.ceil(centre[0] + r) + 1, w))
    v0, v1 = int(max(np.floor(centre[1] - r), 0)), int(min(np.ceil(centre[1] + r) + 1, h))
    vv, uu = np.mgrid[v0:v1, u0:u1]
    x, y = (uu - centre[0]) / radius, (vv - centre[1]) / radius
    inside_px = radius * (1 - np.hypot(x, y))
    keep = inside_px >= RIM_PX
    x, y = x[keep], y[keep]
    normals = np.column_stack([x, y, np.sqrt(np.clip(1 - x * x - y * y, 0.0, None))])
    return vv[keep], uu[keep], normals, inside_px[keep]


def sphere_view(rays: np.ndarray, origin: np.ndarray, focal_px: float, centre: np.ndarray, centre_px: np.ndarray,
                radius_px: float):
    """The pixels of the sphere of radius R at ``centre`` (table frame, m) seen from
    ``origin`` through the camera whose per-pixel viewing directions are ``rays``
    (H, W, 3), ``centre_px`` its image: as ``disc_view``, normals in the table frame.  Off the optical axis (and
    through a lens) a ball's image is no circle; this follows it."""
    h, w = rays.shape[:2]
    reach = 1.45 * radius_px  # the image of a ball 40° off axis is 1/cos 40° ≈ 1.3 times longer radially
    guess = np.rint(centre_px).astype(int)
    u0, u1 = int(max(guess[0] - reach, 0)), int(min(guess[0] + reach + 1, w))
    v0, v1 = int(max(guess[1] - reach, 0)), int(min(guess[1] + reach + 1, h))
    d = rays[v0:v1, u0:u1].reshape(-1, 3)
    oc = centre - origin
    dist = float(np.linalg.norm(oc))
    alpha = np.arccos(np.clip(d @ (oc / dist), -1.0, 1.0))
    inside_px = (np.arcsin(R / dist) - alpha) * focal_px
    keep = inside_px >= RIM_PX
    d = d[keep]
    bq = d @ (origin - centre)
    t = -bq - np.sqrt(np.maximum(bq * bq - (oc @ oc - R * R), 0.0))
    normals = (origin + t[:, None] * d - centre) / R
    vv, uu = np.mgrid[v0:v1, u0:u1]
    return vv.ravel()[keep], uu.ravel()[keep], normals, inside_px[keep]


_LINEAR = colours.srgb_to_linear(np.arange(256, dtype=np.float32) / 255.0)  # 8-bit sRGB → linear light


def ball_pixels(frame: np.ndarray, background: np.ndarray, light: np.ndarray, view):
    """The ball's pixels of ``view`` (``disc_view`` or ``sphere_view``): (P, 3) Lab in the
    cloth's light, (P,) glare flags.  Near the rim a pixel mixes the ball with the cloth
    behind it: the empty-table frame ``background`` gives the cloth, and the ball's share
    (the blurred silhouette's coverage) is unmixed in linear light.  ``light`` (3,): the
    cloth's light (linear RGB) at the ball relative to the table's centre, or (P, 3) one
    per pixel."""
    vv, uu, _, inside_px = view
    raw = frame[vv, uu]
    cloth = background[vv, uu]
    glare = raw.min(axis=1) >= GLARE
    cover = _coverage(inside_px)[:, None]
    lin = (_LINEAR[raw[:, ::-1]] - (1 - cover) * _LINEAR[cloth[:, ::-1]]) / cover
    srgb = colours.linear_to_srgb(lin / np.maximum(light, 1e-3)).astype(np.float32)
    lab = cv2.cvtColor(srgb[None, :, ::-1], cv2.COLOR_BGR2Lab)[0] if len(srgb) else np.zeros((0, 3), np.float32)
    return lab, glare


def _coverage(inside_px: np.ndarray) -> np.ndarray:
    """The ball's share of a pixel ``inside_px`` inside the silhouette (a Gaussian-blurred
    step, σ ``EDGE_SIGMA_PX``)."""
    return 0.5 * (1.0 + _erf(inside_px / (EDGE_SIGMA_PX * np.sqrt(2.0))))


def _erf(x: np.ndarray) -> np.ndarray:
    """Abramowitz and Stegun 7.1.26 (|error| < 1.5e-7)."""
    s = np.sign(x)
    a = np.abs(x)
    t = 1.0 / (1.0 + 0.3275911 * a)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    return s * (1.0 - poly * np.exp(-a * a))


def classes(lab: np.ndarray, glare: np.ndarray) -> np.ndarray:
    """(P,) WHITE, COLOUR, BLACK or UNKNOWN of each pixel."""
    chroma = np.hypot(lab[:, 1], lab[:, 2])
    out = np.full(len(lab), UNKNOWN)
    grey = chroma < WHITE_CHROMA
    out[grey & (lab[:, 0] > WHITE_L)] = WHITE
    out[grey & (lab[:, 0] < BLACK_L)] = BLACK
    out[~grey] = COLOUR
    out[glare] = UNKNOWN
    return out


def pattern_loglik(normals: np.ndarray, cls: np.ndarray) -> dict[str, float]:
    """The best (over axes) tempered log-likelihood of the pixels' classes under each
    pattern: "cue", "solid" (colour with white number circles), "eight" (black with them),
    "stripe" (a coloured band on white)."""
    known = cls != UNKNOWN
    n, c = normals[known], cls[known]
    onehot = np.eye(3)[c]  # (P, 3)
    like = onehot @ _CONFUSION.T  # (P, 4): log P(observed | predicted white, colour, black, band)
    lw, lc, lb, lband = like[:, 0:1], like[:, 1:2], like[:, 2:3], like[:, 3:4]
    if len(n) == 0:
        return {"cue": 0.0, "solid": 0.0, "eight": 0.0, "stripe": 0.0}
    dot = n.astype(np.float32) @ AXES_F32  # (P, A)
    np.abs(dot, out=dot)
    # 0/1 masks (P, A) of the number circles, their ink and the band, per axis
    circle = cv2.threshold(dot, NUMBER_CIRCLE, 1.0, cv2.THRESH_BINARY)[1]
    ink = cv2.threshold(dot, NUMBER_INK, 1.0, cv2.THRESH_BINARY)[1]
    band = cv2.threshold(dot, STRIPE_HALF, 1.0, cv2.THRESH_BINARY_INV)[1]
    lw, lc, lb, lband = (v[:, 0].astype(np.float32) for v in (lw, lc, lb, lband))
    # each pattern's sum over pixels, per axis: its background class plus what its regions change
    in_circle = np.stack([lw - lc, lw - lb]) @ circle  # a number circle: white, on a solid or on the 8
    in_ink = (lb - lw) @ ink  # its ink black
    solid = lc.sum() + in_circle[0] + in_ink
    eight = lb.sum() + in_circle[1] + in_ink
    stripe = lw.sum() + (lband - lw) @ band
    return {"cue": float(lw.sum(dtype=np.float64)) / TEMPER, "solid": _mean_exp(solid / TEMPER),
            "eight": _mean_exp(eight / TEMPER), "stripe": _mean_exp(stripe / TEMPER)}


def _mean_exp(ll: np.ndarray) -> float:
    """log of the mean of exp(``ll``) over the axes: the pattern's likelihood with its axis
    unknown (uniform over the sphere), which charges a pattern that fits only at a few
    axes for fitting so narrowly."""
    top = float(ll.max())
    return top + float(np.log(np.mean(np.exp(ll.astype(np.float64) - top))))


def colour_of_pixels(lab: np.ndarray, cls: np.ndarray, inside_px: np.ndarray) -> tuple[np.ndarray | None, str]:
    """The coloured pixels' colour (Lab; None if fewer than 4) and where it was measured:
    "deep" (the median of the purer half of those ``DEEP_PX`` or more inside the
    silhouette, when there are ``DEEP_MIN``), else "rim" (of the deeper half of them all:
    a band seen only at the rim is measured where the cloth's share matters least)."""
    colour = cls == COLOUR
    if colour.sum() < 4:
        return None, "rim"
    c, depth = lab[colour], inside_px[colour]
    where = "deep" if (depth >= DEEP_PX).sum() >= DEEP_MIN else "rim"
    c = c[depth >= DEEP_PX] if where == "deep" else c[depth >= np.median(depth)]
    chroma = np.hypot(c[:, 1], c[:, 2])
    return np.median(c[chroma >= np.median(chroma)], axis=0), where


def colour_loglik(colour: np.ndarray | None, palette: Palette) -> np.ndarray:
    """(7,) log-likelihood of the colour groups 1–7 (zeros when no colour was seen)."""
    if colour is None:
        return np.zeros(7)
    diff = (colour[None, None] - palette.lab) * LAB_WEIGHT
    ll = (-0.5 / COLOUR_SIGMA**2) * np.einsum("cmk,cmk->cm", diff, diff) + palette.logprior[None]  # (7, M)
    top = ll.max(axis=1)
    return np.logaddexp(top + np.log(np.exp(ll - top[:, None]).sum(axis=1)), np.log(COLOUR_TAIL))


def loglik(frame: np.ndarray, background: np.ndarray, light: np.ndarray, view,
           palettes: dict[str, Palette]) -> np.ndarray:
    """(16,) log-likelihood of each ball id for the ball whose pixels ``view`` gives
    (``disc_view`` or ``sphere_view``; −inf everywhere: too few pixels to say);
    ``palettes``: "deep" and "rim" (``Palette.standard``)."""
    return logliks(frame, background, np.asarray(light)[None], [view], palettes)[0]


def logliks(frame: np.ndarray, background: np.ndarray, lights: np.ndarray, views: list,
            palettes: dict[str, Palette]) -> np.ndarray:
    """(K, 16) ``loglik`` of K balls, ``lights`` (K, 3) and ``views`` one per ball: the
    pixels of all of them converted at once."""
    counts = [len(v[0]) for v in views]
    joined = tuple(np.concatenate([v[j] for v in views]) if views else np.zeros(0) for j in range(4))
    lab, glare = ball_pixels(frame, background, np.repeat(np.asarray(lights).reshape(-1, 3), counts, axis=0), joined)
    cls = classes(lab, glare)
    out = np.full((len(views), 16), -np.inf)
    cuts = np.cumsum(counts)[:-1]
    for i, (lab_i, cls_i, view) in enumerate(zip(np.split(lab, cuts), np.split(cls, cuts), views, strict=True)):
        if (cls_i != UNKNOWN).sum() < 10:
            continue
        pat = pattern_loglik(view[2], cls_i)
        colour, where = colour_of_pixels(lab_i, cls_i, view[3])
        col = colour_loglik(colour, palettes[where])
        out[i, 0], out[i, 8] = pat["cue"], pat["eight"]
        out[i, 1:8] = pat["solid"] + col
        out[i, 9:16] = pat["stripe"] + col
    return out


def posteriors(logliks: np.ndarray) -> np.ndarray:
    """(K, 16) posterior over ball ids from log-likelihoods (K, 16), a flat prior; rows sum
    to 1 (all zeros for a detection that looks like no ball)."""
    ll = np.atleast_2d(logliks)
    top = ll.max(axis=1, keepdims=True)
    ok = np.isfinite(top[:, 0])
    e = np.exp(ll - np.where(ok[:, None], top, 0.0))
    e[~ok] = 0.0
    total = e.sum(axis=1, keepdims=True)
    return np.where(total > 0, e / np.maximum(total, 1e-300), 0.0)


NO_EVIDENCE = 1e-6  # a posterior below this is no reason to name the ball
PRUNE = 25.0  # an alternative id whose own cost exceeds the best's by this (nats) cannot compete


def assign(post: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each detection's id (−1: none left or no evidence) and its confidence, each id used
    at most once: the assignment maximising the product of the posteriors.  A detection's
    confidence is exp(−C*) / Σ_j exp(−C_j) over the ids j it may take, C_j the cost
    (−log product) of the best assignment that gives it j: the max-marginal."""
    k = len(post)
    ids, conf = np.full(k, -1), np.zeros(k)
    if k == 0:
        return ids, conf
    cost = -np.log(np.maximum(post, 1e-12))
    rows, cols = linear_sum_assignment(cost)
    best = float(cost[rows, cols].sum())
    chosen = dict(zip(rows.tolist(), cols.tolist(), strict=True))
    for r, c in chosen.items():
        if post[r, c] <= NO_EVIDENCE:
            continue
        others = 0.0
        for j in np.flatnonzero((post[r] > NO_EVIDENCE) & (cost[r] < cost[r, c] + PRUNE)):
            if j == c:
                continue
            others += np.exp(best - _forced(cost, r, int(j)))
        ids[r], conf[r] = c, 1.0 / (1.0 + others)
    return ids, conf


def _forced(cost: np.ndarray, r: int, j: int) -> float:
    """The cost of the best assignment that gives detection ``r`` the id ``j``."""
    rest = np.delete(np.delete(cost, r, axis=0), j, axis=1)
    if rest.shape[0] == 0:
        return float(cost[r, j])
    rr, cc = linear_sum_assignment(rest)
    return float(cost[r, j] + rest[rr, cc].sum())

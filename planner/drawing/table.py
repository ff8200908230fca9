"""The table and the balls drawn with matplotlib, in the dashboard's geometry and colours.

Coordinates are the table frame of ``physics.table`` in metres (origin at a corner of the
playing surface, x along the length, y up); the drawing agrees with
``services/dashboard/app.js``: the same rail and cushion depths (``RAIL``,
``CUSHION_DEPTH``), the pockets, jaws and cushion noses of ``Table.geometry``, the ball
radius of ``Params`` and the same ball colours.  A table figure fills its axes edge to
edge, so ``to_pixels`` maps table coordinates to the pixels of the written image.
"""

from __future__ import annotations

import math

import numpy as np

from physics import CUE, DEFAULT_PARAMS, N_BALLS, Params, Table, TableState
from planner.figures import pyplot

RAIL = 0.12  # m of wooden rail drawn around the cushion noses (dashboard RAIL)
CUSHION_DEPTH = 0.045  # m from the nose line back to the rail (dashboard CUSHION_DEPTH)
DPI = 100
BALL_COLOURS = {
    0: "#f8f6ef", 1: "#f5c400", 2: "#1f4fbf", 3: "#d62a2a", 4: "#5b2a86", 5: "#f07b14",
    6: "#138a43", 7: "#7a1f1f", 8: "#111111",
}
CLOTH, RAIL_WOOD, CUSHION, POCKET, JAW = "#1f6f4a", "#5b3a22", "#18563a", "#050505", "#0f3d28"


def ball_colour(ball: int) -> str:
    """The ball's colour (a stripe has its solid's colour; the cue ball is ivory)."""
    return BALL_COLOURS[ball if ball <= 8 else ball - 8]


def extent(table: Table) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the drawn area in metres: the playing surface and the rails."""
    return -RAIL, table.length + RAIL, -RAIL, table.width + RAIL


def table_pixels(table: Table, width_px: int) -> tuple[int, int]:
    """(width, height) in pixels of a table drawn ``width_px`` wide (aspect kept)."""
    x0, x1, y0, y1 = extent(table)
    return width_px, round(width_px * (y1 - y0) / (x1 - x0))


def table_figure(table: Table, width_px: int = 900, params: Params = DEFAULT_PARAMS, text_rows: int = 0):
    """A new figure holding one table axes edge to edge across ``width_px`` pixels, with
    room for ``text_rows`` lines of text (18 px each) below it.  Returns (fig, ax); the
    table is drawn."""
    plt = pyplot()
    w, h = table_pixels(table, width_px)
    row = 18  # pixels per text line
    total = h + text_rows * row + (8 if text_rows else 0)
    fig = plt.figure(figsize=(w / DPI, total / DPI), dpi=DPI)
    fig.patch.set_facecolor("#1d2125")
    ax = fig.add_axes((0.0, 1.0 - h / total, 1.0, h / total))
    draw_table(ax, table, params)
    return fig, ax


def draw_table(ax, table: Table, params: Params = DEFAULT_PARAMS) -> None:
    """Rails, cloth, pockets, cushions, jaws, sights, head string and foot spot on ``ax``;
    sets the axes to the table frame (equal aspect, no ticks)."""
    from matplotlib.patches import Circle, Polygon, Rectangle

    L, W = table.length, table.width
    geo = table.geometry(params.radius)
    x0, x1, y0, y1 = extent(table)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=RAIL_WOOD, zorder=0))
    d = CUSHION_DEPTH
    ax.add_patch(Rectangle((-d, -d), L + 2 * d, W + 2 * d, color=CLOTH, zorder=0.1))
    for k, (x, y, r) in enumerate(geo.pockets):
        ax.add_patch(Circle((x, y), r, color=POCKET, zorder=0.2, gid=f"pocket-{k}"))
    for axis, nose, lo, hi, _sign in geo.cushions:
        ax.add_patch(Polygon(_cushion_polygon(axis, nose, lo, hi, L, W), closed=True, facecolor=CUSHION,
                             edgecolor=JAW, linewidth=0.5, zorder=0.3))
    for x, y, r in geo.jaws:
        ax.add_patch(Circle((x, y), r, color=JAW, zorder=0.35))
    for k in (1, 2, 3, 5, 6, 7):
        for y in (-RAIL / 2, W + RAIL / 2):
            ax.add_patch(Circle((k * L / 8, y), 0.006, color="#e9dcc0", zorder=0.4))
    for k in (1, 2, 3):
        for x in (-RAIL / 2, L + RAIL / 2):
            ax.add_patch(Circle((x, k * W / 4), 0.006, color="#e9dcc0", zorder=0.4))
    ax.plot([table.head_string_x] * 2, [0, W], color="white", alpha=0.25, lw=0.8, ls=(0, (4, 3)), zorder=0.5)
    ax.add_patch(Circle(table.foot_spot, 0.006, color="white", alpha=0.45, zorder=0.5))


def _cushion_polygon(axis: float, nose: float, lo: float, hi: float, L: float, W: float) -> np.ndarray:
    """The cushion as the dashboard draws it: the nose segment and its back edge
    CUSHION_DEPTH behind, the back ends flared a little towards the pockets."""
    d, flare = CUSHION_DEPTH, 0.35 * CUSHION_DEPTH
    if axis == 1:
        out = -1.0 if nose < W / 2 else 1.0
        yb = nose + out * d
        return np.array([[lo, nose], [hi, nose], [hi + flare, yb], [lo - flare, yb]])
    out = -1.0 if nose < L / 2 else 1.0
    xb = nose + out * d
    return np.array([[nose, lo], [nose, hi], [xb, hi + flare], [xb, lo - flare]])


def draw_balls(ax, balls: TableState, params: Params = DEFAULT_PARAMS, alpha: float = 1.0,
               numbers: bool = True, zorder: float = 5.0) -> dict[int, object]:
    """Every ball on the table at its position; returns {ball: its Circle patch} (each
    patch's ``gid`` is ``ball-<id>``, its ``center`` the position in metres)."""
    from matplotlib.patches import Circle, Rectangle

    R = params.radius
    drawn = {}
    for b in balls.on_table:
        b = int(b)
        x, y = (float(v) for v in balls.positions[b])
        stripe = b >= 9
        disc = Circle((x, y), R, facecolor=BALL_COLOURS[0] if stripe else ball_colour(b), edgecolor="#00000073",
                      linewidth=0.4, alpha=alpha, zorder=zorder, gid=f"ball-{b}")
        ax.add_patch(disc)
        if stripe:
            band = Rectangle((x - R, y - 0.55 * R), 2 * R, 1.1 * R, color=ball_colour(b), alpha=alpha,
                             zorder=zorder + 0.01)
            ax.add_patch(band)
            band.set_clip_path(disc)
        if b != CUE and numbers:
            ax.add_patch(Circle((x, y), 0.5 * R, color=BALL_COLOURS[0], alpha=alpha, zorder=zorder + 0.02))
            ax.text(x, y, str(b), ha="center", va="center", fontsize=_number_size(ax, R), fontweight="bold",
                    color="#111111", alpha=alpha, zorder=zorder + 0.03)
        drawn[b] = disc
    return drawn


def _number_size(ax, radius: float) -> float:
    """Font size (points) for a ball number of 0.6 R at the axes' scale."""
    fig = ax.figure
    x0, x1 = ax.get_xlim()
    metres_per_point = (x1 - x0) / (ax.get_position().width * fig.get_figwidth() * 72.0)
    return max(3.0, 0.6 * radius / metres_per_point)


def to_pixels(ax, xy: np.ndarray) -> np.ndarray:
    """Table coordinates (…, 2) in metres → (column, row) pixels of the figure's image
    (row 0 at the top), as ``render_array`` and the written PNG lay them out."""
    fig = ax.figure
    pts = ax.transData.transform(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
    height = fig.get_figheight() * fig.dpi
    out = np.column_stack([pts[:, 0], height - pts[:, 1]])
    return out.reshape(np.shape(xy))


def render_array(fig) -> np.ndarray:
    """The figure as an (H, W, 3) uint8 RGB image (drawn now, nothing written)."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()


def state_image(table: Table, balls: TableState, width_px: int = 480, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """A table with its balls as an (H, W, 3) uint8 image (the Gymnasium render)."""
    fig, ax = table_figure(table, width_px, params)
    draw_balls(ax, balls, params)
    image = render_array(fig)
    pyplot().close(fig)
    return image


def positions_drawn(drawn: dict[int, object]) -> np.ndarray:
    """(16, 2) positions of the drawn ball patches (NaN where a ball is not drawn)."""
    out = np.full((N_BALLS, 2), math.nan)
    for b, patch in drawn.items():
        out[b] = patch.center
    return out

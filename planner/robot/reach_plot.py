"""The paper's Fig. 3: how many stroke directions the robot can play from each cue-ball
position on an empty table (SPEC §6).  Brighter = larger θr; wedges show the admissible
sectors (directions the cue ball can be sent) for a few example positions."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from physics import DEFAULT_PARAMS, Params, Table, TableState
from planner.figures import pyplot, save
from planner.robot.reach import DEFAULT_PROFILE, RobotProfile, admissible_intervals, reach_measure


def default_examples(table: Table) -> list[tuple[float, float]]:
    """Example cue-ball positions (m) for the wedges: along a rail, at a corner, by the side
    pocket, and one too far from every cushion."""
    L, W = table.length, table.width
    return [(0.45, 0.18), (0.16, 0.14), (L / 2, 0.10), (0.75 * L, W - 0.30), (L - 0.22, W / 2),
            (0.30, W - 0.05), (L / 2, W / 2)]


def reach_grid(
    table: Table, profile: RobotProfile = DEFAULT_PROFILE, params: Params = DEFAULT_PARAMS,
    grid: float = 0.01,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θr (rad) of a lone cue ball at the cell centres of a square grid of spacing ``grid``
    (m) over the playing surface.  Returns xs (nx,), ys (ny,), theta_r (ny, nx)."""
    if not (math.isfinite(grid) and grid > 0):
        raise ValueError(f"grid must be a positive finite spacing (m), got {grid!r}")
    nx = max(1, round(table.length / grid))
    ny = max(1, round(table.width / grid))
    xs = (np.arange(nx) + 0.5) * table.length / nx
    ys = (np.arange(ny) + 0.5) * table.width / ny
    theta_r = np.empty((ny, nx))
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            state = TableState.from_positions({0: (float(x), float(y))})
            theta_r[j, i] = reach_measure(admissible_intervals(table, state, profile, params))
    return xs, ys, theta_r


def plot_reach(
    table: Table,
    out_path: str | Path,
    profile: RobotProfile = DEFAULT_PROFILE,
    params: Params = DEFAULT_PARAMS,
    grid: float = 0.01,
    examples: Sequence[tuple[float, float]] | None = None,
) -> Path:
    """Draw Fig. 3 to ``out_path`` (PNG, matplotlib Agg): the table coloured by θr over a
    ``grid`` (m) of cue-ball positions, cushion nose lines, jaws and pockets, and the
    admissible sectors as wedges at ``examples`` (default `default_examples`).  Returns the
    path written."""
    from matplotlib.patches import Circle, Rectangle, Wedge

    plt = pyplot()

    R = params.radius
    geo = table.geometry(R)
    L, W = table.length, table.width
    _, _, theta_r = reach_grid(table, profile, params, grid)
    fig, ax = plt.subplots(figsize=(11, 6.2), dpi=120)
    rail = 0.09
    ax.add_patch(Rectangle((-rail, -rail), L + 2 * rail, W + 2 * rail, color="#5b3a1e", zorder=0))
    image = ax.imshow(
        np.degrees(theta_r), origin="lower", extent=(0, L, 0, W), cmap="gray", vmin=0, vmax=360,
        interpolation="nearest", zorder=1,
    )
    for axis, nose, lo, hi, _sign in geo.cushions:
        seg = ([nose, nose], [lo, hi]) if axis == 0 else ([lo, hi], [nose, nose])
        ax.plot(*seg, color="#2e8b57", lw=2.5, zorder=2)
    for cx, cy, rad in geo.pockets:
        ax.add_patch(Circle((cx, cy), rad, color="black", zorder=2))
    for cx, cy, rad in geo.jaws:
        ax.add_patch(Circle((cx, cy), rad, color="#2e8b57", zorder=3))
    radius = 0.12
    for x, y in default_examples(table) if examples is None else examples:
        state = TableState.from_positions({0: (x, y)})
        for lo, hi in admissible_intervals(table, state, profile, params):
            ax.add_patch(Wedge((x, y), radius, math.degrees(lo), math.degrees(hi), facecolor="#e8a33d",
                               edgecolor="#7a4a00", alpha=0.85, lw=1.0, zorder=4))
        ax.add_patch(Circle((x, y), radius, fill=False, edgecolor="#9a9a9a", lw=1.0, zorder=4))
        ax.add_patch(Circle((x, y), R, facecolor="white", edgecolor="black", lw=0.8, zorder=5))
    ax.set_xlim(-rail, L + rail)
    ax.set_ylim(-rail, W + rail)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"Robot reach on the {table.name} table: θr per cue-ball position "
        f"(l_min {profile.l_min:g} m, l_max {profile.l_max:g} m); wedges: admissible stroke directions"
    , fontsize=10)
    bar = fig.colorbar(image, ax=ax, fraction=0.025, pad=0.02)
    bar.set_label("θr (degrees)")
    return save(fig, out_path, bbox_inches="tight")

"""Whole pictures: a shot (start, paths, events, resting balls), a plan (the chosen stroke
and the top suggestions with Ps and Q), written to PNG with ``planner.figures.save``.

In a shot picture the balls drawn solid (gid ``ball-<id>``) are where the simulation left
them; the start positions are faint discs (gid ``start-<id>``).
"""

from __future__ import annotations

from pathlib import Path

from physics import DEFAULT_PARAMS, Params, ShotResult, Stroke, Table, TableState
from planner.drawing.strokes import describe_suggestion, draw_aim, draw_shot
from planner.drawing.table import draw_balls, table_figure
from planner.figures import pyplot, save

TEXT = "#e8e6e3"


def shot_figure(table: Table, start: TableState, result: ShotResult, stroke: Stroke | None = None,
                ball: int | None = None, pocket: int | None = None, placement=None, lines: tuple[str, ...] = (),
                width_px: int = 900, params: Params = DEFAULT_PARAMS):
    """(fig, ax): the start positions faint, every ball's path with its events, the
    resting balls solid, the planned aim (``stroke``, ``ball``, ``pocket``) if given, and
    ``lines`` of text below the table."""
    fig, ax = table_figure(table, width_px, params, text_rows=len(lines))
    for b, patch in draw_balls(ax, start, params, alpha=0.3, numbers=False, zorder=2).items():
        patch.set_gid(f"start-{b}")
    draw_shot(ax, result)
    if stroke is not None:
        draw_aim(ax, table, start, stroke, ball, pocket, placement, params)
    draw_balls(ax, result.final, params)
    text_below(fig, lines)
    return fig, ax


def plan_figure(table: Table, balls: TableState, result, top: int = 4, lines: tuple[str, ...] = (),
                width_px: int = 900, params: Params = DEFAULT_PARAMS):
    """(fig, ax) of a ``planner.search.PlanResult`` for ``balls``: the runners-up faint
    (at most ``top`` suggestions in all), the chosen stroke's cue line, ghost ball, pocket
    and placement on top, labelled by rank, and the list with Ps and Q below."""
    shown = result.suggestions[: max(1, top)]
    rows = tuple(describe_suggestion(i, s.kind, s.ball, s.pocket, s.stroke, s.q, s.ps) for i, s in enumerate(shown))
    if result.foul:
        rows = ("the robot cannot reach the cue ball: no stroke (foul)",)
    fig, ax = table_figure(table, width_px, params, text_rows=len(rows) + len(lines))
    draw_balls(ax, balls, params)
    if not result.foul:
        for i in range(len(shown) - 1, -1, -1):
            s = shown[i]
            draw_aim(ax, table, balls, s.stroke, s.ball if s.kind == "pot" else None, s.pocket, s.placement, params,
                     chosen=i == 0, label=str(i + 1) if i else "*")
    text_below(fig, (*lines, *rows))
    return fig, ax


def text_below(fig, lines: tuple[str, ...]) -> None:
    """``lines`` of monospace text in the room ``table_figure(text_rows=...)`` left below the table."""
    if not lines:
        return
    height = fig.get_figheight() * fig.dpi
    size = 9 if fig.get_figwidth() * fig.dpi >= 700 else 7
    n = len(lines)
    for i, line in enumerate(lines):
        fig.text(0.01, ((n - 1 - i) * 18 + 5) / height, line, color=TEXT, fontsize=size, family="monospace",
                 va="bottom")


def write(fig, out: str | Path) -> Path:
    """Save a picture at its own pixel size (no tight bounding box: the size is the
    figure's, so table coordinates map to known pixels)."""
    return save(fig, out, dpi=fig.dpi, facecolor=fig.get_facecolor())


def close(fig) -> None:
    pyplot().close(fig)

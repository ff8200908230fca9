"""Matplotlib set up once for every figure robopool writes (PNG files, the Agg backend;
nothing is shown on a screen).  ``pyplot()`` imports it lazily, so modules that can draw
do not pay for matplotlib unless they do."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: str | Path, **savefig: object) -> Path:
    """Write ``fig`` to ``out`` (folders created), close it and return the path."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, **savefig)
    pyplot().close(fig)
    return path

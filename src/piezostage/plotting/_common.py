"""Helpers shared by the plotting modules."""

from __future__ import annotations

import os
from pathlib import Path

from .._atomic import atomic_path

__all__ = ["new_figure", "render_figure", "save_figure"]

_BEST_SEARCH_POINTS = 2000  # per line, for the placement of loc="best" legends


def new_figure(*args, **kwargs):
    """A matplotlib figure on the non-interactive Agg backend (imported lazily)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure(*args, **kwargs)


def save_figure(fig, path: str | os.PathLike[str], **kwargs) -> Path:
    """Save ``fig`` atomically; the suffix (.png, .svg, .pdf) picks the format."""
    p = Path(path)
    kwargs.setdefault("dpi", 120)
    if p.suffix.lower() == ".svg":
        kwargs.setdefault("metadata", {"Date": None})  # byte-identical files for the same data
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=p.suffix.lstrip(".") or "png", **kwargs)
    return p


def _freeze_layout(fig) -> None:
    """Lay ``fig`` out once and keep it: the layout engine's axes positions and every
    ``loc="best"`` legend's place, so that rendering it to several formats does the work once.

    matplotlib places a "best" legend by testing its candidate boxes against every vertex of
    every line (seconds for a 1e5-sample record, at each save); the place is found here on the
    lines decimated to a few thousand points, with the axis limits first fixed at the full
    data's, so ticks, labels and layout are those of the full figure.
    """
    saved = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or getattr(leg, "_loc", None) != 0:  # 0: "best"
            continue
        ax.set_xlim(ax.get_xlim())
        ax.set_ylim(ax.get_ylim())
        for line in ax.get_lines():
            x, y = line.get_data(orig=True)
            if len(x) > 2 * _BEST_SEARCH_POINTS:
                step = len(x) // _BEST_SEARCH_POINTS
                saved.append((line, x, y))
                line.set_data(x[::step], y[::step])
    fig.draw_without_rendering()
    for line, x, y in saved:
        line.set_data(x, y)
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None and getattr(leg, "_loc", None) == 0:
            box = leg.get_window_extent().transformed(ax.transAxes.inverted())
            leg.set_loc((box.x0, box.y0))
    fig.set_layout_engine("none")


def render_figure(fig, formats=("png", "svg"), **kwargs) -> dict[str, bytes]:
    """Render ``fig`` to each format (``"png"``, ``"svg"``, ``"pdf"``), laying it out once
    (see :func:`_freeze_layout`); returns the bytes per format. SVG carries no date, so the
    same figure gives the same bytes."""
    import io

    _freeze_layout(fig)
    kwargs.setdefault("dpi", 120)
    out = {}
    for fmt in formats:
        kw = dict(kwargs)
        if fmt == "svg":
            kw.setdefault("metadata", {"Date": None})
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, **kw)
        out[fmt] = buf.getvalue()
    return out

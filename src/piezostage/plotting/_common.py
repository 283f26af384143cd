"""Shared plotting helpers: a figure that leaves the user's backend alone; atomic saving."""

from __future__ import annotations

import os
from pathlib import Path

from .._atomic import atomic_path

__all__ = ["new_figure", "save_figure"]


def new_figure(*args, **kwargs):
    """Make a matplotlib figure drawn by the non-interactive Agg canvas (imported lazily).

    The figure is built from :class:`matplotlib.figure.Figure` with its own
    ``FigureCanvasAgg``, not through ``pyplot``: the user's backend is left as it is and no
    window opens. Show it in a notebook with ``display(fig)`` or save it with
    :func:`save_figure`.

    Parameters
    ----------
    *args, **kwargs
        Passed to :class:`matplotlib.figure.Figure` (``figsize`` in inches, ``layout``, ...).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(*args, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | os.PathLike[str], **kwargs) -> Path:
    """Save ``fig`` atomically; the suffix (.png, .svg, .pdf) picks the format.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, as the ``plot_*`` functions return it.
    path : str or os.PathLike
        Output file; written through a temporary file beside it, then renamed.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.savefig` (default ``dpi=120``; SVG files
        carry no date, so the same figure gives the same bytes).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    p = Path(path)
    kwargs.setdefault("dpi", 120)
    if p.suffix.lower() == ".svg":
        kwargs.setdefault("metadata", {"Date": None})  # byte-identical files for the same data
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=p.suffix.lstrip(".") or "png", **kwargs)
    return p

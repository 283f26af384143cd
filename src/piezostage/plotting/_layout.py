"""A figure layout of fixed margins in inches, checked against the text drawn (no solver).

matplotlib's constrained layout measures every axes' decorations (their ticks generated and
their labels laid out) twice before each draw, which itself generates them again: about a
quarter of the CPU time of ``piezostage reproduce --quick``'s figures. :class:`MarginLayout`
places the subplot grid with margins given in inches (chosen per figure type for its labels);
:func:`fit_margins` then checks, from the text the draw has just drawn, that every label lies
inside the figure and clear of its neighbours' cells, and widens the margins that are too
narrow (the figure is then drawn again). A figure whose margins fit is laid out and drawn in
one pass.
"""

from __future__ import annotations

import math

__all__ = ["MarginLayout", "TextRecorder", "fit_margins", "needed_margins", "text_layout_problems"]

_PAD_IN = 4 / 72  # inches left between a label and the figure's edge or a neighbour's cell
_MAX_FITS = 3  # draws at most to fit the margins (a new size can bring new tick labels)
_MARGINS = ("left", "right", "bottom", "top", "wspace", "hspace")


def _layout_engine_base():
    from matplotlib.layout_engine import LayoutEngine

    return LayoutEngine


class MarginLayout(_layout_engine_base()):
    """Place a figure's subplot grid with margins in inches.

    A matplotlib layout engine: at every draw the top-level grid of subplots (and the
    colorbars made beside them, in the grid's cells) is placed so that it leaves ``left``,
    ``right``, ``bottom`` and ``top`` inches to the figure's edges and ``wspace``,
    ``hspace`` inches between its cells. Nothing is measured here: :func:`fit_margins`
    checks the margins against the text drawn and widens those too narrow.

    Parameters
    ----------
    left, right, bottom, top : float
        Margins to the figure's edges, inches (>= 0).
    wspace, hspace : float
        Gaps between the grid's columns and rows, inches (>= 0).
    """

    _adjust_compatible = True
    _colorbar_gridspec = True

    def __init__(self, *, left: float = 0.75, right: float = 0.15, bottom: float = 0.5,
                 top: float = 0.15, wspace: float = 0.8, hspace: float = 0.5,
                 **unknown: float) -> None:
        super().__init__()
        self._params = {}
        self.set(left=left, right=right, bottom=bottom, top=top, wspace=wspace,
                 hspace=hspace, **unknown)

    def set(self, **margins: float) -> None:
        """Set margins (inches), by name: left, right, bottom, top, wspace, hspace.

        Parameters
        ----------
        **margins : float
            The margins to change (finite, >= 0).
        """
        from .._errors import ParameterError

        for name, value in margins.items():
            if name not in _MARGINS:
                raise ParameterError("margin", name, ", ".join(_MARGINS))
            v = float(value)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(name, value, "a finite margin >= 0 inches")
            self._params[name] = v

    def execute(self, fig) -> None:
        """Place the subplot grids of ``fig`` with the margins.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure.
        """
        p = self._params
        width, height = fig.get_size_inches()
        grids = []
        for ax in fig.axes:
            ss = ax.get_subplotspec()
            if ss is None:
                continue
            gs = ss.get_topmost_subplotspec().get_gridspec()
            if gs not in grids:
                grids.append(gs)
        for gs in grids:
            nrows, ncols = gs.get_geometry()
            # the cells' size left by the margins (at least a point: a figure too small for
            # its margins still draws)
            cell_w = max((width - p["left"] - p["right"] - p["wspace"] * (ncols - 1)) / ncols,
                         1 / 72)
            cell_h = max((height - p["bottom"] - p["top"] - p["hspace"] * (nrows - 1)) / nrows,
                         1 / 72)
            gs.left = p["left"] / width
            gs.right = gs.left + (ncols * cell_w + (ncols - 1) * p["wspace"]) / width
            gs.top = 1 - p["top"] / height
            gs.bottom = gs.top - (nrows * cell_h + (nrows - 1) * p["hspace"]) / height
            gs.wspace = p["wspace"] / cell_w
            gs.hspace = p["hspace"] / cell_h
        for ax in fig.axes:
            ss = ax.get_subplotspec()
            if ss is not None and ss.get_topmost_subplotspec().get_gridspec() in grids:
                ax._set_position(ss.get_position(fig))


class TextRecorder:
    """Record the text artists a renderer draws (``with TextRecorder(renderer) as texts:``).

    Parameters
    ----------
    renderer : matplotlib.backend_bases.RendererBase
        The renderer the next draw uses.
    """

    def __init__(self, renderer) -> None:
        self.renderer = renderer
        self.texts: list = []

    def __enter__(self) -> list:
        original = type(self.renderer).draw_text
        texts = self.texts

        def draw_text(gc, x, y, s, prop, angle, ismath=False, mtext=None):
            if mtext is not None and s.strip():
                texts.append(mtext)
            return original(self.renderer, gc, x, y, s, prop, angle, ismath=ismath,
                            mtext=mtext)

        self.renderer.draw_text = draw_text
        return texts

    def __exit__(self, *exc) -> None:
        del self.renderer.draw_text


def _text_owners(fig) -> dict[int, object]:
    """Map the id of every axis' text (tick labels, label, offset) to its axes.

    Tick labels are not given their axes by matplotlib (``text.axes`` is None).
    """
    owner: dict[int, object] = {}
    for ax in fig.axes:
        for axis in ax._axis_map.values():
            for tick in (*axis.majorTicks, *axis.minorTicks):
                owner[id(tick.label1)] = owner[id(tick.label2)] = ax
            owner[id(axis.label)] = owner[id(axis.offsetText)] = ax
    return owner


def needed_margins(fig, texts, renderer) -> dict[str, float]:
    """Return the margins (inches) the text drawn needs around the grid's cells.

    Each text belongs to the cell of its axes (a colorbar's to the cell of the axes it stands
    beside); how far it reaches beyond that cell, to the left, right, bottom or top, must fit
    in the margin or gap on that side (plus a pad of 4 points). Texts of no axes must lie
    inside the figure.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, as drawn.
    texts : list of matplotlib.text.Text
        The text artists drawn (:class:`TextRecorder`).
    renderer : matplotlib.backend_bases.RendererBase
        The renderer that drew them.

    Returns
    -------
    dict of str to float
        ``left``, ``right``, ``bottom``, ``top``, ``wspace``, ``hspace``: the least margins
        (0 where nothing reaches out); ``outside``: how far (inches) a text of no axes reaches
        out of the figure.
    """
    owner = _text_owners(fig)
    dpi = fig.dpi
    fw, fh = fig.bbox.width, fig.bbox.height
    reach: dict[tuple, list[float]] = {}  # (gridspec, rows, cols) -> [left, right, bottom, top]
    outside = 0.0
    for text in texts:
        box = text.get_window_extent(renderer)
        ax = owner.get(id(text), text.axes)
        ss = ax.get_subplotspec() if ax is not None else None
        if ss is None:
            outside = max(outside, -box.x0, box.x1 - fw, -box.y0, box.y1 - fh)
            continue
        top = ss.get_topmost_subplotspec()
        cell = top.get_position(fig).transformed(fig.transFigure)
        key = (top.get_gridspec(), top.rowspan, top.colspan)
        r = reach.setdefault(key, [0.0, 0.0, 0.0, 0.0])
        r[0] = max(r[0], cell.x0 - box.x0)
        r[1] = max(r[1], box.x1 - cell.x1)
        r[2] = max(r[2], cell.y0 - box.y0)
        r[3] = max(r[3], box.y1 - cell.y1)
    need = dict.fromkeys(_MARGINS, 0.0)
    # per boundary between two columns (rows): how far the text reaches into the gap from
    # the cells before it (right of, below) and after it (left of, above)
    gaps_w: dict[int, list[float]] = {}
    gaps_h: dict[int, list[float]] = {}

    def into(gaps, boundary, side, value):
        gap = gaps.setdefault(boundary, [0.0, 0.0])
        gap[side] = max(gap[side], value)

    for (gs, rows, cols), (left, right, bottom, top_) in reach.items():
        nrows, ncols = gs.get_geometry()
        if cols.start == 0:
            need["left"] = max(need["left"], left)
        else:
            into(gaps_w, cols.start, 1, left)
        if cols.stop == ncols:
            need["right"] = max(need["right"], right)
        else:
            into(gaps_w, cols.stop, 0, right)
        if rows.start == 0:  # rows count from the top
            need["top"] = max(need["top"], top_)
        else:
            into(gaps_h, rows.start, 1, top_)
        if rows.stop == nrows:
            need["bottom"] = max(need["bottom"], bottom)
        else:
            into(gaps_h, rows.stop, 0, bottom)
    pad = _PAD_IN * dpi
    for name in ("left", "right", "bottom", "top"):
        need[name] = (need[name] + pad) / dpi if need[name] > 0 else 0.0
    need["wspace"] = max((a + b + pad for a, b in gaps_w.values()), default=0.0) / dpi
    need["hspace"] = max((a + b + pad for a, b in gaps_h.values()), default=0.0) / dpi
    need["outside"] = max(outside, 0.0) / dpi
    return need


def fit_margins(fig, texts, renderer) -> bool:
    """Widen the margins of ``fig``'s :class:`MarginLayout` that the text drawn does not fit.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, as drawn with a :class:`MarginLayout`.
    texts : list of matplotlib.text.Text
        The text artists drawn (:class:`TextRecorder`).
    renderer : matplotlib.backend_bases.RendererBase
        The renderer that drew them.

    Returns
    -------
    bool
        True when every margin fitted (nothing changed); False when some were widened (the
        figure must be drawn again: the caller draws it at most ``_MAX_FITS`` times).
    """
    engine = fig.get_layout_engine()
    if not isinstance(engine, MarginLayout):
        return True
    need = needed_margins(fig, texts, renderer)
    have = engine.get()
    wider = {k: need[k] for k in _MARGINS if need[k] > have[k] + 1e-9}
    if wider:
        engine.set(**wider)
    return not wider


def text_layout_problems(fig, *, dpi: float = 120.0) -> list[str]:
    """Draw ``fig`` as it is laid out and list the text that is clipped or overlaps.

    A text is a problem when its box, as drawn at ``dpi``, reaches out of the figure, or
    overlaps a text or the frame of another axes (a colorbar's label and its parent's are of
    different axes). Text of the same axes may overlap its own frame (legends, annotations).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (drawn on an Agg canvas; its canvas and dpi given back).
    dpi : float
        Resolution, dots per inch.

    Returns
    -------
    list of str
        One line per problem (empty: none).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    old_canvas, old_dpi = fig.canvas, fig.dpi
    fig.dpi = dpi
    canvas = FigureCanvasAgg(fig)
    try:
        renderer = canvas.get_renderer()
        with TextRecorder(renderer) as texts:
            canvas.draw()
        owner = _text_owners(fig)
        drawn = [(t, owner.get(id(t), t.axes), t.get_window_extent(renderer).frozen())
                 for t in texts]
        frames = [(ax, ax.get_window_extent(renderer).frozen()) for ax in fig.axes]
    finally:
        fig.dpi = old_dpi
        fig.set_canvas(old_canvas)
    w, h = fig.bbox.width * dpi / old_dpi, fig.bbox.height * dpi / old_dpi
    tol = 0.5  # pixels: text boxes are rounded to the pixel grid
    problems = []
    for i, (t, ax, box) in enumerate(drawn):
        if box.x0 < -tol or box.y0 < -tol or box.x1 > w + tol or box.y1 > h + tol:
            problems.append(f"{t.get_text()!r} reaches out of the figure ({box.bounds})")
        for u, other_ax, other in drawn[i + 1:]:
            if other_ax is not ax and box.overlaps(other):
                problems.append(f"{t.get_text()!r} overlaps {u.get_text()!r}")
        for fax, frame in frames:
            if ax is not None and fax is not ax and box.overlaps(frame):
                problems.append(f"{t.get_text()!r} overlaps the frame of another axes")
    return problems

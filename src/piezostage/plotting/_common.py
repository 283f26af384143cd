"""Shared plotting helpers: a figure that leaves the user's backend alone; atomic saving."""

from __future__ import annotations

import os
from pathlib import Path

from .._atomic import atomic_path

__all__ = ["envelope_lines", "fit_layout", "new_figure", "render_figure", "save_figure"]

_BEST_SEARCH_POINTS = 2000  # per line, for the placement of loc="best" legends
_ENVELOPE_COLUMNS_PER_PIXEL = 2  # envelope bins per pixel of the figure's width
_PNG_COMPRESS_LEVEL = 3  # zlib level of the one-draw PNGs (see _encode_png)
_RASTER = ("png", "jpg", "jpeg", "tif", "tiff", "webp", "raw", "rgba")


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


def margin_layout(**margins: float):
    """Return a :class:`~piezostage.plotting._layout.MarginLayout` (margins in inches).

    For ``new_figure(layout=margin_layout(left=0.8))``; imports matplotlib.

    Parameters
    ----------
    **margins : float
        ``left``, ``right``, ``bottom``, ``top``, ``wspace``, ``hspace``, inches (the others
        at their defaults).

    Returns
    -------
    MarginLayout
    """
    from ._layout import MarginLayout

    return MarginLayout(**margins)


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
    fit_layout(fig, dpi=float(kwargs["dpi"]))
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=p.suffix.lstrip(".") or "png", **kwargs)
    return p


def _fix_limits(ax) -> None:
    """Fix the axis limits at the current (autoscaled) ones, so new data does not move them."""
    ax.set_xlim(ax.get_xlim())
    ax.set_ylim(ax.get_ylim())


def _envelope_indices(col, y):
    """Return the indices kept of a line whose points fall in the nondecreasing columns ``col``.

    The first, last, lowest and highest point of each column, in their original order.
    """
    import numpy as np

    start = np.flatnonzero(np.diff(col)) + 1
    first = np.concatenate(([0], start))
    last = np.concatenate((start - 1, [col.size - 1]))
    seg = np.repeat(np.arange(first.size), last - first + 1)  # each point's column
    idx = np.arange(y.size)
    # per column: the first index at its lowest value and the last at its highest (those a
    # stable sort by column, then value, puts first and last), in O(n)
    lowest = np.minimum.reduceat(np.where(y == np.minimum.reduceat(y, first)[seg], idx, y.size),
                                 first)
    highest = np.maximum.reduceat(np.where(y == np.maximum.reduceat(y, first)[seg], idx, -1),
                                  first)
    keep = np.zeros(y.size, bool)  # sorted and unique without a sort (np.unique: 40 % here)
    for kept in (first, last, lowest, highest):
        keep[kept] = True
    return np.flatnonzero(keep)


def envelope_lines(fig, *, dpi: float = 120.0) -> list:
    """Thin every long line of ``fig`` to its min/max envelope per pixel column.

    A line whose x values are nondecreasing (a time or frequency axis) and drawn solid without
    markers keeps, in each of ``2 x`` (figure width in pixels) columns across its axes, its
    first, last, lowest and highest point, in their order: the pixels it covers at ``dpi``
    are those of the full line (the path still crosses every column from its first to its
    last value through its extremes), drawn from a few thousand points instead of up to
    1e5. The axis limits are first fixed at the full data's. Lines of loops (x going back),
    with markers or dashes, or with non-finite values are left whole.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Changed in place.
    dpi : float
        The resolution the figure will be drawn at, dots per inch (a higher one keeps more
        points).

    Returns
    -------
    list of (Line2D, ndarray, ndarray)
        The lines thinned, with their full data (``line.set_data(x, y)`` restores one).
    """
    import numpy as np

    columns = int(np.ceil(_ENVELOPE_COLUMNS_PER_PIXEL * fig.get_figwidth() * dpi))
    saved = []
    for ax in fig.axes:
        fixed = False
        for line in ax.get_lines():
            x, y = (np.asarray(v) for v in line.get_data(orig=True))
            if (x.size <= 4 * columns or x.ndim != 1 or x.shape != y.shape
                    or line.get_marker() not in ("None", "", " ", None)
                    or line.get_linestyle() not in ("-", "solid")
                    or not (np.issubdtype(x.dtype, np.number)
                            and np.issubdtype(y.dtype, np.number))):
                continue
            x, y = x.astype(float, copy=False), y.astype(float, copy=False)
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))
                    and np.all(np.diff(x) >= 0)):
                continue
            if not fixed:
                _fix_limits(ax)
                fixed = True
            # columns across the axes, in the axis' scale (log for a Bode plot); points left
            # or right of the view fall in one column each side
            lo, hi = ax.xaxis.get_transform().transform(np.asarray(ax.get_xlim(), float))
            sx = ax.xaxis.get_transform().transform(x)
            frac = (sx - lo) / (hi - lo)
            if hi < lo or not np.all(np.isfinite(frac)):
                continue
            col = np.clip(np.floor(frac * columns), -1, columns).astype(np.int64)
            keep = _envelope_indices(col, y)
            saved.append((line, x, y))
            line.set_data(x[keep], y[keep])
    return saved


def _best_legends(fig):
    return [(ax, leg) for ax in fig.axes if (leg := ax.get_legend()) is not None
            and getattr(leg, "_loc", None) == 0]  # 0: loc="best"


def _decimate_for_best_legends(fig) -> list:
    """Shorten every long line under a ``loc="best"`` legend to a few thousand points.

    matplotlib's search for the place of such a legend tests each candidate box against every
    vertex of every line (seconds for a 1e5-sample record, at every save). The axis limits are
    first fixed at the full data's, so ticks, labels and layout are those of the full figure.
    Returns the lines shortened, with their full data (``(line, x, y)``).
    """
    saved = []
    for ax, _ in _best_legends(fig):
        lines = [ln for ln in ax.get_lines() if len(ln.get_xdata(orig=True)) > 2 * _BEST_SEARCH_POINTS]
        if not lines:
            continue
        _fix_limits(ax)
        for line in lines:
            x, y = line.get_data(orig=True)
            step = len(x) // _BEST_SEARCH_POINTS
            saved.append((line, x, y))
            line.set_data(x[::step], y[::step])
    return saved


def _place_best_legends(fig) -> bool:
    """Lay ``fig`` out with every long line decimated (:func:`_decimate_for_best_legends`).

    The legends are placed on the decimated lines and the layout frozen. Returns False
    (nothing done) when no ``loc="best"`` legend sits over a long line.
    """
    saved = _decimate_for_best_legends(fig)
    if not saved:
        return False
    try:
        fig.draw_without_rendering()
        _freeze_layout(fig)  # while the lines are short: the place is searched once more
    finally:
        for line, x, y in saved:
            line.set_data(x, y)
    return True


def _freeze_legends(fig, *, drawn: bool = False) -> None:
    """Keep the place every ``loc="best"`` legend of ``fig`` was given at the last layout.

    ``drawn``: the figure has just been drawn (at its dpi); a legend drawn then is kept where
    its frame was drawn, instead of laid out and searched for once more.
    """
    from matplotlib.transforms import Bbox

    for ax, leg in _best_legends(fig):
        if drawn and ax.get_visible() and leg.get_visible() and not leg.stale:
            patch = leg.legendPatch  # set to the legend's box, in pixels, by its draw
            box = Bbox.from_bounds(patch.get_x(), patch.get_y(), patch.get_width(),
                                   patch.get_height())
        else:
            box = leg.get_window_extent()
        leg.set_loc(tuple(box.transformed(ax.transAxes.inverted()).p0))


def _freeze_layout(fig, *, drawn: bool = False) -> None:
    """Keep the layout of the last draw.

    The layout engine's axes positions and the place every ``loc="best"`` legend was given are
    kept, so that a further format does not redo them. The layout engine is removed (not only
    switched off), so that ``savefig`` makes no layout pass of its own before drawing.
    ``drawn``: the figure has just been drawn (:func:`_freeze_legends`).
    """
    import matplotlib

    _freeze_legends(fig, drawn=drawn)
    # None would bring back rcParams' default engine when one is set: then "none"
    default = matplotlib.rcParams["figure.autolayout"] or \
        matplotlib.rcParams["figure.constrained_layout.use"]
    fig.set_layout_engine("none" if default else None)


def _fix_titles(fig) -> list:
    """Switch off matplotlib's search for a place of the titles above each axes' decorations.

    At every draw, for each title, matplotlib lays out the axes' y ticks and labels once more
    to see whether their offset text (or x ticks on top) reaches the title, and lifts the
    title above it. Where nothing but that offset text can be in the way (x ticks and label
    below, no twin, child or aligned axes), the titles are left at their place (where the
    search leaves them when nothing is in the way); :func:`_titles_in_the_way` then tells,
    from the draw, where the search would have lifted them. Returns the axes changed.
    """
    fixed = []
    for ax in fig.axes:
        titles = (ax.title, ax._left_title, ax._right_title)
        if (getattr(ax, "_autotitlepos", None) is not True
                or not any(t.get_text() for t in titles) or ax.child_axes
                or len(ax._twinned_axes.get_siblings(ax)) > 1
                or len(ax.get_figure(root=False)._align_label_groups["title"]
                       .get_siblings(ax)) > 1
                or ax.xaxis.get_ticks_position() in ("top", "unknown")
                or ax.xaxis.get_label_position() == "top"):
            continue
        ax._autotitlepos = False
        fixed.append(ax)
    return fixed


def _titles_in_the_way(axes, renderer) -> list:
    """Return the axes of ``axes`` (titles fixed) whose titles matplotlib would have lifted.

    Its test, on the texts as drawn: a title lower than the top of the axes, or one that the
    y axis' offset text touches.
    """
    from matplotlib.transforms import Bbox

    lifted = []
    for ax in axes:
        top = ax.get_window_extent().ymax
        offset = ax.yaxis.offsetText
        for title in (ax.title, ax._left_title, ax._right_title):
            if not title.get_text():
                continue
            box = title.get_window_extent(renderer)
            if box.ymin < top or (offset.get_visible() and offset.get_text() and Bbox.intersection(
                    offset.get_window_extent(renderer), box) is not None):
                lifted.append(ax)
                break
    return lifted


def _draw_fitted(fig, canvas) -> None:
    """Draw ``fig`` on the Agg ``canvas``; with a :class:`MarginLayout`, until its margins fit.

    After each draw the text drawn is checked against the margins (:func:`fit_margins`);
    margins too narrow are widened and the figure drawn again (at most ``_MAX_FITS`` draws).
    The titles are placed without matplotlib's search (:func:`_fix_titles`) unless the draw
    shows that it would have lifted them: then they are searched for and drawn again.
    """
    from ._layout import _MAX_FITS, MarginLayout, TextRecorder, fit_margins

    margins = isinstance(fig.get_layout_engine(), MarginLayout)
    fixed = _fix_titles(fig)
    fits = 0
    try:
        while True:
            renderer = canvas.get_renderer()
            with TextRecorder(renderer) as texts:
                canvas.draw()
            lifted = _titles_in_the_way(fixed, renderer)
            for ax in lifted:
                ax._autotitlepos = True
                fixed.remove(ax)
            fits += 1
            fitted = not margins or fit_margins(fig, texts, renderer)
            if (fitted or fits >= _MAX_FITS) and not lifted:
                return
    finally:
        for ax in fixed:
            ax._autotitlepos = True


def fit_layout(fig, *, dpi: float = 120.0) -> None:
    """Fit the margins of ``fig``'s margin layout to its text as drawn at ``dpi``.

    A figure laid out by :class:`~piezostage.plotting._layout.MarginLayout` (every ``plot_*``
    figure) is drawn on an Agg canvas (not encoded) until its margins fit the text drawn
    (:func:`~piezostage.plotting._layout.fit_margins`); the engine keeps the fitted margins. Any
    other figure is left as it is.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Changed in place (its layout engine's margins).
    dpi : float
        The resolution the figure will be drawn at, dots per inch (text sizes in pixels).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from ._layout import MarginLayout

    if not isinstance(fig.get_layout_engine(), MarginLayout):
        return
    old_canvas, old_dpi = fig.canvas, fig.dpi
    canvas = FigureCanvasAgg(fig)
    fig.dpi = dpi
    decimated = _decimate_for_best_legends(fig)  # the "best" search on every draw: short lines
    try:
        _draw_fitted(fig, canvas)
    finally:
        for line, x, y in decimated:
            line.set_data(x, y)
        fig.dpi = old_dpi
        fig.set_canvas(old_canvas)


# the savefig options the one-draw PNG path honours (any other goes through savefig)
_FAST_PNG_OPTIONS = frozenset({"dpi", "metadata", "pil_kwargs"})


def _savefig_defaults() -> bool:
    """Whether rcParams leave ``savefig`` drawing the figure as it is (colours, box)."""
    import matplotlib

    rc = matplotlib.rcParams
    return (rc["savefig.facecolor"] == "auto" and rc["savefig.edgecolor"] == "auto"
            and not rc["savefig.transparent"] and rc["savefig.bbox"] is None)


def _draw_png(fig, *, dpi: float, metadata=None, pil_kwargs=None, decimated=()) -> bytes:
    """Lay ``fig`` out and draw it once on an Agg canvas at ``dpi``, encoded as PNG.

    ``savefig`` with a layout engine draws a figure twice (a pass without output for the
    layout, then the drawing): here the layout engine runs inside the one draw, as at any
    ``canvas.draw()``. With ``decimated`` lines (``(line, x, y)``: shortened for the
    ``loc="best"`` search, see :func:`_place_best_legends`) the layout is computed first, on
    them, and frozen; the lines are given back their data before the drawing. The layout
    drawn is kept (:func:`_freeze_layout`) for a further format. The pixels are those of
    ``savefig(format="png", dpi=dpi)``; the figure's own dpi and canvas are restored.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from ._layout import MarginLayout

    old_canvas, old_dpi = fig.canvas, fig.dpi
    canvas = old_canvas if isinstance(old_canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    fig.dpi = dpi
    try:
        if decimated:
            try:
                engine = fig.get_layout_engine()
                if engine is not None:
                    engine.execute(fig)
                if isinstance(engine, MarginLayout):  # the margins may still widen
                    _freeze_legends(fig)  # while the lines are short
                else:
                    _freeze_layout(fig)  # while the lines are short: searched once more
            finally:
                for line, x, y in decimated:
                    line.set_data(x, y)
        _draw_fitted(fig, canvas)
        if fig.get_layout_engine() is not None:  # not frozen before the draw
            _freeze_layout(fig, drawn=True)
        png = _encode_png(canvas.buffer_rgba(), dpi=dpi, metadata=metadata,
                          pil_kwargs=pil_kwargs)
    finally:
        fig.dpi = old_dpi
        if canvas is not old_canvas:
            fig.set_canvas(old_canvas)
    return png


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    """Return a PNG chunk: length, tag, data and CRC."""
    import struct
    import zlib

    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def _png_text(key: str, value: str) -> bytes:
    """Return a tEXt chunk, or an iTXt chunk (UTF-8) for text Latin-1 cannot hold (as PIL)."""
    try:
        return _png_chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1"))
    except UnicodeError:
        return _png_chunk(b"iTXt", key.encode("latin-1", "replace") + b"\0\0\0\0\0"
                          + value.encode("utf-8"))


def _encode_png(rgba, *, dpi: float, metadata=None, pil_kwargs=None) -> bytes:
    """Encode an Agg canvas' RGBA buffer as PNG, as ``savefig`` would, only faster.

    An opaque image (every alpha 255: the figure's default white face) is written as RGB
    (the same pixels, a quarter fewer bytes to compress). The rows are written unfiltered
    (PNG filter 0) at zlib level :data:`_PNG_COMPRESS_LEVEL`: PIL tries the five PNG filters
    on every row, which takes twice the time of the compression itself and, for the flat
    areas and thin lines of a plot, gives files no smaller (the report's 17 quick figures:
    0.13 s against 0.32 s of CPU, 3 % smaller). ``pil_kwargs`` (e.g.
    ``{"compress_level": 9}``) hand the encoding to PIL with those options. The metadata
    are ``savefig``'s (the Software key, and ``metadata``) and the resolution ``dpi``.
    """
    import io
    import struct
    import zlib

    import matplotlib
    import numpy as np
    from PIL import Image

    arr = np.ascontiguousarray(rgba)
    h, w = arr.shape[:2]
    opaque = bool(arr.view("<u4").min() >= 0xFF000000)  # every alpha 255 (the high byte)
    img = Image.frombuffer("RGBA", (w, h), arr, "raw", "RGBA", 0, 1)
    if opaque:
        img = img.convert("RGB")
    meta = {"Software": f"Matplotlib version{matplotlib.__version__}, "
                        "https://matplotlib.org/", **(metadata or {})}
    if pil_kwargs:
        from PIL import PngImagePlugin

        kwargs = {"compress_level": _PNG_COMPRESS_LEVEL, **pil_kwargs}
        if "pnginfo" not in kwargs:
            info = PngImagePlugin.PngInfo()
            for key, value in meta.items():
                if value is not None:
                    info.add_text(key, value)
            kwargs["pnginfo"] = info
        buf = io.BytesIO()
        img.save(buf, format="png", dpi=(dpi, dpi), **kwargs)
        return buf.getvalue()
    channels = 3 if opaque else 4
    rows = np.empty((h, 1 + w * channels), np.uint8)
    rows[:, 0] = 0  # filter type None
    rows[:, 1:] = np.frombuffer(img.tobytes(), np.uint8).reshape(h, w * channels)
    per_metre = int(dpi / 0.0254 + 0.5)
    return b"".join((
        b"\x89PNG\r\n\x1a\n",
        _png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2 if opaque else 6, 0, 0, 0)),
        *(_png_text(key, value) for key, value in meta.items() if value is not None),
        _png_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
        _png_chunk(b"IDAT", zlib.compress(rows, _PNG_COMPRESS_LEVEL)),
        _png_chunk(b"IEND", b""),
    ))


def render_figure(fig, formats=("png", "svg"), **kwargs) -> dict[str, bytes]:
    """Render ``fig`` to each format, laying it out once.

    The first format lays it out (with ``loc="best"`` legends placed on decimated lines, see
    :func:`_place_best_legends`), the others reuse that layout. A raster format first draws
    the long lines as their envelope per pixel column (:func:`envelope_lines`: the same
    pixels); a vector format after it gets the full data back. A first PNG is laid out and
    drawn in one pass (``savefig`` makes two); SVG carries no date.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to render.
    formats : sequence of {"png", "svg", "pdf"}
        The formats, in the order rendered.
    **kwargs
        Passed to ``Figure.savefig`` (e.g. ``dpi``; ``pil_kwargs={"compress_level": 9}``
        for a smaller PNG, encoded by PIL: slower).

    Returns
    -------
    dict of str to bytes
        The file contents per format.
    """
    import io

    kwargs.setdefault("dpi", 120)
    # raster formats draw the long lines' min/max envelope per pixel column (the same pixels);
    # vector formats get the full data back
    thinned = (envelope_lines(fig, dpi=float(kwargs["dpi"]))
               if formats and formats[0] in _RASTER else [])
    out = {}
    fast = (bool(formats) and formats[0] == "png" and set(kwargs) <= _FAST_PNG_OPTIONS
            and _savefig_defaults())
    if fast:
        out["png"] = _draw_png(fig, dpi=float(kwargs["dpi"]), metadata=kwargs.get("metadata"),
                               pil_kwargs=kwargs.get("pil_kwargs"),
                               decimated=_decimate_for_best_legends(fig))
        placed = True
    else:
        fit_layout(fig, dpi=float(kwargs["dpi"]))
        placed = _place_best_legends(fig)
    for i, fmt in enumerate(formats):
        if fast and i == 0:
            continue
        if fmt not in _RASTER and thinned:
            for line, x, y in thinned:
                line.set_data(x, y)
            thinned = []
        kw = dict(kwargs)
        if fmt == "svg":
            kw.setdefault("metadata", {"Date": None})
        elif fmt != "png":
            kw.pop("pil_kwargs", None)
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, **kw)
        out[fmt] = buf.getvalue()
        if i == 0 and not placed:
            _freeze_layout(fig)
    return out

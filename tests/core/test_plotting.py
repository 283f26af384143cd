"""Plotting package: the public list of figures and the user's matplotlib backend."""

import importlib
import inspect
import pkgutil

import matplotlib
import pytest

import piezostage.plotting as plotting
from piezostage.plotting._layout import text_layout_problems


def test_all_lists_every_plot_function():
    # every plot_* function defined in a plotting module is public through the package
    found = set()
    for info in pkgutil.iter_modules(plotting.__path__):
        mod = importlib.import_module(f"piezostage.plotting.{info.name}")
        found |= {n for n, f in vars(mod).items()
                  if n.startswith("plot_") and inspect.isfunction(f) and f.__module__ == mod.__name__}
    assert len(found) >= 15  # the figures of issue 15's review: 15 plot functions at least
    assert found <= set(plotting.__all__)
    assert all(callable(getattr(plotting, n)) for n in plotting.__all__)


def test_new_figure_leaves_the_backend_alone(tmp_path):
    from piezostage.plotting._common import new_figure

    raw = dict.__getitem__(matplotlib.rcParams, "backend")  # without resolving "auto"
    try:
        matplotlib.use("template")  # a user's choice that must survive
        fig = new_figure(figsize=(2, 2))
        fig.subplots().plot([0, 1], [0, 1])
        assert dict.__getitem__(matplotlib.rcParams, "backend") == "template"
        out = plotting.save_figure(fig, tmp_path / "a.png")
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # drawn by its own Agg canvas
    finally:
        dict.__setitem__(matplotlib.rcParams, "backend", raw)


def _noisy_figure(n=100_000, *, seed=0):
    import numpy as np

    from piezostage.plotting._common import new_figure

    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 5.0, n)
    y = np.sin(2 * np.pi * t) + 0.05 * rng.standard_normal(n)
    fig = new_figure(figsize=(8, 3), layout="constrained")
    ax = fig.subplots()
    ax.plot(t, y, lw=0.8, label="noisy")
    ax.plot(y[:2000], t[:2000], lw=0.8, label="loop")  # x goes back: left whole
    ax.plot(t[::50], y[::50], "o", ms=1, label="markers")  # markers: left whole
    ax.legend()
    return fig


def _pixels(png: bytes):
    import io

    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)


def test_envelope_lines_keep_the_pixels():
    import io
    import pickle

    import numpy as np

    fig = _noisy_figure()
    full = pickle.loads(pickle.dumps(fig))
    buf = io.BytesIO()
    full.savefig(buf, format="png", dpi=120)  # every point drawn: the truth
    thin = pickle.loads(pickle.dumps(fig))
    saved = plotting.envelope_lines(thin, dpi=120)
    assert [ln.get_label() for ln, _, _ in saved] == ["noisy"]
    line, x, y = saved[0]
    xs, ys = line.get_data()
    columns = 2 * 8 * 120
    assert len(xs) <= 4 * (columns + 2) < len(x) / 10
    assert ys.min() == y.min() and ys.max() == y.max()  # the extremes are kept
    assert np.all(np.diff(xs) >= 0)
    a = _pixels(buf.getvalue())
    b = _pixels(plotting.render_figure(thin, ("png",))["png"])
    assert a.shape == b.shape
    # antialiased joins differ by a fraction of a pixel: fewer than 0.5 % of the pixels
    # differ by more than a quarter of the grey range
    assert np.mean(np.abs(a - b) > 64) < 0.005


def test_render_figure_gives_svg_the_full_data():
    fig = _noisy_figure(20_000)
    out = plotting.render_figure(fig, ("png", "svg"))
    line = fig.axes[0].get_lines()[0]
    assert len(line.get_xdata()) == 20_000  # restored for the vector format
    assert out["png"][:8] == b"\x89PNG\r\n\x1a\n" and b"<svg" in out["svg"][:500]


@pytest.mark.parametrize("legend", ["best", "upper right"])
def test_render_figure_draws_the_pixels_of_savefig(legend):
    import io
    import pickle

    import numpy as np

    # the PNG is laid out and drawn in one pass: the truth is savefig's two passes, at the
    # same dpi, of the same figure with its lines thinned the same way (envelope_lines keeps
    # the pixels, tested above); a legend placed "best" is searched on decimated lines
    fig = _noisy_figure(20_000)
    fig.axes[0].legend(loc=legend)
    fig.axes[0].set_title("a title")
    truth = pickle.loads(pickle.dumps(fig))
    plotting.envelope_lines(truth, dpi=120)
    buf = io.BytesIO()
    truth.savefig(buf, format="png", dpi=120)
    dpi = fig.dpi
    got = plotting.render_figure(fig, ("png",))["png"]
    assert fig.dpi == dpi  # the figure's own dpi given back
    a, b = _pixels(buf.getvalue()), _pixels(got)
    assert a.shape == b.shape == (3 * 120, 8 * 120)
    assert np.array_equal(a, b)  # exactly: same layout, same drawing
    # a further format reuses the layout: no layout engine left to run again
    assert fig.get_layout_engine() is None


@pytest.mark.parametrize("case", ["clear", "offset text", "ticks on top"])
def test_render_figure_places_titles_as_savefig(case):
    import io
    import pickle

    import numpy as np

    from piezostage.plotting._common import margin_layout, new_figure

    # titles are drawn without matplotlib's search for decorations in their way unless the
    # draw shows one there (the y offset text under a left title, x ticks on top): the
    # truth is savefig's auto-placed titles, with margins wide enough for every case
    fig = new_figure(figsize=(4, 3), layout=margin_layout(left=1.0, bottom=0.7, top=0.8))
    ax = fig.subplots()
    ax.plot(np.arange(5), (1e6 if case == "offset text" else 0) + np.arange(5))
    ax.set_title("left title", loc="left")
    ax.set_title("right", loc="right")
    if case == "ticks on top":
        ax.xaxis.tick_top()
    truth = pickle.loads(pickle.dumps(fig))
    buf = io.BytesIO()
    truth.savefig(buf, format="png", dpi=120)
    lifted = truth.axes[0]._left_title.get_position()[1] > 1.0
    assert lifted == (case != "clear")  # the cases are what they say
    assert np.array_equal(_pixels(plotting.render_figure(fig, ("png",))["png"]),
                          _pixels(buf.getvalue()))
    assert fig.axes[0]._autotitlepos  # the figure's own setting given back


@pytest.mark.parametrize("face", ["white", "none"])
def test_render_figure_png_is_the_canvas_with_savefig_metadata(face):
    import io

    import numpy as np
    from PIL import Image

    from piezostage.plotting._common import new_figure

    # the PNG written without PIL: decoded by PIL, the canvas' pixels exactly (RGB when
    # opaque, RGBA with a transparent face), savefig's resolution and text, Latin-1 or not
    fig = new_figure(figsize=(2, 1.5), facecolor=face)
    fig.subplots().plot([0, 1, 3], [0, 2, 1])
    meta = {"Title": "caf\u00e9", "Author": "\u03bc-stage", "Description": None}
    png = plotting.render_figure(fig, ("png",), dpi=100, metadata=meta)["png"]
    img = Image.open(io.BytesIO(png))
    img.load()
    assert img.mode == ("RGB" if face == "white" else "RGBA")
    assert img.size == (200, 150)
    assert np.allclose(img.info["dpi"], 100, atol=0.01)
    assert img.text["Title"] == "caf\u00e9" and img.text["Author"] == "\u03bc-stage"
    assert img.text["Software"].startswith("Matplotlib version")
    assert "Description" not in img.text
    canvas = np.asarray(fig.canvas.buffer_rgba())  # the draw at 100 dpi, kept by the canvas
    assert np.array_equal(np.asarray(img), canvas[..., :len(img.mode)])
    # pil_kwargs hand the encoding to PIL: the same pixels
    via_pil = plotting.render_figure(fig, ("png",), dpi=100, pil_kwargs={"compress_level": 9})
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(via_pil["png"]))), np.asarray(img))


@pytest.mark.parametrize("fork", [True, False])
def test_figure_pool_gives_every_figure_in_order(fork):
    import sys

    import numpy as np

    if fork and not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")
    figs = [_noisy_figure(5_000, seed=s) for s in range(4)]
    here = [_pixels(plotting.render_figure(_noisy_figure(5_000, seed=s), ("png",))["png"])
            for s in range(4)]
    # another process renders the first ones; this process takes back those not started
    with plotting.FigurePool(1, ("png",), fork=fork) as pool:
        for i, fig in enumerate(figs):
            pool.submit(f"f{i}", fig)
        got = list(pool.results())
    assert [n for n, _ in got] == ["f0", "f1", "f2", "f3"]
    for (_, data), ref in zip(got, here, strict=True):
        assert np.array_equal(_pixels(data["png"]), ref)  # the same pixels in any process


def test_figure_pool_poll_gives_the_waiting_figures_to_a_new_child():
    import sys
    import time

    import numpy as np

    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")
    here = [_pixels(plotting.render_figure(_noisy_figure(3_000, seed=s), ("png",))["png"])
            for s in range(2)]
    with plotting.FigurePool(1, ("png",), fork=True) as pool:
        pool.submit("f0", _noisy_figure(3_000, seed=0))  # a child takes it
        pool.submit("f1", _noisy_figure(3_000, seed=1))  # waits: the child is busy
        assert pool._next == 1
        for _ in range(3000):  # until the first child is done (at most 30 s; not a timing)
            pool.poll()
            if pool._next == 2:
                break
            time.sleep(0.01)
        assert pool._next == 2  # a second child took f1 without another submit
        got = list(pool.results())
    assert [n for n, _ in got] == ["f0", "f1"]
    for (_, data), ref in zip(got, here, strict=True):
        assert np.array_equal(_pixels(data["png"]), ref)


def test_figure_pool_reads_an_identical_figure_back(tmp_path, monkeypatch):
    import pickle

    import piezostage.plotting._pool as pool_mod

    calls = []
    real = pool_mod.render_figure

    def counting(fig, *args, **kwargs):
        calls.append(fig)
        return real(fig, *args, **kwargs)

    monkeypatch.setattr(pool_mod, "render_figure", counting)

    def run(fig, salt="a"):
        with plotting.FigurePool(0, ("png",)) as pool:
            pool.use_cache(tmp_path, salt=salt)
            pool.submit("f", fig)
            return dict(pool.results())["f"]["png"]

    first = run(_noisy_figure(3_000, seed=1))
    assert run(_noisy_figure(3_000, seed=1)) == first  # rebuilt the same: read back
    assert len(calls) == 1
    fig = _noisy_figure(3_000, seed=1)
    copy = pickle.loads(pickle.dumps(fig))  # an unpickled figure (its canvas is another)
    pickle.dumps(fig)  # a pickling advances the callback registries' id counters
    assert run(copy) == first
    assert len(calls) == 2
    assert run(pickle.loads(pickle.dumps(fig))) == first  # the same as the first copy
    assert len(calls) == 2
    run(_noisy_figure(3_000, seed=2))  # other data: drawn
    run(_noisy_figure(3_000, seed=1), salt="b")  # other code: drawn
    assert len(calls) == 4
    for entry in tmp_path.iterdir():
        entry.write_bytes(b"corrupt")
    assert run(_noisy_figure(3_000, seed=1)) == first  # an unreadable entry is drawn again
    assert len(calls) == 5


def test_figure_pool_renders_here_when_it_cannot_fork(monkeypatch):
    import os
    import sys

    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")

    def no_fork():
        raise OSError("no process")

    monkeypatch.setattr(os, "fork", no_fork)
    with plotting.FigurePool(1, ("png",), fork=True) as pool:
        for i in range(3):
            pool.submit(f"f{i}", _noisy_figure(2_000, seed=i))
        got = list(pool.results())
    assert [n for n, _ in got] == ["f0", "f1", "f2"]
    assert all(d["png"][:8] == b"\x89PNG\r\n\x1a\n" for _, d in got)


def test_figure_pool_renders_with_the_older_objects_frozen(monkeypatch):
    import gc

    from piezostage._gc import older_objects_frozen
    from piezostage.plotting import _pool
    from piezostage.plotting._common import new_figure

    # the garbage collector leaves the caller's objects alone while a figure is drawn, and
    # gets them back after (an outer freeze, a forked child's, is left as it is)
    during = []
    render = _pool.render_figure
    monkeypatch.setattr(_pool, "render_figure",
                        lambda *a, **k: during.append(gc.get_freeze_count()) or render(*a, **k))
    fig = new_figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [1, 0])
    assert gc.get_freeze_count() == 0
    with plotting.FigurePool(0, ("png",)) as pool:
        pool.submit("a", fig)
    assert during[0] > 0 and gc.get_freeze_count() == 0
    seen = []
    with older_objects_frozen():
        seen.append(gc.get_freeze_count())
        with plotting.FigurePool(0, ("png",)) as pool:
            pool.submit("a", fig)
            assert [name for name, _ in pool.results()] == ["a"]
        seen.append(gc.get_freeze_count())
    assert seen[0] > 0 and seen[1] > 0  # the inner render kept the outer freeze
    assert gc.get_freeze_count() == 0


def test_figure_pool_rejects_bad_workers():
    from piezostage import ParameterError

    with pytest.raises(ParameterError, match="workers"):
        plotting.FigurePool(-1)


def check_text_layout(fig):
    problems = text_layout_problems(fig, dpi=120)
    assert not problems, problems


def test_margin_layout_widens_margins_too_narrow_for_the_text():
    import numpy as np

    from piezostage.plotting._common import margin_layout, new_figure

    # no margins at all, long tick labels, titles and labels on a 2x2 grid: the fit widens
    # every margin the text needs and the figure's text then lies inside it, clear of the
    # neighbours
    fig = new_figure(figsize=(6, 4), layout=margin_layout(left=0, right=0, bottom=0, top=0,
                                                           wspace=0, hspace=0))
    for k, ax in enumerate(fig.subplots(2, 2).ravel()):
        ax.plot(np.arange(5), 1e4 * (k + 1) + np.arange(5))
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.set(title=f"panel {k}", xlabel="time [s]", ylabel="value [m]")
    assert text_layout_problems(fig)  # the check sees the clipped, overlapping text
    plotting.fit_layout(fig)
    got = fig.get_layout_engine().get()
    assert all(got[k] > 0 for k in ("left", "bottom", "top", "wspace", "hspace"))
    check_text_layout(fig)


def test_margin_layout_that_fits_draws_once(monkeypatch):
    import numpy as np

    from piezostage.plotting import _layout
    from piezostage.plotting._common import margin_layout, new_figure

    fig = new_figure(figsize=(6, 4), layout=margin_layout(left=1.0, bottom=0.8, top=0.5))
    ax = fig.subplots()
    ax.plot(np.arange(5))
    ax.set(title="t", xlabel="x [s]", ylabel="y [m]")
    calls = []
    fit = _layout.fit_margins
    monkeypatch.setattr(_layout, "fit_margins", lambda *a: calls.append(1) or fit(*a))
    before = fig.get_layout_engine().get()
    plotting.render_figure(fig, ("png",))
    assert calls == [1]  # one draw: the margins given fitted
    check_text_layout(fig)
    assert before["left"] == 1.0


def test_margin_layout_rejects_bad_margins():
    from piezostage._errors import ParameterError
    from piezostage.plotting._common import margin_layout

    with pytest.raises(ParameterError, match="left"):
        margin_layout(left=-0.1)
    with pytest.raises(ParameterError, match="margin"):
        margin_layout(middle=0.1)

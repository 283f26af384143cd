"""Plotting package: the public list of figures and the user's matplotlib backend."""

import importlib
import inspect
import pkgutil

import matplotlib

import piezostage.plotting as plotting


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

"""Figures, kept apart from the computations; matplotlib is imported only when a plot is made.

Each ``plot_*`` function takes a result object and returns a :class:`matplotlib.figure.Figure`
drawn on its own non-interactive canvas (``matplotlib.use`` is never called, so the user's
backend is untouched); :func:`save_figure` writes it atomically.

Examples
--------
>>> from piezostage.design import analyze_bridge
>>> from piezostage.plotting import plot_load_line
>>> fig = plot_load_line(analyze_bridge())
>>> type(fig).__name__, fig.canvas.get_default_filetype()
('Figure', 'png')
"""

from . import _control
from ._common import save_figure
from ._control import *  # noqa: F403  (plot_tracking, plot_zpetc_bode: see _control.__all__)
from ._design import plot_convergence, plot_hinge_models, plot_load_line
from ._fem import (
    plot_fem_comparison,
    plot_fem_convergence,
    plot_fem_frf,
    plot_fem_modes,
    plot_fem_static,
)
from ._identification import (
    plot_bode,
    plot_bouc_wen_identification,
    plot_feedforward,
    plot_validation,
)
from ._stage import plot_demo

__all__ = [
    "plot_bode",
    "plot_bouc_wen_identification",
    "plot_convergence",
    "plot_demo",
    "plot_feedforward",
    "plot_fem_comparison",
    "plot_fem_convergence",
    "plot_fem_frf",
    "plot_fem_modes",
    "plot_fem_static",
    "plot_hinge_models",
    "plot_load_line",
    "plot_validation",
    "save_figure",
    *_control.__all__,  # the control figures' module is maintained with the control package
]

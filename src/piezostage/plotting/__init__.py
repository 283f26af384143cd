"""Figures, kept apart from the computations; matplotlib is imported only when a plot is made.

Each ``plot_*`` function takes a result object and returns a :class:`matplotlib.figure.Figure`
drawn on its own non-interactive canvas (``matplotlib.use`` is never called, so the user's
backend is untouched); :func:`save_figure` writes it atomically.

The figures are laid out with fixed margins in inches, chosen per figure type for its labels
(no constrained-layout solver). :func:`save_figure` and :func:`render_figure` check them
against the text as drawn and widen those too narrow; a figure saved with its own
``fig.savefig`` or shown in a notebook keeps the chosen margins, so call :func:`fit_layout`
first when its labels are longer than usual (long tick labels in other units, say).

Examples
--------
>>> from piezostage.design import analyze_bridge
>>> from piezostage.plotting import plot_load_line
>>> fig = plot_load_line(analyze_bridge())
>>> type(fig).__name__, fig.canvas.get_default_filetype()
('Figure', 'png')
"""

from . import _control, _design, _fem, _identification, _stage
from ._common import envelope_lines as envelope_lines
from ._common import fit_layout as fit_layout
from ._common import render_figure as render_figure
from ._common import save_figure as save_figure
from ._control import *  # noqa: F403
from ._design import *  # noqa: F403
from ._fem import *  # noqa: F403
from ._identification import *  # noqa: F403
from ._pool import FigurePool as FigurePool
from ._stage import *  # noqa: F403

# every plot function of every module (their own __all__ lists them, so a module that gains a
# figure exports it here without an edit): plot_bode, plot_bouc_wen_identification,
# plot_convergence, plot_demo, plot_feedforward, plot_fem_comparison, plot_fem_convergence,
# plot_fem_frf, plot_fem_modes, plot_fem_static, plot_hinge_models, plot_load_line,
# plot_tracking, plot_validation, plot_zpetc_bode, ...
__all__ = sorted({"FigurePool", "envelope_lines", "fit_layout", "render_figure", "save_figure", *_control.__all__, *_design.__all__, *_fem.__all__,
                  *_identification.__all__, *_stage.__all__})

"""Figures, kept apart from the computations; matplotlib is imported only when a plot is made.

Each function takes a result object and returns a matplotlib ``Figure``; :func:`save_figure`
writes it atomically.
"""

from ._common import render_figure, save_figure
from ._control import *  # noqa: F403  (plot_tracking, plot_zpetc_bode: see _control.__all__)
from ._design import plot_convergence as plot_convergence
from ._design import plot_hinge_models as plot_hinge_models
from ._design import plot_load_line as plot_load_line
from ._fem import *  # noqa: F403  (plot_fem_*: see _fem.__all__)
from ._identification import *  # noqa: F403  (plot_bode, ...: see _identification.__all__)
from ._stage import plot_demo

__all__ = ["plot_demo", "render_figure", "save_figure"]

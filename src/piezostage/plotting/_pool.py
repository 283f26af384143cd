"""Figures rendered in a worker process while the caller computes (``piezostage reproduce``)."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from collections.abc import Iterator, Sequence

from .._errors import ParameterError
from ._common import _RASTER, envelope_lines, render_figure

__all__ = ["FigurePool"]


def _warm_up() -> None:
    """Import matplotlib and draw a small figure with a log axis and a legend.

    The worker's one-time costs (imports, fonts, the mathtext parser of log tick labels),
    paid while the caller is still importing or computing.
    """
    from ._common import new_figure

    fig = new_figure(figsize=(2, 2), layout="constrained")
    ax = fig.subplots()
    ax.semilogy([1, 2, 3], [1, 10, 100], label="a")
    ax.legend()
    render_figure(fig, ("png",))


class FigurePool:
    """Render figures to bytes, in ``workers`` spawned processes or here.

    The workers start (and import matplotlib) when the pool is made, so a caller that makes it
    first overlaps those imports with its own. Figures are rendered in the order submitted;
    :meth:`results` renders here, newest first, those no worker has started, so that this
    process shares the last figures with the worker instead of waiting for it.

    Parameters
    ----------
    workers : int
        Worker processes, >= 0 (0: each figure is rendered here when submitted). Workers are
        spawned: a script making a pool with workers needs the
        ``if __name__ == "__main__":`` guard.
    formats : sequence of str
        The formats of :func:`~piezostage.plotting.render_figure`, in order (``("png",)``:
        the long lines are thinned to their envelope before they are sent, see
        :func:`~piezostage.plotting.envelope_lines`).
    dpi : float
        Resolution of the raster formats, dots per inch.

    Examples
    --------
    >>> from piezostage.plotting import FigurePool, plot_hinge_models
    >>> with FigurePool(0, ("png",)) as pool:
    ...     pool.submit("hinges", plot_hinge_models([0.1, 0.2], {"a": [0.01, 0.02]}))
    ...     [(name, sorted(data)) for name, data in pool.results()]
    [('hinges', ['png'])]
    """

    def __init__(self, workers: int, formats: Sequence[str] = ("png", "svg"), *,
                 dpi: float = 120.0) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
            raise ParameterError("workers", workers, "an integer >= 0")
        self.workers = workers
        self.formats = tuple(formats)
        if not self.formats:
            raise ParameterError("formats", formats, "one format at least (png, svg, pdf)")
        self.dpi = float(dpi)
        self._jobs: list[tuple[str, object, concurrent.futures.Future | None, dict | None]] = []
        self._pool = None
        if workers > 0:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
            self._pool.submit(_warm_up)

    def submit(self, name: str, fig) -> None:
        """Queue ``fig`` (rendered here at once without workers).

        Parameters
        ----------
        name : str
            The figure's name, given back by :meth:`results`.
        fig : matplotlib.figure.Figure
            The figure; with workers and raster formats only, its long lines are thinned here
            first (fewer bytes to send; the same pixels).
        """
        if self._pool is None:
            self._jobs.append((name, fig, None, render_figure(fig, self.formats, dpi=self.dpi)))
            return
        if all(f in _RASTER for f in self.formats):
            envelope_lines(fig, dpi=self.dpi)
        fut = self._pool.submit(render_figure, fig, self.formats, dpi=self.dpi)
        self._jobs.append((name, fig, fut, None))

    def results(self) -> Iterator[tuple[str, dict[str, bytes]]]:
        """Yield ``(name, {format: bytes})`` of every figure submitted, in order.

        First renders here, newest first, the figures no worker has started (a worker takes
        the oldest ones; once one is taken, every earlier one is too).

        Yields
        ------
        name : str
        data : dict of str to bytes
        """
        jobs = self._jobs
        for i in range(len(jobs) - 1, -1, -1):
            name, fig, fut, data = jobs[i]
            if fut is None or data is not None:
                continue
            if not fut.cancel():
                break
            jobs[i] = (name, fig, None, render_figure(fig, self.formats, dpi=self.dpi))
        for name, _fig, fut, data in jobs:
            yield name, data if fut is None else fut.result()

    def close(self) -> None:
        """Stop the workers (waiting for the figures they are rendering)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> FigurePool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

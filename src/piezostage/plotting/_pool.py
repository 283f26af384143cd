"""Figures rendered in other processes while the caller computes (``piezostage reproduce``)."""

from __future__ import annotations

import concurrent.futures
import hashlib
import io
import multiprocessing
import os
import pickle
import shutil
import signal
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from .._atomic import pickled, stage_in_child
from .._errors import ParameterError
from .._fork import fork
from .._gc import older_objects_frozen
from ._common import _RASTER, envelope_lines, render_figure

__all__ = ["FigurePool"]


def _warm_up() -> None:
    """Draw a small figure with a log axis and a legend.

    The one-time costs of a process's first figure (imports, fonts, the mathtext parser of
    log tick labels), paid once: by a spawned worker while the caller still imports or
    computes, or by the caller before it forks (its children inherit them).
    """
    from ._common import margin_layout, new_figure

    fig = new_figure(figsize=(2, 2), layout=margin_layout())
    ax = fig.subplots()
    ax.semilogy([1, 2, 3], [1, 10, 100], label="a")
    ax.set_xlabel("x [s]")
    ax.legend()
    render_figure(fig, ("png",))


def _figure_key(fig, formats: tuple[str, ...], dpi: float, salt: str) -> str:
    """Return a digest of everything a rendering of ``fig`` depends on.

    The figure's whole state (pickled; the transforms' back-references to their parents,
    keyed by memory address, and the callback registries' id counters left out), the formats, the dpi, matplotlib's version and
    rcParams, and ``salt`` (the caller's code).
    """
    import matplotlib
    from matplotlib.cbook import CallbackRegistry
    from matplotlib.transforms import TransformNode

    class _KeyPickler(pickle.Pickler):
        def reducer_override(self, obj):
            if isinstance(obj, TransformNode):
                state = dict(obj.__getstate__())
                state.pop("_parents", None)  # {id(parent): parent}: addresses differ per run
                return type(obj), (), state
            if isinstance(obj, CallbackRegistry):
                state = dict(obj.__getstate__())
                state.pop("_cid_gen", None)  # the next callback id: advances at each pickling
                return type(obj), (), state
            return NotImplemented

    buf = io.BytesIO()
    _KeyPickler(buf, protocol=5).dump(fig)
    h = hashlib.sha256(buf.getvalue())
    h.update(repr((formats, dpi, matplotlib.__version__, sorted(matplotlib.rcParams.items()),
                   salt)).encode())
    return h.hexdigest()


def _render(fig, formats: tuple[str, ...], dpi: float, cache: tuple[Path, str] | None,
            ) -> dict[str, bytes]:
    """Render ``fig``, or read the bytes of an identical figure rendered before."""
    with older_objects_frozen():
        if cache is None:
            return render_figure(fig, formats, dpi=dpi)
        folder, salt = cache
        return pickled(folder / f"{_figure_key(fig, formats, dpi, salt)[:32]}.pickle",
                       lambda: render_figure(fig, formats, dpi=dpi),
                       valid=lambda data: isinstance(data, dict) and set(data) == set(formats))


def _can_fork() -> bool:
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


class FigurePool:
    """Render figures to bytes, in one other process at a time beside the caller, or here.

    On Linux the figures are rendered in forked children: a child is forked when a figure is
    submitted and no child is rendering, and takes every figure waiting; it inherits them (and
    matplotlib, already imported here), so nothing is pickled to it or imported in it, and it
    writes the bytes to a temporary file. Elsewhere one spawned worker process (started, and
    importing matplotlib, when the pool is made) renders them in order. :meth:`results`
    renders here, newest first, the figures no other process has taken, so that this process
    shares the last figures instead of waiting. With :meth:`use_cache`, a figure identical to
    one rendered before is read back instead.

    Parameters
    ----------
    workers : int
        0: each figure is rendered here when submitted; 1 (or more): in another process (one
        at a time: the rendering shares the machine with the caller's computation). A spawned
        worker needs the ``if __name__ == "__main__":`` guard in a script.
    formats : sequence of str
        The formats of :func:`~piezostage.plotting.render_figure`, in order.
    dpi : float
        Resolution of the raster formats, dots per inch.
    fork : bool, optional
        Fork children (default: on Linux) rather than spawn a worker.

    Examples
    --------
    >>> from piezostage.plotting import FigurePool, plot_hinge_models
    >>> with FigurePool(0, ("png",)) as pool:
    ...     pool.submit("hinges", plot_hinge_models([0.1, 0.2], {"a": [0.01, 0.02]}))
    ...     [(name, sorted(data)) for name, data in pool.results()]
    [('hinges', ['png'])]
    """

    def __init__(self, workers: int, formats: Sequence[str] = ("png", "svg"), *,
                 dpi: float = 120.0, fork: bool | None = None) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
            raise ParameterError("workers", workers, "an integer >= 0")
        self.workers = workers
        self.formats = tuple(formats)
        if not self.formats:
            raise ParameterError("formats", formats, "one format at least (png, svg, pdf)")
        self.dpi = float(dpi)
        self.fork = bool(workers > 0 and (_can_fork() if fork is None else fork))
        # per figure: name, figure, bytes (None until rendered); and who renders it
        self._names: list[str] = []
        self._figs: list[object] = []
        self._data: list[dict[str, bytes] | None] = []
        self._futures: dict[int, concurrent.futures.Future] = {}
        self._next = 0  # the first figure no other process has taken (fork mode)
        self._child: tuple[int, list[int], str] | None = None  # pid, figures, result file
        self._tmp: str | None = None
        self._cache: tuple[Path, str] | None = None
        self._pool = None
        if workers > 0 and not self.fork:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=1, mp_context=multiprocessing.get_context("spawn"))
            self._pool.submit(_warm_up)

    @staticmethod
    def suggested_workers() -> int:
        """Count the other processes worth rendering in on this machine (0 or 1).

        A forked child (Linux) inherits matplotlib and the figures: nothing imported or
        pickled, so it shortens a run on a loaded machine too (``reproduce --quick`` with one
        busy process beside it: 11.4-12.0 s against 13.5-14.7 s rendered in line): one
        whenever there is a second core. A spawned worker (elsewhere) imports matplotlib first:
        one only if a core is idle (the 1-minute load average leaves one).

        Returns
        -------
        int
            For ``workers``.
        """
        cpus = os.cpu_count() or 1
        if cpus < 2:
            return 0
        if _can_fork():
            return 1
        try:
            busy = os.getloadavg()[0]
        except OSError:
            busy = float(cpus)
        return 1 if busy <= cpus - 1 else 0

    # -- fork mode ----------------------------------------------------------------------------

    def _render(self, i: int) -> None:
        self._data[i] = _render(self._figs[i], self.formats, self.dpi, self._cache)

    def _reap(self, *, block: bool) -> bool:
        """Collect the child's figures if it has finished; True when no child is running."""
        if self._child is None:
            return True
        pid, batch, path = self._child
        done, status = os.waitpid(pid, 0 if block else os.WNOHANG)
        if done == 0:
            return False
        self._child = None
        try:
            with open(path, "rb") as fh:
                result = pickle.load(fh)
        except (OSError, EOFError, pickle.UnpicklingError):
            result = f"the figure process ended with status {status} and no figures"
        if isinstance(result, str):
            raise RuntimeError(f"rendering figures {', '.join(self._names[i] for i in batch)} "
                               f"failed: {result}")
        for i, data in zip(batch, result, strict=True):
            self._data[i] = data
        return True

    def _start_child(self, stop: int) -> None:
        """Fork a child rendering the figures ``_next`` to ``stop - 1``."""
        batch = list(range(self._next, stop))
        if not batch:
            return
        if self._tmp is None:
            self._tmp = tempfile.mkdtemp(prefix="piezostage-figures-")
        path = os.path.join(self._tmp, f"{batch[0]}.pickle")
        try:
            pid = fork()
        except OSError:  # no process to be had (memory, limits): rendered here instead
            for i in batch:
                self._render(i)
            self._next = stop
            return
        if pid == 0:  # the child: render, write the bytes, leave without the parent's exit
            code = 0
            try:
                # the figure cache's entries (--reuse) are written here, at once: the parent's
                # held-back renames are not this process's to complete
                stage_in_child(hold=False)
                result: object = [_render(self._figs[i], self.formats, self.dpi, self._cache)
                                  for i in batch]
            except BaseException as exc:  # reported to the parent, which raises
                result, code = f"{type(exc).__name__}: {exc}", 1
            try:
                with open(path + ".tmp", "wb") as fh:
                    pickle.dump(result, fh, protocol=pickle.HIGHEST_PROTOCOL)
                os.replace(path + ".tmp", path)
            finally:
                os._exit(code)
        self._child = (pid, batch, path)
        self._next = stop

    # -- public -------------------------------------------------------------------------------

    def use_cache(self, folder: str | os.PathLike[str] | None, *, salt: str = "") -> None:
        """Keep the rendered bytes in ``folder``, keyed by the figure's whole state.

        A figure identical to one rendered before (same artists and data, formats, dpi,
        matplotlib version and rcParams, and ``salt``) is read back instead of drawn again.

        Parameters
        ----------
        folder : path or None
            The cache folder (created when needed); None: no cache.
        salt : str
            Part of every key: e.g. a digest of the code that builds and renders the figures.
        """
        self._cache = None if folder is None else (Path(folder), str(salt))

    def poll(self) -> None:
        """Give the figures waiting to a new child if the last has finished (fork mode).

        A child takes the figures waiting when it is forked, at a :meth:`submit`; a caller
        that computes long between two calls this now and then so that the other core does
        not wait for the next one. Nothing to do without forked children.
        """
        if self.fork and self._next < len(self._names) and self._reap(block=False):
            self._start_child(len(self._names))

    def submit(self, name: str, fig) -> None:
        """Queue ``fig`` (rendered here at once without workers).

        Parameters
        ----------
        name : str
            The figure's name, given back by :meth:`results`.
        fig : matplotlib.figure.Figure
            The figure. A spawned worker of raster formats only gets it with its long lines
            thinned (:func:`~piezostage.plotting.envelope_lines`: fewer bytes to send).
        """
        i = len(self._names)
        self._names.append(name)
        self._figs.append(fig)
        self._data.append(None)
        if self.workers == 0:
            self._render(i)
        elif self.fork:
            if self._reap(block=False):
                self._start_child(len(self._names))
        else:
            if all(f in _RASTER for f in self.formats):
                envelope_lines(fig, dpi=self.dpi)
            self._futures[i] = self._pool.submit(_render, fig, self.formats, self.dpi,
                                                 self._cache)

    def _finish_fork(self) -> None:
        # this process renders the newest waiting figures; when the child is done and two or
        # more wait, a new child takes the older half
        last = len(self._names)
        while self._next < last:
            if self._reap(block=False) and last - self._next >= 2:
                self._start_child(self._next + (last - self._next) // 2)
                continue
            last -= 1
            self._render(last)
        self._reap(block=True)

    def _finish_spawn(self) -> None:
        for i in sorted(self._futures, reverse=True):
            if not self._futures[i].cancel():
                break  # taken by the worker: so is every earlier one
            del self._futures[i]
            self._render(i)
        for i, fut in self._futures.items():
            self._data[i] = fut.result()
        self._futures.clear()

    def results(self) -> Iterator[tuple[str, dict[str, bytes]]]:
        """Yield ``(name, {format: bytes})`` of every figure submitted, in order.

        First renders here, newest first, the figures no other process has taken.

        Yields
        ------
        name : str
        data : dict of str to bytes
        """
        if self.fork:
            self._finish_fork()
        elif self._pool is not None:
            self._finish_spawn()
        yield from zip(self._names, self._data, strict=True)

    def close(self) -> None:
        """Stop the other processes (a forked child is ended, a worker finishes its figure)."""
        if self._child is not None:
            pid = self._child[0]
            self._child = None
            try:
                os.kill(pid, signal.SIGTERM)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> FigurePool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

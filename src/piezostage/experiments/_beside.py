"""Steps of the report computed in a forked child beside the main process (``reproduce(jobs=2)``).

The child is forked after the imports (it inherits them, the twin and the settings), runs its
steps in order, and sends each section, its outputs and its figures back as soon as the step
is done (pickled, a few ms). The main process runs the other steps meanwhile, waits for an
output of the child only when a step of its own needs it, and renders every figure (its own
and the child's) with its figure pool. The steps are the same functions on the same inputs: the same
numbers as one process computing them in order (``results.json`` byte for byte, tested).
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import select
import shutil
import signal
import sys
import tempfile
import traceback
from collections.abc import Callable, Collection, Sequence
from typing import Any

from .._atomic import adopt_staged, stage_in_child
from .._fork import fork
from ._reproduce import _HAND_OVER, Context, Section, Step

__all__ = ["BesideProcess", "beside_steps", "can_fork", "one_numba_thread"]


def can_fork() -> bool:
    """Whether steps can be computed in a forked child here.

    On Linux, unless this process has already run numba's parallel loops on GNU OpenMP
    (numba's ``omp`` threading layer, started by the first ``prange`` loop: the hysteresis
    GA's): a forked child that runs one again ends itself ("fork() called from a process
    already using GNU OpenMP, this is unsafe"). ``piezostage reproduce`` forks before any;
    a second :func:`~piezostage.experiments.reproduce` in the same process after a first that
    ran the GA here computes in one process.
    """
    if not (sys.platform.startswith("linux") and hasattr(os, "fork")):
        return False
    numba = sys.modules.get("numba")
    if numba is None:
        return True
    try:
        return numba.threading_layer() != "omp"
    except ValueError:  # no threading layer started yet
        return True


def one_numba_thread() -> int:
    """Run numba's parallel loops on one thread in this process; return the number before.

    With two processes computing on two cores (and a third drawing figures), a parallel loop
    of two threads waits at every barrier for the one that is not running and spins there;
    one thread each computes the same numbers (each loop's iterations are independent).
    Starts numba's threading layer here: call it after the fork.
    """
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    return before


def beside_steps(steps: Sequence[Step], keys: Collection[str]) -> tuple[Step, ...]:
    """Return the steps named in ``keys`` that can run apart, in the child's run order.

    A step named in ``keys`` runs apart when every input it takes is produced by a step that
    runs apart (the child has no other). They run in the order the main process needs their
    results (so that it waits least): first the steps whose outputs the earliest main step
    takes, with the steps they need; the steps whose outputs no main step takes come last;
    ties in pipeline order.

    Parameters
    ----------
    steps : sequence of Step
        The pipeline's steps, in order.
    keys : collection of str
        The keys of the steps meant to run apart.

    Returns
    -------
    tuple of Step
        In the child's run order.
    """
    apart: list[Step] = []
    produced: set[str] = set()
    for step in steps:
        if step.key in keys and all(name in produced for name in step.inputs):
            apart.append(step)
            produced |= set(step.provides)
    order = {s.key: i for i, s in enumerate(steps)}
    # when the main process first needs a step's results: the index of the first main step
    # taking them, or taking the results of a step apart that takes them (never: len(steps))
    need: dict[str, int] = {}
    for step in reversed(apart):
        takers = [s for s in steps if set(step.provides) & set(s.inputs)]
        need[step.key] = min([order[s.key] if s not in apart else need[s.key] for s in takers]
                             + [len(steps)])
    # a step is needed no later than the steps taking its results: sorted by need, then by
    # pipeline order, every step still comes after those it takes results from
    return tuple(sorted(apart, key=lambda s: (need[s.key], order[s.key])))


class BesideProcess:
    """A forked child computing ``steps`` beside this process.

    After each step, the child writes the step's section, outputs and figures (pickled) to a
    file of a temporary folder and one byte to a pipe (so that it never waits for this process
    to read). This process takes them when it polls (:meth:`poll`), when it needs an output
    (:meth:`wait_for`) and at the end (:meth:`finish`), and hands each step's figures to
    ``on_figures`` (which renders them beside its own: one queue for every figure).

    Parameters
    ----------
    steps : sequence of Step
        In run order; each takes only the outputs of earlier ones of them
        (:func:`beside_steps`).
    ctx : Context
        The settings.
    on_figures : callable
        ``on_figures([(name, figure), ...])`` with each step's figures, as they arrive.
    """

    def __init__(self, steps: Sequence[Step], ctx: Context,
                 on_figures: Callable[[list[tuple[str, Any]]], None]) -> None:
        self.steps = tuple(steps)
        self.sections: dict[str, Section] = {}
        self.outputs: dict[str, Any] = {}
        self._on_figures = on_figures
        self._tmp = tempfile.mkdtemp(prefix="piezostage-steps-")
        self._received = 0
        self._pending = 0  # notifications read, their files not yet loaded
        self._eof = False
        r, w = os.pipe()
        try:
            pid = fork()
        except OSError:  # the caller computes in one process; nothing left behind
            os.close(r)
            os.close(w)
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise
        if pid == 0:  # the child: never returns
            os.close(r)
            self._child(w, ctx)
        os.close(w)
        self._pid: int | None = pid
        self._r = r

    def _path(self, i: int) -> str:
        return os.path.join(self._tmp, f"{i}.pickle")

    def _send(self, w: int, i: int, msg: tuple) -> None:
        with open(self._path(i) + ".tmp", "wb") as fh:
            pickle.dump(msg, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(self._path(i) + ".tmp", self._path(i))
        os.write(w, b"m")

    def _child(self, w: int, ctx: Context) -> None:
        code = 0
        i = sent = 0
        staged: list | None = None
        try:
            one_numba_thread()
            _HAND_OVER.set(None)  # the parent's renderer is not this process's
            # files the steps write (caches, outputs) are renamed by the parent, with its own
            staged = stage_in_child()
            available: dict[str, Any] = {}
            for step in self.steps:
                sec, outputs = step.execute(ctx, available)
                values = ({} if outputs is None else
                          {f.name: getattr(outputs, f.name) for f in dataclasses.fields(outputs)})
                available.update(values)
                pairs = [] if staged is None else staged[sent:]
                self._send(w, i, ("step", step.key, sec, values, pairs))
                sent += len(pairs)
                i += 1
        except BaseException as exc:  # sent to the parent, which raises it
            for tmp, _ in ([] if staged is None else staged[sent:]):
                tmp.unlink(missing_ok=True)
            code = 1
            text = traceback.format_exc()
            try:
                pickle.loads(pickle.dumps(exc))
            except Exception:  # an exception that cannot travel: its text
                exc = RuntimeError(text)
            try:
                self._send(w, i, ("error", exc, text))
            except BaseException:  # the parent reports the missing result
                pass
        finally:
            try:
                os.close(w)
            finally:
                os._exit(code)

    def _read_notifications(self, *, block: bool) -> None:
        if self._eof:
            return
        if not block and not select.select([self._r], [], [], 0)[0]:
            return
        data = os.read(self._r, 4096)
        if not data:
            self._eof = True
        self._pending += len(data)

    def _load_pending(self) -> list[str]:
        keys = []
        while self._pending:
            with open(self._path(self._received), "rb") as fh:
                msg = pickle.load(fh)
            os.remove(self._path(self._received))
            self._received += 1
            self._pending -= 1
            if msg[0] == "error":
                _, exc, text = msg
                self.close()
                raise exc from RuntimeError(f"in the process computing steps beside:\n{text}")
            _, key, sec, values, pairs = msg
            adopt_staged(pairs)
            self.sections[key] = sec
            self.outputs.update(values)
            keys.append(key)
            if sec.figures:
                self._on_figures([(name, fig) for name, _, fig in sec.figures])
        return keys

    def _next(self, *, block: bool) -> list[str]:
        self._read_notifications(block=block)
        keys = self._load_pending()
        if self._eof and len(self.sections) < len(self.steps):
            status = self._reap()
            missing = [s.key for s in self.steps if s.key not in self.sections]
            raise RuntimeError(f"the process computing {', '.join(missing)} ended (status "
                               f"{status}) before sending its results")
        return keys

    def poll(self) -> list[str]:
        """Take the results the child has sent so far, without waiting.

        Returns
        -------
        list of str
            The keys of the steps received.
        """
        return self._next(block=False)

    def wait_for(self, names: Collection[str]) -> list[str]:
        """Take the child's results until every output in ``names`` has arrived.

        Parameters
        ----------
        names : collection of str
            Output names (fields of the steps' outputs).

        Returns
        -------
        list of str
            The keys of the steps received.
        """
        keys = self.poll()
        while not set(names) <= set(self.outputs) and len(self.sections) < len(self.steps):
            keys += self._next(block=True)
        missing = set(names) - set(self.outputs)
        if missing:
            raise RuntimeError(f"no step computed beside produced {', '.join(sorted(missing))}")
        return keys

    def finish(self) -> list[str]:
        """Take every result; the child has ended.

        Returns
        -------
        list of str
            The keys of the steps received.
        """
        keys = self.poll()
        while len(self.sections) < len(self.steps):
            keys += self._next(block=True)
        self._reap()
        return keys

    def _reap(self) -> int | None:
        if self._pid is None:
            return None
        _, status = os.waitpid(self._pid, 0)
        self._pid = None
        os.close(self._r)
        shutil.rmtree(self._tmp, ignore_errors=True)
        return status

    def close(self) -> None:
        """End the child if it still runs (an error or an interruption here)."""
        if self._pid is not None:
            try:
                os.kill(self._pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            self._reap()

    def __enter__(self) -> BesideProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

"""A one-thread helper for blocked simulations: the next block is prepared beside the kernel.

The open-loop twin (``VirtualStage.simulate``) and the closed loop (``run_closed_loop``) run
a compiled ``nogil`` kernel block by block; the next block's measurement noise (and, in the
closed loop, the first touch of its output pages) is done in this helper thread meanwhile, on
the other core, in the same order as a plain loop would do it: the same numbers.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["Done", "prefetcher"]


class Done:
    """A finished call's result, with the ``result()`` and ``done()`` of a future."""

    def __init__(self, value: Any) -> None:
        self._value = value

    def result(self) -> Any:
        """Return the value."""
        return self._value

    def done(self) -> bool:
        """Return True: the call has finished."""
        return True


@contextlib.contextmanager
def prefetcher(threaded: bool) -> Iterator[Callable[..., Any]]:
    """Yield ``submit(f, *args)``, returning an object with ``result()``.

    Parameters
    ----------
    threaded : bool
        A one-thread pool (calls run in order, beside the caller), or a plain call when there
        is nothing to overlap (a single block).

    Yields
    ------
    callable
        ``submit(f, *args)``.
    """
    if not threaded:
        yield lambda f, *args: Done(f(*args))
        return
    with concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="piezostage-prefetch") as pool:
        yield pool.submit

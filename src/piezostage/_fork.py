"""Forked children that compute beside their parent (the figure pool's, the report's steps)."""

from __future__ import annotations

import gc
import os
import signal
import sys

__all__ = ["fork"]


def fork() -> int:
    """Fork this process, its standard streams flushed first.

    In the child, Ctrl-C takes its default action (the child ends; its parent reports) and
    every object inherited from the parent is moved out of the cycle collector's reach
    (:func:`gc.freeze`): they outlive the child anyway, and a collection walking them would
    write to each one's header, copying on write every page of the parent's heap it touches
    (hundreds of MB after the imports; the freeze itself is a constant-time list splice).

    Returns
    -------
    int
        The child's process id in the parent, 0 in the child.

    Raises
    ------
    OSError
        No process could be made (memory, limits).
    """
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        gc.freeze()
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    return pid

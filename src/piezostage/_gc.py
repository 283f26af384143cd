"""The cycle collector around long computations: the objects that exist now left out of it."""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

__all__ = ["older_objects_frozen"]


@contextlib.contextmanager
def older_objects_frozen() -> Iterator[None]:
    """Leave the objects that exist now out of the garbage collector's passes meanwhile.

    A computation that makes and drops many objects (drawing a figure: some 10^5; the report's
    pipeline) sets off collections that would otherwise walk the whole heap of the caller (the
    imports' million objects, its results, every figure) again and again (``reproduce
    --quick``: 720 collections, 0.8-0.9 s of the main process's CPU; 10-15 % of the figures').
    They are handed back to the collector after. Nothing is done when objects are frozen
    already (an outer block, or a forked child that froze its inherited heap).
    """
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()

"""Timing helpers shared by the benchmarks (scripts run as ``python benchmarks/NAME.py``)."""

import time
from collections.abc import Callable


def best_of(fn: Callable[[], object], repeats: int = 3, *,
            clock: Callable[[], float] = time.perf_counter) -> float:
    """Best of ``repeats`` timings of ``fn()``, s: wall time by default, ``time.process_time``
    for this process's CPU time (less sensitive to other processes)."""
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times)

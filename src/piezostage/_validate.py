"""Small checks used at every public entry point; each raises :class:`ParameterError`."""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Iterable

from ._errors import ParameterError

__all__ = [
    "MEMORY_FRACTION",
    "RUN_BYTES_PER_SAMPLE",
    "check_choice",
    "check_finite",
    "check_integer",
    "check_memory",
    "check_positive",
    "check_range",
    "check_samples",
    "interval",
    "memory_budget",
]

MEMORY_FRACTION = 0.5  # of the memory available when a run starts

# memory a run takes per sample: the signal (t, values), the stage's command and response
# (u, y, y_true, t), a tracking loop's reference, error, feedforward and shaped reference, the
# record writer's block: about 20 float64 columns
RUN_BYTES_PER_SAMPLE = 160


def _available_memory() -> int:
    """Bytes of memory available to a new allocation (Linux MemAvailable, else physical)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def memory_budget() -> int:
    """Give the bytes one run may allocate.

    Returns
    -------
    int
        :data:`MEMORY_FRACTION` of the available memory, or the ``PIEZOSTAGE_MEMORY_BUDGET``
        environment variable (bytes) when set.
    """
    env = os.environ.get("PIEZOSTAGE_MEMORY_BUDGET")
    if env:
        try:
            return max(int(float(env)), 1)
        except ValueError:
            raise ParameterError("PIEZOSTAGE_MEMORY_BUDGET", env, "a number of bytes") from None
    return int(MEMORY_FRACTION * _available_memory())


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_memory(
    name: str,
    value: float,
    *,
    items: float,
    bytes_per_item: float,
    what: str = "samples",
    unit: str = "",
    allowed: Callable[[float], str] | None = None,
) -> None:
    """Refuse, before allocating, a run that would need more than :func:`memory_budget`.

    The message carries the memory needed and the budget.

    Parameters
    ----------
    name, value : str, float
        The parameter the user set (``duration``, ``population``) and its value.
    items : float
        Items the run allocates (samples, nodes, individuals).
    bytes_per_item : float
        Bytes per item.
    what : str
        What the items are, for the message.
    unit : str
        Unit of ``value``.
    allowed : callable, optional
        ``allowed(max_items)`` gives the valid range in words (default: ``value`` scaled down
        in proportion, "at most ...").

    Raises
    ------
    ParameterError
        If the run would need more than the budget.
    """
    need = float(items) * float(bytes_per_item)
    budget = memory_budget()
    if need <= budget:
        return
    max_items = budget / float(bytes_per_item)
    if allowed is None:
        u = f" {unit}" if unit else ""
        valid = f"at most {value * max_items / items:.3g}{u}"
    else:
        valid = allowed(max_items)
    raise ParameterError(name, value, f"{valid} on this machine: {items:.3g} {what} need about "
                         f"{_bytes(need)} of memory, above the budget of {_bytes(budget)} "
                         f"({MEMORY_FRACTION:.0%} of the available memory)", unit=unit)


def check_finite(name: str, value: float, *, unit: str = "") -> float:
    """Return ``float(value)`` if it is a finite real number.

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    value : float
        The value to check.
    unit : str
        Its unit, for the error.

    Returns
    -------
    float
        ``float(value)``.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite real number", unit=unit) from None
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite real number", unit=unit)
    return v


def check_positive(name: str, value: float, *, unit: str = "", allow_zero: bool = False) -> float:
    """Return ``value`` if it is finite and > 0 (>= 0 with ``allow_zero``).

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    value : float
        The value to check.
    unit : str
        Its unit, for the error.
    allow_zero : bool
        Accept 0.

    Returns
    -------
    float
        ``float(value)``.
    """
    v = check_finite(name, value, unit=unit)
    if v < 0 or (v == 0 and not allow_zero):
        raise ParameterError(name, value, ">= 0" if allow_zero else "> 0", unit=unit)
    return v


def check_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    unit: str = "",
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` if ``low <= value <= high`` (strict at an open end).

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    value : float
        The value to check.
    low, high : float
        The bounds (may be infinite), in ``unit``.
    unit : str
        The unit, for the error.
    low_open, high_open : bool
        Exclude the bound itself.

    Returns
    -------
    float
        ``float(value)``.
    """
    v = check_finite(name, value, unit=unit)
    bad_low = v <= low if low_open else v < low
    bad_high = v >= high if high_open else v > high
    if bad_low or bad_high:
        raise ParameterError(name, value, interval(low, high, low_open, high_open, unit),
                             unit=unit, bounds=(low, high, low_open, high_open))
    return v


def interval(low: float, high: float, low_open: bool = False, high_open: bool = False,
             unit: str = "") -> str:
    """Write an interval in words: ``[0, 150] V``, ``< 5e-05 m`` (no infinite end printed).

    Parameters
    ----------
    low, high : float
        The bounds (may be infinite).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    unit : str
        The unit, appended.

    Returns
    -------
    str
        The interval.
    """
    u = f" {unit}" if unit else ""
    if math.isinf(low) and math.isinf(high):
        return f"a finite number{u}"
    if math.isinf(low):
        return f"{'<' if high_open else '<='} {high:g}{u}"
    if math.isinf(high):
        return f"{'>' if low_open else '>='} {low:g}{u}"
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{u}"


def check_integer(name: str, value: int, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``int(value)`` if it is an integer within ``[low, high]``.

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    value : int
        The value (a float with an integer value is accepted).
    low, high : int, optional
        The bounds (None: unbounded).

    Returns
    -------
    int
        ``int(value)``.
    """
    np = sys.modules.get("numpy")  # a numpy integer exists only if numpy was imported
    integer = int if np is None else int | np.integer
    if isinstance(value, bool) or not isinstance(value, integer):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(name, value, "an integer")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ParameterError(name, value, f"an integer in [{lo}, {hi}]")
    return v


def check_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``.

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    value : str
        The value to check.
    choices : iterable of str
        The valid values.

    Returns
    -------
    str
        ``value``.
    """
    options = list(choices)
    if value not in options:
        raise ParameterError(name, value, "one of: " + ", ".join(options))
    return value


def check_samples(name: str, value: float, samples: float, *, unit: str = "s",
                  bytes_per_sample: float = RUN_BYTES_PER_SAMPLE) -> None:
    """Run :func:`check_memory` for a time series of ``samples`` samples.

    Parameters
    ----------
    name, value : str, float
        The parameter that sets the length (a duration, a dwell: the valid range scales with
        it) and its value.
    samples : float
        Samples of the series.
    unit : str
        Unit of ``value``.
    bytes_per_sample : float
        Bytes per sample of the run.
    """
    check_memory(name, value, items=samples, bytes_per_item=bytes_per_sample, unit=unit)

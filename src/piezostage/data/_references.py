"""Position references for closed-loop tracking.

The thesis's (staircase of Fig. 3.21, 1 Hz sine of Fig. 3.29) and a user's ``t, r`` file, read
by the same reader as the records (:func:`~piezostage.data.read_record`).

The sine may be placed elsewhere in the stroke (``offset``): the thesis's 0-150 um sine asks
for 0 um at every trough, below what a 0-150 V amplifier reaches once creep has lifted the
stage's lowest position (docs/control.md, "Where a 150 um sine fits").
"""

from __future__ import annotations

import os

import numpy as np

from .._errors import DataFileError, ParameterError
from .._frozen import DeferredArray
from .._validate import check_choice, check_positive
from ..signals import Signal, sine, staircase
from ._records import _check_columns, _read_columns

__all__ = ["REFERENCES", "read_reference", "thesis_reference"]

#: the thesis's named references (:func:`thesis_reference`)
REFERENCES = ("staircase", "sine")
_SINE_AMPLITUDE = 75e-6  # m: the thesis's 150 um peak to peak


def thesis_reference(name: str, *, duration: float | None = None,
                     sample_time: float = 1e-4, offset: float | None = None) -> Signal:
    """Give one of the thesis's tracking references, in m.

    Parameters
    ----------
    name : {"staircase", "sine"}
        ``"staircase"``: 0 to 120 um in 30 um steps and back, 1 s per level (Fig. 3.21; 9 s).
        ``"sine"``: 1 Hz, 0 to 150 um (Fig. 3.29; default 5 s).
    duration : float, optional
        Length, s. For the staircase a duration other than 9 s scales the dwell.
    sample_time : float
        s.
    offset : float, optional
        Centre of the sine, m (default 75 um: 0 to 150 um, the thesis's); it starts at its
        trough, ``offset - 75 um``. Not for the staircase.

    Returns
    -------
    Signal
        Values in m.
    """
    check_choice("reference", name, REFERENCES)
    if offset is not None and name != "sine":
        raise ParameterError("offset", offset, "None for the staircase (the sine only)",
                             unit="m")
    if offset is not None and not (np.isfinite(offset) and offset >= _SINE_AMPLITUDE):
        # below 75 um the troughs would be negative, below the stage's rest position
        raise ParameterError("offset", offset, f">= {_SINE_AMPLITUDE:g} (troughs >= 0)",
                             unit="m")
    if name == "staircase":
        dwell = 1.0 if duration is None else check_positive("duration", duration, unit="s") / 9.0
        sig = staircase(amplitude=120e-6, offset=0.0, steps=4, dwell=dwell,
                        sample_time=sample_time)
    else:
        sig = sine(frequency=1.0, amplitude=_SINE_AMPLITUDE,
                   offset=_SINE_AMPLITUDE if offset is None else float(offset),
                   duration=5.0 if duration is None else duration, sample_time=sample_time)
    # the time axis as the signal holds it (a grid made when first read: 8 bytes per sample
    # that a run without --out never reads)
    return DeferredArray.replace(sig, unit="m")


def read_reference(path: str | os.PathLike[str], *, sample_time: float = 1e-4) -> Signal:
    """Read a reference ``r`` [m] from a file with columns ``t`` [s] and ``r`` [m].

    Parameters
    ----------
    path : str or os.PathLike
        A CSV file with a ``t,r`` header (``#`` comments) or a piezostage record with an ``r``
        column (.csv or .mat); read by the records' reader.
    sample_time : float
        The loop's sample time, s: the time column must be uniform at this step.

    Returns
    -------
    Signal
        Time from 0, values in m, named after the file.

    Raises
    ------
    DataFileError
        Missing file, no ``t`` or ``r`` column, NaN/inf, fewer than 2 samples, or a time step
        other than ``sample_time``.
    """
    p, cols, _ = _read_columns(path)
    where = f"reference file {str(p)!r}"
    for name in ("t", "r"):
        if name not in cols:
            raise DataFileError(f"{where}: no column {name!r} in the header; valid range is "
                                "'t,r' (s, m) or a record with an r column")
    t = np.asarray(cols["t"], dtype=float)
    r = np.ascontiguousarray(cols["r"], dtype=float)
    if t.size < 2:
        raise DataFileError(f"{where}: need >= 2 rows of t,r")
    _check_columns({"t": t, "r": r}, where)
    dt = np.diff(t)
    if np.any(np.abs(dt - sample_time) > 1e-3 * sample_time):
        i = int(np.argmax(np.abs(dt - sample_time)))
        raise DataFileError(f"{where}: time step {dt[i]:.6g} s at sample {i + 1}; valid range "
                            f"is the loop's sample time {sample_time:g} s throughout")
    return Signal(t - t[0], r, p.stem, unit="m", info={"file": str(p)})

"""FRF files: a measured frequency response as CSV, read back for ``identify tf --frf``.

From a stepped sine, a network analyser, or ``identify frf --out``.

Layout (what :func:`write_frf` writes; ``#`` lines are comments, one header row)::

    # piezostage FRF (h1) of chirp.csv: u [V] -> y [m]
    # columns: frequency_hz [Hz], re and im [m/V], magnitude [m/V], phase_rad [rad], coherence [1]
    # sample_time = 0.0001
    frequency_hz,re,im,magnitude,phase_rad,coherence
    1,3.1e-07,-2.0e-09,...

:func:`read_frf` needs ``frequency_hz`` and either ``re, im`` (output unit per input unit) or
``magnitude_db, phase_deg`` (dB re 1 output unit per input unit, degrees) or ``magnitude,
phase_rad``; ``coherence`` is optional (NaN when absent; an empty field is NaN too). A
``# sample_time = <s>`` comment, if present, says the FRF is of sampled data (its ZOH's half
sample is then the default delay of a fit); without it the FRF is taken as continuous.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from .._atomic import atomic_write_text
from .._errors import DataFileError
from ..data import read_csv_table
from ._frf import FrequencyResponse

__all__ = ["read_frf", "write_frf"]

_KNOWN = ("frequency_hz", "re", "im", "magnitude", "phase_rad", "magnitude_db", "phase_deg",
          "coherence")


def write_frf(path: str | os.PathLike[str], frf: FrequencyResponse, *, title: str = "") -> Path:
    """Write ``frf`` as CSV atomically (the layout of the module docstring).

    Parameters
    ----------
    path : str or path-like
        File to write.
    frf : FrequencyResponse
        Frequencies in Hz, response in m/V.
    title : str, optional
        Text for the header line.

    Returns
    -------
    Path
        The path written.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.identification import FrequencyResponse, read_frf, write_frf
    >>> frf = FrequencyResponse(frequency=np.array([1.0, 10.0]),
    ...                         response=np.array([1e-6 + 0j, -2e-7j]),
    ...                         coherence=np.array([1.0, 0.9]), method="h1", sample_time=1e-4)
    >>> back = read_frf(write_frf("frf.csv", frf))
    >>> bool(np.array_equal(back.response, frf.response)), back.sample_time
    (True, 0.0001)
    """
    buf = io.StringIO()
    buf.write(f"# piezostage FRF ({frf.method}){' of ' + title if title else ''}: "
              "u [V] -> y [m]\n")
    buf.write("# columns: frequency_hz [Hz], re and im [m/V], magnitude [m/V], phase_rad [rad], "
              "coherence [1]\n")
    if np.isfinite(frf.sample_time):
        buf.write(f"# sample_time = {frf.sample_time!r}\n")
    buf.write("frequency_hz,re,im,magnitude,phase_rad,coherence\n")
    np.savetxt(buf, np.column_stack([frf.frequency, frf.response.real, frf.response.imag,
                                     frf.magnitude, frf.phase, frf.coherence]),
               fmt="%.17g", delimiter=",")
    p = Path(path)
    atomic_write_text(p, buf.getvalue())
    return p


def read_frf(path: str | os.PathLike[str]) -> FrequencyResponse:
    """Read an FRF CSV (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The CSV file.

    Returns
    -------
    FrequencyResponse
        Frequencies in Hz, response in m/V; ``sample_time`` NaN when the file gives none.

    Raises
    ------
    DataFileError
        Missing file or columns, unknown column, non-numeric value, f <= 0 or not increasing,
        coherence outside [0, 1].
    """
    p = Path(path)
    where = f"FRF file {str(p)!r}"
    if not p.is_file():
        raise DataFileError(f"{where} does not exist")
    col, comments = read_csv_table(p, _KNOWN, what="FRF file", example="frequency_hz,re,im",
                                   missing_as_nan=True)
    sample_time = float("nan")
    for c in comments:
        key, sep, val = c.partition("=")
        if sep and key.strip() == "sample_time":
            try:
                sample_time = float(val)
            except ValueError:
                raise DataFileError(f"{where}: sample_time = {val.strip()!r}; valid range is a "
                                    "number in s") from None
            if not (np.isfinite(sample_time) and sample_time > 0):
                raise DataFileError(f"{where}: sample_time = {sample_time}; valid range is > 0 s")
    if "frequency_hz" not in col:
        raise DataFileError(f"{where}: no column 'frequency_hz'")
    f = col["frequency_hz"]
    if "re" in col and "im" in col:
        h = col["re"] + 1j * col["im"]
    elif "magnitude_db" in col and "phase_deg" in col:
        h = 10 ** (col["magnitude_db"] / 20) * np.exp(1j * np.radians(col["phase_deg"]))
    elif "magnitude" in col and "phase_rad" in col:
        h = col["magnitude"] * np.exp(1j * col["phase_rad"])
    else:
        raise DataFileError(f"{where}: needs columns re, im or magnitude_db, phase_deg (or "
                            "magnitude, phase_rad)")
    for name, v in (("frequency_hz", f), ("response", h)):
        bad = ~np.isfinite(v)
        if bad.any():
            raise DataFileError(f"{where}: {name} has a NaN or missing value at row "
                                f"{int(np.flatnonzero(bad)[0]) + 1}")
    if np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise DataFileError(f"{where}: frequency_hz must be > 0 and strictly increasing")
    coh = col.get("coherence", np.full(f.size, np.nan))
    if np.any((coh < 0) | (coh > 1)):
        raise DataFileError(f"{where}: coherence outside [0, 1]; valid range is 0 to 1")
    return FrequencyResponse(frequency=f.copy(), response=h, coherence=coh.copy(),
                             method=f"file {p.name}", sample_time=sample_time)

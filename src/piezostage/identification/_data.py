"""The input-output record every identification step starts from.

A Record, or u, y and the sample time, checked once (shape, length, finite values, positive
sample time).
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .._validate import check_positive

__all__ = ["record_arrays"]


def record_arrays(record, u, y, sample_time, *, min_samples: int):
    """Return ``(u, y, sample_time)`` from ``record`` if given, else from the arguments.

    As float64 C-contiguous 1-D arrays of equal length >= ``min_samples``, finite, with
    ``sample_time`` > 0 s.
    """
    if record is not None:
        u, y, sample_time = record.u, record.y, record.sample_time
    if u is None or y is None or sample_time is None:
        raise ParameterError("record", None, "a Record, or u, y and sample_time")
    u = np.ascontiguousarray(u, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    if u.ndim != 1 or u.shape != y.shape:
        raise ParameterError("y", f"shape {y.shape}", f"the shape of u, {u.shape} (1-D)")
    if u.size < min_samples:
        raise ParameterError("data", f"{u.size} samples", f">= {min_samples} samples")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ParameterError("data", "samples with NaN or inf", "finite values")
    check_positive("sample_time", sample_time, unit="s")
    return u, y, sample_time

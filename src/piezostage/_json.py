"""JSON conversion shared by the CLI and the report: numpy values to plain JSON, NaN as null."""

from __future__ import annotations

import math
import sys
from typing import Any

__all__ = ["jsonable"]


def jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and complex numbers to JSON-able values.

    Non-finite floats become ``None`` (JSON has no NaN); complex numbers become ``[re, im]``.

    Parameters
    ----------
    obj : object
        A value, or dicts, lists and tuples of values, as the result objects' ``as_dict`` and
        ``summary`` methods return them (SI units).

    Returns
    -------
    object
        The same structure made of dicts (string keys), lists, str, int, float and None.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage._json import jsonable
    >>> jsonable({"f": np.array([1.0, np.nan]), "h": 2 + 1j, 3: np.int64(4)})
    {'f': [1.0, None], 'h': [2.0, 1.0], '3': 4}
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    # a numpy value exists only if numpy was imported: the CLI needs no numpy to start
    np = sys.modules.get("numpy")
    if np is not None and isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if np is not None and isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj

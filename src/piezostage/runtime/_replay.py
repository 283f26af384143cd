"""Compiled replay of recorded ``(r_ahead, y)`` through ``piezoctl_step`` (numba calls C)."""

from __future__ import annotations

import numba
import numpy as np

from .._errors import ParameterError
from ._build import ffi, lib

__all__ = ["replay"]


@numba.njit(cache=True)
def _replay(step, cbuf, r_ahead, y, u):
    c = ffi.from_buffer(cbuf)
    for k in range(r_ahead.shape[0]):
        u[k] = step(c, r_ahead[k], y[k])


def replay(controller, r_ahead: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Replay recorded references and measurements through a controller.

    Parameters
    ----------
    controller : Controller
        Stepped on from its current state.
    r_ahead : array_like
        Reference, m, already advanced by the preview.
    y : array_like
        Measurements, m, same length.

    Returns
    -------
    ndarray
        Commands, V.
    """
    r = np.ascontiguousarray(r_ahead, dtype=float)
    yy = np.ascontiguousarray(y, dtype=float)
    if r.ndim != 1 or r.shape != yy.shape:
        raise ParameterError("y", f"shape {yy.shape}", f"the shape of r_ahead {r.shape}")
    u = np.empty_like(r)
    _replay(lib().piezoctl_step, controller.buffer, r, yy, u)
    return u

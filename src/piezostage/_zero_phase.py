"""Zero-phase Butterworth filtering of a record: ``scipy.signal.sosfiltfilt``, compiled.

The tracking metrics' ringing band-pass and the ILC's Q filter run a few Butterworth filters
over many records. :func:`zero_phase_butter` designs each once; its :meth:`ZeroPhaseFilter.apply`
is scipy's ``sosfiltfilt`` of one record or of several at once (odd extension of ``3 * ntaps``
samples at each end, the forward pass from the steady state of the first sample, the backward
pass from that of the last, the same operations in the same order as scipy's ``_sosfilt``: its
result bit for bit, tested) in one compiled call, without scipy's per-call validation,
steady-state solve and record-long temporaries.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from ._errors import ParameterError
from ._frozen import frozen

__all__ = ["ZeroPhaseFilter", "zero_phase_butter"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _step(sos, z, y, k):
    # sample k of every record (row of y) in place: scipy's _sosfilt (direct form II
    # transposed, a0 = 1), each record its own state z[i]; the records' recursions are
    # independent, so the processor overlaps them
    for i in range(y.shape[0]):
        x_cur = y[i, k]
        for s in range(sos.shape[0]):
            x_new = sos[s, 0] * x_cur + z[i, s, 0]
            z[i, s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + z[i, s, 1]
            z[i, s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
            x_cur = x_new
        y[i, k] = x_cur


@numba.njit(cache=True, error_model="numpy")
def _filtfilt(sos, zi, x, edge):
    p, n = x.shape
    m = n + 2 * edge
    y = np.empty((p, m))
    z = np.empty((p, sos.shape[0], 2))
    for i in range(p):
        # the odd extension: 2 x[0] - x[edge:0:-1], x, 2 x[-1] - x[-2:-(edge + 2):-1]
        for j in range(edge):
            y[i, j] = 2.0 * x[i, 0] - x[i, edge - j]
        y[i, edge:edge + n] = x[i]
        for j in range(edge):
            y[i, edge + n + j] = 2.0 * x[i, n - 1] - x[i, n - 2 - j]
        z[i] = zi * y[i, 0]
    for k in range(m):
        _step(sos, z, y, k)
    for i in range(p):
        z[i] = zi * y[i, m - 1]
    for k in range(m - 1, -1, -1):
        _step(sos, z, y, k)
    return y[:, edge:edge + n]


@frozen
class ZeroPhaseFilter:
    """A Butterworth filter in second-order sections, run forward and backward.

    Attributes
    ----------
    sos : ndarray
        ``scipy.signal.butter(..., output="sos")``, read-only.
    zi : ndarray
        ``scipy.signal.sosfilt_zi(sos)``: the steady state for a unit input, read-only.
    edge : int
        Samples of odd extension at each end (scipy's default padding, ``3 ntaps``).
    """

    sos: np.ndarray
    zi: np.ndarray
    edge: int

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Filter a record, or several of one length: ``scipy.signal.sosfiltfilt``, bit for bit.

        Several records (the rows of a 2-D ``x``) are filtered in one pass, each as alone
        (``sosfiltfilt(self.sos, row)``): their recursions overlap in the processor, two take
        about the time of one.

        Parameters
        ----------
        x : array_like
            The record (1-D) or records (2-D, one per row), longer than :attr:`edge` samples.

        Returns
        -------
        ndarray
            The zero-phase filtered record(s), ``x``'s shape.
        """
        x = np.ascontiguousarray(x, dtype=float)
        if x.ndim not in (1, 2) or x.shape[-1] <= self.edge:
            raise ParameterError("x", f"shape {x.shape}", f"a 1-D record, or records as rows, "
                                 f"of more than {self.edge} samples (the filter's padding)")
        y = _filtfilt(self.sos, self.zi, x.reshape(-1, x.shape[-1]), self.edge)
        return y[0] if x.ndim == 1 else y


@functools.lru_cache(maxsize=64)
def _design(order: int, wn: tuple[float, ...], btype: str) -> ZeroPhaseFilter:
    import scipy.signal

    sos = scipy.signal.butter(order, wn[0] if len(wn) == 1 else list(wn), btype=btype,
                              output="sos")
    zi = scipy.signal.sosfilt_zi(sos)
    ntaps = 2 * sos.shape[0] + 1
    ntaps -= min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0)))
    sos.flags.writeable = False
    zi.flags.writeable = False
    return ZeroPhaseFilter(sos=sos, zi=zi, edge=3 * ntaps)


def zero_phase_butter(order: int, wn: float | tuple[float, float], *,
                      btype: str = "lowpass") -> ZeroPhaseFilter:
    """Design a digital Butterworth filter to run zero-phase, once per set of arguments.

    Parameters
    ----------
    order : int
        Order of the prototype.
    wn : float or (float, float)
        Cut-off(s) as fractions of Nyquist (``scipy.signal.butter``'s ``Wn``).
    btype : str
        ``scipy.signal.butter``'s ``btype``.

    Returns
    -------
    ZeroPhaseFilter
        Shared by every call with the same arguments.
    """
    key = (float(wn),) if np.ndim(wn) == 0 else tuple(float(w) for w in wn)
    return _design(int(order), key, btype)

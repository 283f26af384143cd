"""Zero-phase Butterworth filtering of a record: ``scipy.signal.sosfiltfilt``, compiled.

The tracking metrics' ringing band-pass and the ILC's Q filter run a few Butterworth filters
over many records. :func:`zero_phase_butter` designs each once; its :meth:`ZeroPhaseFilter.apply`
is scipy's ``sosfiltfilt`` (odd extension of ``3 * ntaps`` samples at each end, the forward pass
from the steady state of the first sample, the backward pass from that of the last, the same
operations in the same order as scipy's ``_sosfilt``: its result bit for bit, tested) in one
compiled call, without scipy's per-call validation, steady-state solve and record-long
temporaries.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from ._errors import ParameterError
from ._frozen import frozen

__all__ = ["ZeroPhaseFilter", "zero_phase_butter"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _section_step(sos, z, x_cur):
    # scipy's _sosfilt for one sample (direct form II transposed, a0 = 1), the state z updated
    for s in range(sos.shape[0]):
        x_new = sos[s, 0] * x_cur + z[s, 0]
        z[s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + z[s, 1]
        z[s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
        x_cur = x_new
    return x_cur


@numba.njit(cache=True, error_model="numpy")
def _filtfilt(sos, zi, x, edge):
    n = x.shape[0]
    y = np.empty(n + 2 * edge)
    # the odd extension: 2 x[0] - x[edge:0:-1], x, 2 x[-1] - x[-2:-(edge + 2):-1]
    for i in range(edge):
        y[i] = 2.0 * x[0] - x[edge - i]
    y[edge:edge + n] = x
    for i in range(edge):
        y[edge + n + i] = 2.0 * x[n - 1] - x[n - 2 - i]
    z = zi * y[0]
    for k in range(y.shape[0]):
        y[k] = _section_step(sos, z, y[k])
    z = zi * y[y.shape[0] - 1]
    for k in range(y.shape[0] - 1, -1, -1):
        y[k] = _section_step(sos, z, y[k])
    return y[edge:edge + n]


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
        """Filter a record: ``scipy.signal.sosfiltfilt(self.sos, x)``, bit for bit.

        Parameters
        ----------
        x : array_like
            The record, 1-D, longer than :attr:`edge` samples.

        Returns
        -------
        ndarray
            The zero-phase filtered record, ``x``'s length.
        """
        x = np.ascontiguousarray(x, dtype=float)
        if x.ndim != 1 or x.size <= self.edge:
            raise ParameterError("x", f"shape {x.shape}", f"a 1-D record of more than "
                                 f"{self.edge} samples (the filter's padding)")
        return _filtfilt(self.sos, self.zi, x, self.edge)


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

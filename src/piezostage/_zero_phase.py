"""Zero-phase Butterworth filtering of records (``scipy.signal.sosfiltfilt``), designed once.

The tracking metrics' ringing band-pass and the ILC's Q filter run a few Butterworth filters
over many records: :func:`zero_phase_butter` designs each once (``scipy.signal.butter``, the
sections read-only), and :meth:`ZeroPhaseFilter.apply` runs scipy's ``sosfiltfilt`` (odd
extension of ``3 * ntaps`` samples at each end, forward and backward from the end states) on a
record.
"""

from __future__ import annotations

import functools

import numpy as np

from ._errors import ParameterError
from ._frozen import frozen

__all__ = ["ZeroPhaseFilter", "zero_phase_butter"]


@frozen
class ZeroPhaseFilter:
    """A Butterworth filter in second-order sections, run forward and backward.

    Attributes
    ----------
    sos : ndarray
        ``scipy.signal.butter(..., output="sos")``, read-only.
    edge : int
        Samples of odd extension at each end (scipy's default padding, ``3 ntaps``): a record
        must be longer.
    """

    sos: np.ndarray
    edge: int

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Filter a record.

        Parameters
        ----------
        x : array_like
            The record, 1-D, longer than :attr:`edge` samples.

        Returns
        -------
        ndarray
            The zero-phase filtered record.
        """
        import scipy.signal

        x = np.asarray(x, dtype=float)
        if x.ndim != 1 or x.size <= self.edge:
            raise ParameterError("x", f"shape {x.shape}", f"a 1-D record of more than "
                                 f"{self.edge} samples (the filter's padding)")
        # scipy's compiled filter takes a writeable array
        return scipy.signal.sosfiltfilt(np.array(self.sos), x)


@functools.lru_cache(maxsize=64)
def _design(order: int, wn: tuple[float, ...], btype: str) -> ZeroPhaseFilter:
    import scipy.signal

    sos = scipy.signal.butter(order, wn[0] if len(wn) == 1 else list(wn), btype=btype,
                              output="sos")
    # sosfiltfilt's default padding
    ntaps = 2 * sos.shape[0] + 1
    ntaps -= min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0)))
    sos.flags.writeable = False
    return ZeroPhaseFilter(sos=sos, edge=3 * ntaps)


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

"""Frequency-response estimation from a chirp or multisine record (thesis 3.2, Fig. 3.4).

Two estimators of the FRF ``G(j w) = Y / U`` from input ``u`` [V] to output ``y`` [m]:

- ``"fft"``: the full-point FFT the thesis uses ("for better resolution"): one ``rfft`` of the
  whole record (3e6 samples for the thesis's 300 s chirp take well under a second),
  ``G = Y(f) / U(f)`` at every bin. No averaging, so no coherence (returned as NaN).
- ``"h1"``: the H1 estimator with Welch averaging, ``G = S_uy / S_uu`` (``scipy.signal.csd``
  and ``welch``, Hann window, 50 % overlap) and the coherence
  ``|S_uy|^2 / (S_uu S_yy)``; noise on ``y`` averages out, noise on ``u`` biases |G| low.

Both remove the mean (or a linear trend) first: a piezo record sits on a large offset.
Before estimating, the input is checked to excite the requested band.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.signal

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_integer, check_positive, check_range
from ..data import Record
from ._data import record_arrays

__all__ = ["FrequencyResponse", "estimate_frf", "excitation_coverage", "excited_band"]

MIN_SAMPLES = 64
_COVERAGE_MIN = 0.8     # fraction of sixth-decade sub-bands that must be excited
_COVERAGE_DB = 40.0     # a sub-band counts as excited within this many dB of the strongest
_BAND_POWER_MIN = 0.01  # share of the input's variance that must lie inside the band


@frozen
class FrequencyResponse:
    """An estimated frequency response.

    Attributes
    ----------
    frequency : ndarray
        Frequencies, Hz (the CLI's unit; multiply by 2 pi for rad/s).
    response : ndarray of complex
        G(j 2 pi f), output unit per input unit (m/V for a stage record).
    coherence : ndarray
        Magnitude-squared coherence in [0, 1]; NaN for the ``"fft"`` method.
    method : str
        ``"fft"``, ``"h1"``, ``"periodic"`` or ``"file <name>"`` (read from an FRF file).
    sample_time : float
        Of the record, s.
    """

    frequency: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    method: str
    sample_time: float

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies, rad/s."""
        return 2.0 * np.pi * self.frequency

    @property
    def magnitude(self) -> np.ndarray:
        """|G(j 2 pi f)|, output unit per input unit (m/V for a stage record)."""
        return np.abs(self.response)

    @property
    def phase(self) -> np.ndarray:
        """Unwrapped phase, rad."""
        return np.unwrap(np.angle(self.response))

    def __len__(self) -> int:
        return int(self.frequency.size)


def _detrended(x: np.ndarray, detrend: str | None) -> np.ndarray:
    if detrend is None or detrend == "none":
        return x
    return scipy.signal.detrend(x, type=detrend)


def excitation_coverage(u: np.ndarray, sample_time: float, f_min: float, f_max: float) -> tuple[
        float, float]:
    """Measure how well ``u`` excites ``[f_min, f_max]`` Hz.

    Parameters
    ----------
    u : array_like
        Input samples, V.
    sample_time : float
        s.
    f_min, f_max : float
        Band, Hz.

    Returns
    -------
    band_share : float
        Share of the (mean-removed) input's power inside the band.
    coverage : float
        Fraction of the band's sixth-decade sub-bands whose mean input power is within 40 dB
        of the strongest sub-band's.
    """
    x = np.asarray(u, dtype=float) - np.mean(u)
    p = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, sample_time)
    total = p[1:].sum()
    if total <= 0:
        return 0.0, 0.0
    inband = (f >= f_min) & (f <= f_max)
    share = float(p[inband].sum() / total)
    n_sub = max(1, int(np.ceil(6 * np.log10(f_max / f_min))))
    edges = np.geomspace(f_min, f_max, n_sub + 1)
    levels = []
    for lo, hi in itertools.pairwise(edges):
        sel = (f >= lo) & (f <= hi)
        if sel.any():
            levels.append(p[sel].mean())
    levels = np.asarray(levels)
    if levels.size == 0 or levels.max() <= 0:
        return share, 0.0
    excited = levels >= levels.max() * 10 ** (-_COVERAGE_DB / 10)
    return share, float(excited.mean())


def excited_band(u: np.ndarray, sample_time: float) -> tuple[float, float]:
    """Find the band the (mean-removed) input excites.

    From the lower edge of the first to the upper edge of the last sixth-decade sub-band
    within 40 dB of the strongest one.

    Parameters
    ----------
    u : array_like
        Input samples, V.
    sample_time : float
        s.

    Returns
    -------
    f_lo, f_hi : float
        Hz.
    """
    x = np.asarray(u, dtype=float) - np.mean(u)
    p = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, sample_time)
    lo, top = f[1], 0.5 / sample_time
    n_sub = max(1, int(np.ceil(6 * np.log10(top / lo))))
    edges = np.geomspace(lo, top, n_sub + 1)
    levels = np.array([p[(f >= a) & (f < b)].mean() if np.any((f >= a) & (f < b)) else 0.0
                       for a, b in itertools.pairwise(edges)])
    if levels.max() <= 0:
        return float(lo), float(top)
    on = np.flatnonzero(levels >= levels.max() * 10 ** (-_COVERAGE_DB / 10))
    return float(edges[on[0]]), float(min(edges[on[-1] + 1], top))


def _excited(f: np.ndarray, power: np.ndarray, lo: float, hi: float, floor_db: float | None
             ) -> np.ndarray:
    """Select the lines in [lo, hi] whose input power is near their sub-band's strongest.

    Within ``floor_db`` of the strongest line of their sixth-decade sub-band (all lines in the
    band if ``floor_db`` is None).
    """
    sel = (f >= lo * (1 - 1e-9)) & (f <= hi) & (power > 0)
    if floor_db is None or not sel.any():
        return sel
    idx = np.flatnonzero(sel)
    band = np.floor(6 * np.log10(f[idx] / lo)).astype(np.int64)
    peak = np.zeros(band.max() + 1)
    np.maximum.at(peak, band, power[idx])
    keep = power[idx] >= peak[band] * 10 ** (-floor_db / 10)
    out = np.zeros_like(sel)
    out[idx[keep]] = True
    return out


def estimate_frf(
    record: Record | None = None,
    *,
    u: np.ndarray | None = None,
    y: np.ndarray | None = None,
    sample_time: float | None = None,
    method: str = "h1",
    f_min: float | None = None,
    f_max: float | None = None,
    detrend: str | None = "constant",
    resolution: float | None = None,
    input_floor_db: float | None = 40.0,
    check_excitation: bool = True,
    periods: int | None = None,
    drop_periods: int = 0,
) -> FrequencyResponse:
    """Estimate the frequency response from ``u`` to ``y``.

    Parameters
    ----------
    record : Record, optional
        A record (``t``, ``u``, ``y``); or give ``u``, ``y`` and ``sample_time``.
    u, y : array_like, optional
        Input (V) and output (m) samples.
    sample_time : float, optional
        s.
    method : {"h1", "fft"}
        Welch-averaged H1 with coherence, or the full-point FFT of the thesis.
    f_min, f_max : float, optional
        Band to return, Hz. Default: the band the input excites (:func:`excited_band`).
        ``f_max`` at or above Nyquist is refused.
    detrend : {"constant", "linear", None}
        Removed from both signals first (the mean by default).
    resolution : float, optional
        Frequency resolution of the H1 segments, Hz. Default ``f_min / 4`` (1/4 Hz without
        ``f_min``), limited by the record length.
    input_floor_db : float or None
        Keep only the lines whose input power is within this many dB of the strongest line of
        their sixth-decade sub-band: the excited lines of a multisine, every line of a chirp.
        Lines the input does not excite carry only noise divided by noise. None keeps all.
    check_excitation : bool
        Refuse a record whose input does not excite the band (see :func:`excitation_coverage`).
    periods : int, optional
        The record holds this many periods of a periodic excitation (a multisine): the first
        ``drop_periods`` (the transient) are dropped, and the FRF is the H1 estimate over the
        remaining periods, ``sum_p conj(U_p) Y_p / sum_p |U_p|^2`` on each line of one period
        (no leakage for a periodic input), with the coherence across periods (``method =
        "periodic"``; ``method`` is then not used). The record's length must be a whole
        number of periods.
    drop_periods : int
        Periods dropped at the start (with ``periods``).

    Returns
    -------
    FrequencyResponse
        On the kept lines of the band.

    Raises
    ------
    ParameterError
        Too few samples, a band outside (0, Nyquist), an input that does not excite the band.

    Examples
    --------
    A chirp through a known second-order plant (ZOH-discretised at 10 kHz): the estimate
    matches the closed form, the DC gain at low frequency and a peak of about ``1 / (2
    zeta) = 10`` times it at the natural frequency:

    >>> import control as ct
    >>> import numpy as np
    >>> from piezostage import signals
    >>> from piezostage.identification import estimate_frf
    >>> ts, fn, zeta, k = 1e-4, 300.0, 0.05, 1.2e-6
    >>> wn = 2 * np.pi * fn
    >>> plant = ct.c2d(ct.tf([k * wn**2], [1.0, 2 * zeta * wn, wn**2]), ts)
    >>> u = signals.log_chirp(f0=10.0, f1=1000.0, duration=20.0, amplitude=1.0, offset=0.0,
    ...                       sample_time=ts).values
    >>> y = ct.forced_response(plant, U=u).y[0]
    >>> frf = estimate_frf(u=u, y=y, sample_time=ts, f_min=20.0, f_max=800.0)
    >>> round(float(abs(frf.response[0])) / k, 1)
    1.0
    >>> peak = float(abs(frf.response[np.argmin(abs(frf.frequency - fn))])) / k
    >>> bool(9.0 < peak < 10.5)
    True
    """
    u, y, sample_time = record_arrays(record, u, y, sample_time, min_samples=MIN_SAMPLES)
    method = check_choice("method", method, ("h1", "fft"))
    if periods is not None:
        periods = check_integer("periods", periods, low=1, high=u.size // MIN_SAMPLES)
        drop_periods = check_integer("drop_periods", drop_periods, low=0, high=periods - 1)
        if u.size % periods:
            raise ParameterError("periods", periods, f"a divisor of the record's {u.size} "
                                 "samples (a whole number of periods)")
        L = u.size // periods
        u = u[drop_periods * L:]
        y = y[drop_periods * L:]
        method = "periodic"
    elif drop_periods:
        raise ParameterError("drop_periods", drop_periods, "0 without periods")
    if detrend not in (None, "none", "constant", "linear"):
        raise ParameterError("detrend", detrend, "one of: constant, linear, none")
    n = u.size
    fs = 1.0 / sample_time
    nyquist = 0.5 * fs
    df_record = fs / n
    lo = df_record if f_min is None else check_range("f_min", f_min, 0.0, nyquist, unit="Hz",
                                                     low_open=True, high_open=True)
    # the Nyquist line itself is refused, also when a file's time column rounds it up a little
    top = nyquist * (1 - 1e-6)
    hi = None if f_max is None else check_range("f_max", f_max, 0.0, top, unit="Hz",
                                                low_open=True)
    if f_min is None or f_max is None:
        auto_lo, auto_hi = excited_band(u, sample_time)
        lo = max(lo, auto_lo) if f_min is None else lo
        hi = min(top, auto_hi) if f_max is None else hi
    if not hi > lo:
        raise ParameterError("f_max", hi, f"> f_min = {lo:g} Hz", unit="Hz")
    if lo < df_record * (1 - 1e-9):
        raise ParameterError("f_min", lo, f">= 1 / record length = {df_record:g} Hz", unit="Hz")
    uu = _detrended(u, detrend)
    yy = _detrended(y, detrend)
    if check_excitation:
        if np.ptp(uu) == 0:
            raise ParameterError("data", "a constant input u", "an input that excites the band")
        share, coverage = excitation_coverage(uu, sample_time, lo, hi)
        if share < _BAND_POWER_MIN or coverage < _COVERAGE_MIN:
            raise ParameterError(
                "data", f"an input with {100 * share:.2g} % of its power in {lo:g}-{hi:g} Hz, "
                f"{100 * coverage:.0f} % of the band excited",
                f"an input with >= {100 * _BAND_POWER_MIN:g} % of its power in the band and "
                f">= {100 * _COVERAGE_MIN:g} % of its sixth-decade sub-bands within "
                f"{_COVERAGE_DB:g} dB of the strongest (a chirp or multisine covering the band)")
    if method == "periodic":
        kept = periods - drop_periods
        Up = np.fft.rfft(uu.reshape(kept, -1), axis=1)
        Yp = np.fft.rfft(yy.reshape(kept, -1), axis=1)
        f = np.fft.rfftfreq(L, sample_time)
        suu = np.sum(np.abs(Up) ** 2, axis=0)
        suy = np.sum(np.conj(Up) * Yp, axis=0)
        syy = np.sum(np.abs(Yp) ** 2, axis=0)
        sel = _excited(f, suu, lo, hi, input_floor_db)
        if not sel.any():
            raise ParameterError("f_min", lo, f"a band holding lines of the period "
                                 f"({1 / (L * sample_time):g} Hz apart)", unit="Hz")
        with np.errstate(invalid="ignore", divide="ignore"):
            coh = np.abs(suy[sel]) ** 2 / (suu[sel] * syy[sel])
        coh = np.where(np.isfinite(coh), np.clip(coh, 0.0, 1.0), 0.0) if kept > 1 \
            else np.full(int(sel.sum()), np.nan)
        return FrequencyResponse(frequency=f[sel], response=suy[sel] / suu[sel], coherence=coh,
                                 method="periodic", sample_time=float(sample_time))
    if method == "fft":
        U = np.fft.rfft(uu)
        Y = np.fft.rfft(yy)
        f = np.fft.rfftfreq(n, sample_time)
        sel = _excited(f, np.abs(U) ** 2, lo, hi, input_floor_db)
        return FrequencyResponse(frequency=f[sel], response=Y[sel] / U[sel],
                                 coherence=np.full(int(sel.sum()), np.nan), method="fft",
                                 sample_time=float(sample_time))
    res = resolution if resolution is not None else (lo / 4.0 if f_min is not None else 0.25)
    check_positive("resolution", res, unit="Hz")
    nperseg = int(min(n, max(MIN_SAMPLES, round(fs / res))))
    f, puu = scipy.signal.welch(uu, fs=fs, window="hann", nperseg=nperseg, detrend=False)
    _, pyy = scipy.signal.welch(yy, fs=fs, window="hann", nperseg=nperseg, detrend=False)
    _, puy = scipy.signal.csd(uu, yy, fs=fs, window="hann", nperseg=nperseg, detrend=False)
    sel = _excited(f, puu, lo, hi, input_floor_db)
    if not sel.any():
        raise ParameterError("f_min", lo, f"a band wider than the resolution {fs / nperseg:g} Hz",
                             unit="Hz")
    with np.errstate(invalid="ignore", divide="ignore"):
        coh = np.abs(puy[sel]) ** 2 / (puu[sel] * pyy[sel])
    coh = np.where(np.isfinite(coh), np.clip(coh, 0.0, 1.0), 0.0)
    return FrequencyResponse(frequency=f[sel], response=puy[sel] / puu[sel], coherence=coh,
                             method="h1", sample_time=float(sample_time))

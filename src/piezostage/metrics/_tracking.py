"""Figures of a closed-loop tracking run (thesis Tables 3.3 and 3.4).

VAF (Eq. 3.4), RMS, maximum and steady-state error, settling time, overshoot and ringing after
the reference's jumps.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numba
import numpy as np

from .._errors import ParameterError
from .._validate import check_positive
from ._metrics import _mean_abs_error_held, steady_state_error

__all__ = ["SettledError", "TrackingMetrics", "settled_error", "tracking_metrics"]

# ringing is measured from this long after a jump (a ZVD shaper's span at 132 Hz is 7.6 ms)
# until the next jump, at most _RINGING_WINDOW, in the band around the resonance
_RINGING_DELAY = 0.010
_RINGING_WINDOW = 0.2
_RINGING_BAND = (0.7, 1.4)
_SETTLING_BAND = 0.02  # fraction of the jump (or of the reference range for smooth references)
_JUMP = 0.01  # a sample-to-sample change above this fraction of the range is a jump


@dataclass(frozen=True)
class TrackingMetrics:
    """Figures of a tracking run (m and s; VAF in percent).

    Attributes
    ----------
    vaf_percent : float
        Eq. (3.4) with the reference as the "experimental" signal and the measured position as
        the "model" (Tables 3.3 and 3.4).
    rms_error, max_error : float
        Of ``r - y_meas``, m.
    steady_state_error : float
        Mean absolute error over the last 20 % of every constant level (last 20 % of the record
        for a reference that never holds), measured position, m.
    settling_time : float
        Largest time after a reference jump until the true position stays within 2 % of the
        jump (until the next jump), over the jumps after which it settles; for a reference
        without jumps, the time after which ``|r - y_true|`` stays within 2 % of the reference
        range. NaN if it never settles.
    overshoot_percent : float
        Largest overshoot of the true position past a new level, percent of the jump (NaN
        without jumps).
    unsettled_steps : int
        Jumps after which the position never settled (e.g. a level below what the stage
        reaches on its falling branch at the lowest voltage).
    ringing_percent : float
        Oscillation while converging (thesis Fig. 3.27): the largest peak-to-peak of the true
        position's component near the resonance (zero-phase band-pass, 0.7 to 1.4 times
        ``resonance_frequency``) from 10 ms after a jump to the next jump (at most 0.2 s),
        percent of the jump. NaN without jumps or without a resonance.
    rms_error_true, max_error_true : float
        Of ``r - y_true`` (what the sensor noise hides), m.
    """

    vaf_percent: float
    rms_error: float
    max_error: float
    steady_state_error: float
    settling_time: float
    overshoot_percent: float
    unsettled_steps: int
    rms_error_true: float
    max_error_true: float
    ringing_percent: float = float("nan")

    def as_dict(self) -> dict:
        """Return the figures by name.

        Returns
        -------
        dict
            Field name to value (m, s, percent).
        """
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@numba.njit(cache=True, error_model="numpy")
def _first_pass(r, ym, min_run):
    # the range of r, the sums of r and of r - ym (for their means), and whether r holds one
    # value for min_run samples or more (steady_state_error's levels; none in a sine)
    n = r.shape[0]
    lo = r[0]
    hi = r[0]
    sr = 0.0
    se = 0.0
    held = False
    a = 0
    for k in range(n):
        rk = r[k]
        lo = min(lo, rk)
        hi = max(hi, rk)
        sr += rk
        se += rk - ym[k]
        if k == n - 1 or r[k + 1] - rk != 0.0:
            if k + 1 - a >= min_run:
                held = True
            a = k + 1
    return lo, hi, sr, se, held


@numba.njit(cache=True, error_model="numpy")
def _second_pass(r, ym, yt, mr, me, jump, band):
    # the jumps (samples k with |r[k] - r[k-1]| > jump; none for jump < 0), the last sample
    # with |yt - r| > band (-1 if none), VAF's variances about the means mr and me (the
    # two-pass variance np.var computes), and the RMS and largest |r - ym| and |r - yt|
    n = r.shape[0]
    out = np.empty(n, dtype=np.int64)
    m = 0
    last = -1
    vr = 0.0
    ve = 0.0
    sq = 0.0
    mx = 0.0
    sqt = 0.0
    mxt = 0.0
    for k in range(n):
        rk = r[k]
        if jump >= 0.0 and k > 0 and abs(rk - r[k - 1]) > jump:
            out[m] = k
            m += 1
        if abs(yt[k] - rk) > band:
            last = k
        dr = rk - mr
        e = rk - ym[k]
        et = rk - yt[k]
        vr += dr * dr
        ve += (e - me) * (e - me)
        sq += e * e
        sqt += et * et
        mx = max(mx, abs(e))
        mxt = max(mxt, abs(et))
    return (out[:m].copy(), last, vr / n, ve / n, math.sqrt(sq / n), mx, math.sqrt(sqt / n),
            mxt)


@numba.njit(cache=True, error_model="numpy")
def _jump_indices(r, fraction):
    # samples k whose change r[k] - r[k-1] exceeds fraction times the range of r (none for a
    # constant r): np.flatnonzero(np.abs(np.diff(r)) > fraction * span) + 1 in two passes
    lo = r[0]
    hi = r[0]
    for k in range(1, r.shape[0]):
        lo = min(lo, r[k])
        hi = max(hi, r[k])
    out = np.empty(r.shape[0], dtype=np.int64)
    m = 0
    span = hi - lo
    if span == 0.0:
        return out[:0]
    for k in range(1, r.shape[0]):
        if abs(r[k] - r[k - 1]) > fraction * span:
            out[m] = k
            m += 1
    return out[:m].copy()


def _jumps(r: np.ndarray) -> np.ndarray:
    return _jump_indices(np.ascontiguousarray(r, dtype=float), _JUMP)


def _ringing_percent(yt: np.ndarray, r: np.ndarray, jumps: np.ndarray, ts: float,
                     frequency: float | None) -> float:
    if frequency is None or jumps.size == 0:
        return float("nan")
    import scipy.signal

    lo, hi = (c * frequency * 2.0 * ts for c in _RINGING_BAND)  # fractions of Nyquist
    if hi >= 1.0:
        return float("nan")
    sos = scipy.signal.butter(2, [lo, hi], btype="bandpass", output="sos")
    band = scipy.signal.sosfiltfilt(sos, yt)
    d0 = round(_RINGING_DELAY / ts)
    w = round(_RINGING_WINDOW / ts)
    bounds = np.concatenate([jumps, [r.size]])
    worst = 0.0
    for a, b in itertools.pairwise(bounds):
        seg = band[a + d0:min(b, a + w)]
        if seg.size:
            worst = max(worst, 100.0 * float(np.ptp(seg)) / abs(r[a] - r[a - 1]))
    return worst


def tracking_metrics(t: np.ndarray, r: np.ndarray, y_meas: np.ndarray,
                     y_true: np.ndarray, *, lead_steps: int = 0,
                     resonance_frequency: float | None = None) -> TrackingMetrics:
    """Score a run (see :class:`TrackingMetrics` for the definitions).

    Parameters
    ----------
    t : ndarray or float
        Sample times, s (uniform), or the sample time Ts itself, s (only Ts is used).
    r : ndarray
        Reference, m.
    y_meas : ndarray
        Measured position, m.
    y_true : ndarray
        True position, m.
    lead_steps : int
        Samples before each jump that are left out of the previous level's settling and
        overshoot, because a previewed (advanced) reference moves the stage there on purpose
        (an input shaper's advance).
    resonance_frequency : float, optional
        The mode whose ringing is measured, Hz (``ringing_percent``; None: not measured).

    Returns
    -------
    TrackingMetrics
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(r, dtype=float)
    ym = np.asarray(y_meas, dtype=float)
    yt = np.asarray(y_true, dtype=float)
    ts = check_positive("t", float(t), unit="s") if t.ndim == 0 else float(t[1] - t[0])
    if not (r.ndim == 1 and r.size >= 2 and ym.shape == r.shape and yt.shape == r.shape):
        raise ParameterError("y_meas", f"shape {ym.shape} (y_true {yt.shape})",
                             f"the shape of r, {r.shape}, >= 2 samples")
    r, ym, yt = (np.ascontiguousarray(a) for a in (r, ym, yt))
    # two compiled passes over the three signals for every figure but the per-jump ones (the
    # jumps, the settling of a smooth reference, the error figures and whether a level is
    # held): the same operations in the same order as one pass per figure, so the same bits,
    # and a third of the memory traffic of a long record
    n = r.size
    lo, hi, sr, se, held = _first_pass(r, ym, 10)
    span = hi - lo
    jumps, last, var_r, var_e, rms, mx, rms_t, mx_t = _second_pass(
        r, ym, yt, sr / n, se / n, _JUMP * span if span != 0.0 else -1.0,
        _SETTLING_BAND * span)
    unsettled = 0
    if jumps.size:
        bounds = np.concatenate([jumps, [r.size]])
        settle = 0.0
        overshoot = 0.0
        for a, b_next in itertools.pairwise(bounds):
            b = b_next - lead_steps if b_next < r.size else b_next
            b = max(b, a + 1)
            step = r[a] - r[a - 1]
            band = _SETTLING_BAND * abs(step)
            out = np.flatnonzero(np.abs(yt[a:b] - r[a:b]) > band)
            if out.size and out[-1] == b - a - 1:
                unsettled += 1
            elif out.size:
                settle = max(settle, (out[-1] + 1) * ts)
            past = np.sign(step) * (yt[a:b] - r[a:b])
            overshoot = max(overshoot, 100.0 * float(past.max()) / abs(step))
        if unsettled == jumps.size:
            settle = float("nan")
    else:
        if last < 0:
            settle = 0.0
        elif last == r.size - 1:
            settle = float("nan")
            unsettled = 1
        else:
            settle = float((last + 1) * ts)
        overshoot = float("nan")
    if var_r == 0:
        raise ParameterError("y_e", "a constant signal", "a signal with non-zero variance")
    empty = np.empty(0, dtype=np.int64)
    sse = (steady_state_error(r, ym) if held else
           _mean_abs_error_held(r, ym, empty, empty, window=None, hold_fraction=0.2))
    return TrackingMetrics(
        vaf_percent=float(100.0 * (1.0 - var_e / var_r)), rms_error=rms, max_error=mx,
        steady_state_error=sse, settling_time=settle,
        overshoot_percent=overshoot, unsettled_steps=unsettled,
        rms_error_true=rms_t, max_error_true=mx_t,
        ringing_percent=_ringing_percent(yt, r, jumps, ts, resonance_frequency))


@dataclass(frozen=True)
class SettledError:
    """The error of a run after it first came within a band of the reference.

    Attributes
    ----------
    index : int
        First sample with ``|r - y| <= band`` (-1 if none).
    vaf_percent : float
        VAF (Eq. 3.4) of ``y`` against ``r`` from ``index`` on, percent (100 for a constant
        reference there; NaN if ``index`` is -1).
    max_error : float
        Largest ``|r - y|`` from ``index`` on (over the whole run if ``index`` is -1), in the
        signals' unit.
    """

    index: int
    vaf_percent: float
    max_error: float


@numba.njit(cache=True, error_model="numpy")
def _settled_error(r, y, band):
    # the first sample within the band, then the means and the two-pass variances of r and of
    # the error from there, and the largest error: three compiled passes, no temporaries
    n = r.shape[0]
    k = -1
    mx = 0.0
    for i in range(n):
        e = abs(r[i] - y[i])
        if e <= band:
            k = i
            break
        mx = max(mx, e)
    if k < 0:
        return -1, np.nan, mx
    sr = 0.0
    se = 0.0
    for i in range(k, n):
        sr += r[i]
        se += r[i] - y[i]
    m = n - k
    mr = sr / m
    me = se / m
    vr = 0.0
    ve = 0.0
    mx = 0.0
    for i in range(k, n):
        e = r[i] - y[i]
        vr += (r[i] - mr) * (r[i] - mr)
        ve += (e - me) * (e - me)
        mx = max(mx, abs(e))
    vaf = 100.0 * (1.0 - ve / vr) if vr > 0.0 else 100.0
    return k, vaf, mx


def settled_error(r: np.ndarray, y: np.ndarray, *, band: float) -> SettledError:
    """Score a run after it first came within ``band`` of the reference.

    Used to tell a start-up transient (a reference that starts away from where the stage
    rests) from a loop that does not follow (a limit cycle).

    Parameters
    ----------
    r, y : array_like
        Reference and output, 1-D, same shape and unit (m for a position).
    band : float
        Half-width of the band, in the signals' unit, >= 0.

    Returns
    -------
    SettledError
        The first sample in the band, the VAF and the largest error from there.
    """
    r = np.ascontiguousarray(r, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    if r.ndim != 1 or r.size < 1 or y.shape != r.shape:
        raise ParameterError("y", f"shape {y.shape}", f"the shape of r, {r.shape}, 1-D, "
                             ">= 1 sample")
    if not band >= 0:
        raise ParameterError("band", band, ">= 0, in the signals' unit")
    k, vaf_, mx = _settled_error(r, y, float(band))
    return SettledError(index=int(k), vaf_percent=float(vaf_), max_error=float(mx))

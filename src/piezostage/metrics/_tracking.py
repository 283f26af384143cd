"""Figures of a closed-loop tracking run (thesis Tables 3.3 and 3.4).

VAF (Eq. 3.4), RMS, maximum and steady-state error, settling time, overshoot and ringing after
the reference's jumps.
"""

from __future__ import annotations

import itertools
import math

import numba
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive
from .._zero_phase import zero_phase_butter
from ._metrics import _held_picks, _held_runs

__all__ = ["SettledError", "SettledScore", "TrackingMetrics", "TrackingScore", "reference_jumps",
           "ringing_percent", "settled_error", "tracking_metrics"]

# ringing is measured from this long after a jump (a ZVD shaper's span at 132 Hz is 7.6 ms)
# until the next jump, at most _RINGING_WINDOW, in the band around the resonance
_RINGING_DELAY = 0.010
_RINGING_WINDOW = 0.2
_RINGING_BAND = (0.7, 1.4)
_SETTLING_BAND = 0.02  # fraction of the jump (or of the reference range for smooth references)
_JUMP = 0.01  # a sample-to-sample change above this fraction of the range is a jump


@frozen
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
def _reference_passes(r, min_run, fraction):
    # what the figures need of the reference alone, in one compiled call: its range, its
    # variance about its mean (two-pass, as np.var), the runs of one held value of min_run
    # samples or more (steady_state_error's levels, _held_runs) and the jumps beyond fraction
    # of the range (_jump_indices)
    n = r.shape[0]
    lo = r[0]
    hi = r[0]
    sr = 0.0
    for k in range(n):
        lo = min(lo, r[k])
        hi = max(hi, r[k])
        sr += r[k]
    starts, ends = _held_runs(r, min_run)
    return lo, hi, _variance_about(r, sr / n), starts, ends, _jump_indices(r, fraction)


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _measured_block(r, k0, ym, acc, pa, pb, off, i0, picked):
    # samples k0 .. k0 + len(ym) - 1 of the measured error e = r - ym: acc = (the shift c,
    # the first sample's error; the sums of d = e - c and of d^2; the sum of e^2; the largest
    # |e|) carried over the blocks (sequential sums: the same bits whatever the blocks), and
    # |e| of the samples steady_state_error counts (ranges [pa[i], pb[i]), increasing, from i0
    # on) into picked[off[i] + k - pa[i]]
    if k0 == 0 and ym.shape[0] > 0:
        acc[0] = r[0] - ym[0]
    c, sd, sd2, sq, mx = acc[0], acc[1], acc[2], acc[3], acc[4]
    for j in range(ym.shape[0]):
        e = r[k0 + j] - ym[j]
        d = e - c
        sd += d
        sd2 += d * d
        sq += e * e
        mx = max(mx, abs(e))
    acc[1], acc[2], acc[3], acc[4] = sd, sd2, sq, mx
    k1 = k0 + ym.shape[0]
    for i in range(i0, pa.shape[0]):
        if pa[i] >= k1:
            break
        for k in range(max(pa[i], k0), min(pb[i], k1)):
            picked[off[i] + k - pa[i]] = abs(r[k] - ym[k - k0])


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _true_block(r, k0, yt, band, acc):
    # samples k0 .. k0 + len(yt) - 1 of the true position: acc = (the last sample with
    # |yt - r| > band, -1 if none; the sum of (r - yt)^2; the largest |r - yt|) carried over
    # the blocks (sequential: the same bits whatever the blocks)
    last, sqt, mxt = acc[0], acc[1], acc[2]
    for j in range(yt.shape[0]):
        rk = r[k0 + j]
        if abs(yt[j] - rk) > band:
            last = float(k0 + j)
        et = rk - yt[j]
        sqt += et * et
        mxt = max(mxt, abs(et))
    acc[0], acc[1], acc[2] = last, sqt, mxt


@numba.njit(cache=True, error_model="numpy")
def _variance_about(r, mr):
    # r's variance about its mean mr (the two-pass variance np.var computes)
    vr = 0.0
    for k in range(r.shape[0]):
        dr = r[k] - mr
        vr += dr * dr
    return vr / r.shape[0]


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


def reference_jumps(r: np.ndarray) -> np.ndarray:
    """Give the steps of a reference, as the overshoot and settling figures see them.

    Parameters
    ----------
    r : ndarray
        Reference, 1-D.

    Returns
    -------
    ndarray of int64
        The samples ``k`` where ``r[k] - r[k - 1]`` exceeds 1 % of ``r``'s range (none for a
        constant or smooth reference).
    """
    return _jump_indices(np.ascontiguousarray(r, dtype=float), _JUMP)


def _ringing_percent(yt: np.ndarray, r: np.ndarray, jumps: np.ndarray, ts: float,
                     frequency: float | None) -> float:
    if frequency is None or jumps.size == 0:
        return float("nan")
    lo, hi = (c * frequency * 2.0 * ts for c in _RINGING_BAND)  # fractions of Nyquist
    if hi >= 1.0:
        return float("nan")
    bandpass = zero_phase_butter(2, (lo, hi), btype="bandpass")
    if yt.size <= bandpass.edge:  # sosfiltfilt's default padding: too short to filter
        return float("nan")
    band = bandpass.apply(yt)
    d0 = round(_RINGING_DELAY / ts)
    w = round(_RINGING_WINDOW / ts)
    bounds = np.concatenate([jumps, [r.size]])
    worst = 0.0
    for a, b in itertools.pairwise(bounds):
        seg = band[a + d0:min(b, a + w)]
        if seg.size:
            worst = max(worst, 100.0 * float(np.ptp(seg)) / abs(r[a] - r[a - 1]))
    return worst


def ringing_percent(r: np.ndarray, y_true: np.ndarray, *, sample_time: float,
                    resonance_frequency: float | None) -> float:
    """Measure a run's ringing after the reference's jumps (:class:`TrackingMetrics`).

    Parameters
    ----------
    r, y_true : ndarray
        Reference and true position, m, 1-D, the same shape.
    sample_time : float
        Ts, s.
    resonance_frequency : float or None
        The mode whose ringing is measured, Hz (None: not measured).

    Returns
    -------
    float
        ``ringing_percent`` as :func:`tracking_metrics` gives it, percent (NaN without jumps
        or without a resonance).
    """
    r = np.ascontiguousarray(r, dtype=float)
    yt = np.ascontiguousarray(y_true, dtype=float)
    if r.ndim != 1 or r.size < 2 or yt.shape != r.shape:
        raise ParameterError("y_true", f"shape {yt.shape}", f"the shape of r, {r.shape}, 1-D, "
                             ">= 2 samples")
    ts = check_positive("sample_time", float(sample_time), unit="s")
    return _ringing_percent(yt, r, _jump_indices(r, _JUMP), ts, resonance_frequency)


def _shifted_variance(s1: float, s2: float, m: float) -> float:
    # the variance from one-pass sums of d = x - c, c a shift near the data (its first
    # value): E[d^2] - E[d]^2 loses only the digits of E[d]^2 / var, not those of a large mean
    md = s1 / m
    return max(s2 / m - md * md, 0.0)


def _next_block(name: str, k0: int, block, done: int, n: int) -> np.ndarray:
    # a block of a streamed signal: 1-D, starting where the last ended, within the record
    b = np.ascontiguousarray(block, dtype=float)
    if k0 != done or b.ndim != 1 or k0 + b.size > n:
        raise ParameterError(name, f"block of shape {b.shape} at sample {k0}",
                             f"the next 1-D block, from sample {done}, within the "
                             f"reference's {n} samples")
    return b


class TrackingScore:
    """The figures of a tracking run, its measured position given block by block.

    What :func:`tracking_metrics` computes, for a run whose measured position is not kept:
    the closed loop hands each block of ``y_meas`` to :meth:`add` as it is computed, and
    :meth:`metrics` gives the figures once every sample has been added, from the true position
    given whole (the per-step settling, overshoot and ringing figures read it) or, for a
    reference without steps (:attr:`streams_true`), block by block too (:meth:`add_true`).
    The sums run over the samples in order whatever the blocks, so the figures are those of
    :func:`tracking_metrics` (which is this, fed with one block), bit for bit.

    Parameters
    ----------
    r : ndarray
        Reference, m, 1-D, >= 2 samples (not copied: keep it unchanged until :meth:`metrics`).
    """

    def __init__(self, r: np.ndarray) -> None:
        r = np.ascontiguousarray(r, dtype=float)
        if not (r.ndim == 1 and r.size >= 2):
            raise ParameterError("r", f"shape {r.shape}", "a 1-D array of >= 2 samples")
        self._r = r
        self._lo, self._hi, self._var_r, starts, ends, self._jumps = _reference_passes(
            r, 10, _JUMP)
        # steady_state_error's counted samples: the end of every level held >= 10 samples,
        # else the record's last 20 % (its definition, _held_picks)
        picks = _held_picks(r.size, starts, ends, window=None, hold_fraction=0.2)
        self._pa = np.array([a for a, _ in picks], dtype=np.int64)
        self._pb = np.array([b for _, b in picks], dtype=np.int64)
        sizes = self._pb - self._pa
        self._off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self._picked = np.empty(int(sizes.sum()))
        self._acc = np.zeros(5)
        self._done = 0
        self._band = _SETTLING_BAND * (self._hi - self._lo)  # a smooth reference's settling
        self._true_acc = np.array([-1.0, 0.0, 0.0])
        self._true_done = 0

    @property
    def streams_true(self) -> bool:
        """Whether the true position may be given block by block (:meth:`add_true`).

        True for a reference without steps: no per-step figure reads the true position.
        """
        return self._jumps.size == 0

    def add(self, k0: int, y_meas: np.ndarray) -> None:
        """Add the measured position of samples ``k0`` to ``k0 + len(y_meas) - 1``.

        Parameters
        ----------
        k0 : int
            Its first sample; blocks come in order, each starting where the last ended.
        y_meas : ndarray
            Measured position, m (read during the call only).
        """
        ym = _next_block("y_meas", k0, y_meas, self._done, self._r.size)
        i0 = int(np.searchsorted(self._pb, k0, side="right"))
        _measured_block(self._r, k0, ym, self._acc, self._pa, self._pb, self._off, i0,
                        self._picked)
        self._done += ym.size

    def add_true(self, k0: int, y_true: np.ndarray) -> None:
        """Add the true position of samples ``k0`` to ``k0 + len(y_true) - 1``.

        Only where :attr:`streams_true`; :meth:`metrics` is then called without ``y_true``.

        Parameters
        ----------
        k0 : int
            Its first sample; blocks come in order, each starting where the last ended.
        y_true : ndarray
            True position, m (read during the call only).
        """
        if not self.streams_true:
            raise ParameterError("y_true", "given block by block", "the whole record: the "
                                 f"reference has {self._jumps.size} steps, whose settling, "
                                 "overshoot and ringing read it")
        yt = _next_block("y_true", k0, y_true, self._true_done, self._r.size)
        _true_block(self._r, k0, yt, self._band, self._true_acc)
        self._true_done += yt.size

    def metrics(self, sample_time: float, y_true: np.ndarray | None = None, *,
                lead_steps: int = 0, resonance_frequency: float | None = None,
                ringing: bool = True) -> TrackingMetrics:
        """Score the run (see :class:`TrackingMetrics` and :func:`tracking_metrics`).

        Parameters
        ----------
        sample_time : float
            Ts, s.
        y_true : ndarray, optional
            True position, m, the reference's shape; None when every sample was given to
            :meth:`add_true`.
        lead_steps : int
            As in :func:`tracking_metrics`.
        resonance_frequency : float, optional
            As in :func:`tracking_metrics`, Hz.
        ringing : bool
            Measure ``ringing_percent`` (False: NaN, one zero-phase band-pass of the true
            position less, for a run whose ringing nobody reads; :func:`ringing_percent`
            gives it later).

        Returns
        -------
        TrackingMetrics
        """
        r = self._r
        ts = check_positive("sample_time", float(sample_time), unit="s")
        if self._done != r.size:
            raise ParameterError("y_meas", f"{self._done} samples added",
                                 f"every one of the reference's {r.size} samples")
        if y_true is None:
            if self._true_done != r.size:
                raise ParameterError("y_true", f"None ({self._true_done} true samples added)",
                                     f"the true position, shape {r.shape}, or every sample "
                                     "of it given to add_true")
            yt, true_acc = None, self._true_acc
        else:
            yt = np.ascontiguousarray(y_true, dtype=float)
            if yt.shape != r.shape:
                raise ParameterError("y_true", f"shape {yt.shape}", f"the shape of r, {r.shape}")
            true_acc = np.array([-1.0, 0.0, 0.0])
            _true_block(r, 0, yt, self._band, true_acc)
        return _score(ts, r, yt, self._lo, self._hi, self._var_r, self._acc, self._picked,
                      self._jumps, true_acc, lead_steps,
                      resonance_frequency if ringing else None)


def _level_ends(bounds: np.ndarray, n: int, lead_steps: int) -> np.ndarray:
    # the end of each level's settling and overshoot window: the next jump less the preview
    # (lead_steps), at least one sample after the jump; the last level runs to the end
    ends = bounds[1:] - lead_steps
    ends[-1] = n
    return np.maximum(ends, bounds[:-1] + 1)


@numba.njit(cache=True, error_model="numpy")
def _level_figures(r, yt, bounds, ends, band_fraction):
    # per level i (samples bounds[i] to ends[i] - 1, after the jump at bounds[i]): the last
    # sample (from the jump) with |yt - r| beyond band_fraction times the jump, -1 if none;
    # the largest sign(jump) (yt - r), NaN if any is
    m = bounds.shape[0] - 1
    last_out = np.full(m, -1, dtype=np.int64)
    past_max = np.empty(m)
    for i in range(m):
        a = bounds[i]
        step = r[a] - r[a - 1]
        band = band_fraction * abs(step)
        sign = np.sign(step)
        top = -np.inf
        for k in range(a, ends[i]):
            d = yt[k] - r[k]
            if abs(d) > band:
                last_out[i] = k - a
            v = sign * d
            if np.isnan(v):
                top = np.nan
            elif v > top:
                top = v
        past_max[i] = top
    return last_out, past_max


def _score(ts, r, yt, lo, hi, var_r, acc, picked, jumps, true_acc, lead_steps,
           resonance_frequency):
    # every figure from r's, the true error's sums (and y_true itself for the per-jump ones)
    # and the measured error's sums: the same operations in the same order as one pass per
    # figure
    n = r.size
    last = int(true_acc[0])
    rms_t = math.sqrt(true_acc[1] / n)
    mx_t = float(true_acc[2])
    _, sd, sd2, sq, mx = (float(v) for v in acc)
    # the variance of the error in one pass (the two-pass form would need the whole y_meas),
    # about the first sample's error: within ~1e-14 % of VAF of the two-pass value (tested)
    var_e = _shifted_variance(sd, sd2, n)
    rms = math.sqrt(sq / n)
    unsettled = 0
    if jumps.size:
        bounds = np.concatenate([jumps, [r.size]])
        ends = _level_ends(bounds, r.size, lead_steps)
        last_out, past_max = _level_figures(r, yt, bounds, ends, _SETTLING_BAND)
        settle = 0.0
        overshoot = 0.0
        for i in range(jumps.size):
            a, b = bounds[i], ends[i]
            step = r[a] - r[a - 1]
            if last_out[i] >= 0 and last_out[i] == b - a - 1:
                unsettled += 1
            elif last_out[i] >= 0:
                settle = max(settle, (last_out[i] + 1) * ts)
            overshoot = max(overshoot, 100.0 * float(past_max[i]) / abs(step))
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
    if var_r == 0 or hi == lo:  # a constant r: the rounding of its mean can leave var_r > 0
        raise ParameterError("r", "a constant reference", "a reference that varies (VAF "
                             "divides by its variance)")
    # steady_state_error: the mean (numpy's) of |r - y_meas| over its counted samples, in order
    sse = float(np.mean(picked))
    return TrackingMetrics(
        vaf_percent=float(100.0 * (1.0 - var_e / var_r)), rms_error=rms, max_error=mx,
        steady_state_error=sse, settling_time=settle,
        overshoot_percent=overshoot, unsettled_steps=unsettled,
        rms_error_true=rms_t, max_error_true=mx_t,
        ringing_percent=_ringing_percent(yt, r, jumps, ts, resonance_frequency))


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

    Notes
    -----
    The algorithm of :class:`TrackingScore` with ``y_meas`` as one block: a run scored block
    by block gets the same figures, bit for bit. The error variance of VAF is one pass,
    ``mean(d^2) - mean(d)^2`` with ``d = e - e[0]``: within 1e-14 % of VAF of the two-pass
    form even with an error's mean 50 times its spread (tested).
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(r, dtype=float)
    ym = np.asarray(y_meas, dtype=float)
    yt = np.asarray(y_true, dtype=float)
    ts = check_positive("t", float(t), unit="s") if t.ndim == 0 else float(t[1] - t[0])
    if not (r.ndim == 1 and r.size >= 2 and ym.shape == r.shape and yt.shape == r.shape):
        raise ParameterError("y_meas", f"shape {ym.shape} (y_true {yt.shape})",
                             f"the shape of r, {r.shape}, >= 2 samples")
    score = TrackingScore(r)
    score.add(0, ym)
    return score.metrics(ts, yt, lead_steps=lead_steps,
                         resonance_frequency=resonance_frequency)


@frozen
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


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _settled_block(r, k0, y, band, st):
    # samples k0 .. of y. st = (first sample with |r - y| <= band, -1 before it is seen; the
    # largest |r - y| before it; from it on: the count, the sums of d and d^2 with d the error
    # less the first settled sample's (a shift that keeps the one-pass variance's rounding at
    # a few eps of it), the largest |r - y|; the shift)
    k, mx_before, m, s1, s2, mx, c = st[0], st[1], st[2], st[3], st[4], st[5], st[6]
    for j in range(y.shape[0]):
        e = r[k0 + j] - y[j]
        if k < 0.0:
            if abs(e) <= band:
                k = float(k0 + j)
                c = e
            else:
                mx_before = max(mx_before, abs(e))
                continue
        d = e - c
        m += 1.0
        s1 += d
        s2 += d * d
        mx = max(mx, abs(e))
    st[0], st[1], st[2], st[3], st[4], st[5], st[6] = k, mx_before, m, s1, s2, mx, c


class SettledScore:
    """:func:`settled_error` of a run whose position is given block by block.

    Parameters
    ----------
    r : ndarray
        Reference, 1-D (not copied: keep it unchanged until :meth:`result`).
    band : float
        Half-width of the band, in the signals' unit, >= 0.
    """

    def __init__(self, r: np.ndarray, *, band: float) -> None:
        r = np.ascontiguousarray(r, dtype=float)
        if r.ndim != 1 or r.size < 1:
            raise ParameterError("r", f"shape {r.shape}", "a non-empty 1-D array")
        if not band >= 0:
            raise ParameterError("band", band, ">= 0, in the signals' unit")
        self._r = r
        self._band = float(band)
        self._st = np.array([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        self._done = 0

    def add(self, k0: int, y: np.ndarray) -> None:
        """Add the position of samples ``k0`` to ``k0 + len(y) - 1``.

        Parameters
        ----------
        k0 : int
            Its first sample; blocks come in order, each starting where the last ended.
        y : ndarray
            Position, the reference's unit (read during the call only).
        """
        y = _next_block("y", k0, y, self._done, self._r.size)
        _settled_block(self._r, k0, y, self._band, self._st)
        self._done += y.size

    def result(self) -> SettledError:
        """Give the figures once every sample has been added.

        Returns
        -------
        SettledError
        """
        if self._done != self._r.size:
            raise ParameterError("y", f"{self._done} samples added",
                                 f"every one of the reference's {self._r.size} samples")
        k, mx_before, m, s1, s2, mx, _ = (float(v) for v in self._st)
        if k < 0:
            return SettledError(index=-1, vaf_percent=float("nan"), max_error=mx_before)
        rk = self._r[int(k):]
        vr = _variance_about(rk, float(np.sum(rk)) / rk.size)
        ve = _shifted_variance(s1, s2, m)
        vaf = 100.0 * (1.0 - ve / vr) if vr > 0.0 else 100.0
        return SettledError(index=int(k), vaf_percent=float(vaf), max_error=mx)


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

    Notes
    -----
    The algorithm of :class:`SettledScore` with ``y`` as one block (the same figures, bit for
    bit, for a run given block by block). The error's variance is a one-pass sum about the
    first settled sample's error; the reference's is two-pass.
    """
    r = np.ascontiguousarray(r, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    if r.ndim != 1 or r.size < 1 or y.shape != r.shape:
        raise ParameterError("y", f"shape {y.shape}", f"the shape of r, {r.shape}, 1-D, "
                             ">= 1 sample")
    score = SettledScore(r, band=band)
    score.add(0, y)
    return score.result()

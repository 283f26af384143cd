"""Tracking and step-response figures of merit.

VAF is the thesis's Eq. (3.4) (Babuska): ``100 (1 - var(y_e - y_m) / var(y_e))`` in percent,
with ``y_e`` the experimental (reference) signal and ``y_m`` the model (or tracking) output, as
in Tables 3.3 and 3.4. Step figures follow the usual definitions (MATLAB ``stepinfo``,
python-control's ``step_info``, which computes them): rise time 10 to 90 %, settling into a
+/-2 % band of the step, overshoot relative to the step.
"""

from __future__ import annotations

import numba
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_range

__all__ = [
    "StepInfo",
    "max_abs_error",
    "rms_error",
    "steady_state_error",
    "step_info",
    "vaf",
]


def _pair(y_e: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(y_e, dtype=float)
    b = np.asarray(y_m, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or a.size < 2:
        raise ParameterError("y_m", f"shape {b.shape}", f"the shape of y_e, {a.shape}, >= 2 samples")
    return a, b


def vaf(y_e: np.ndarray, y_m: np.ndarray) -> float:
    """Variance accounted for, percent (thesis Eq. 3.4); 100 for a perfect model.

    ``VAF = 100 (1 - var(y_e - y_m) / var(y_e))``: a constant offset between the two does not
    count, and a model worse than the mean of ``y_e`` gives a negative VAF.

    Parameters
    ----------
    y_e : array_like
        Experimental (reference) signal, 1-D, any unit (m for a displacement).
    y_m : array_like
        Model or tracking output, same shape and unit as ``y_e``.

    Returns
    -------
    float
        VAF in percent, at most 100.

    Raises
    ------
    ParameterError
        If the shapes differ, a signal has fewer than 2 samples, or ``y_e`` is constant (the
        VAF is undefined).

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.metrics import vaf
    >>> y_e = np.array([1.0, 2.0, 3.0, 4.0])          # variance 1.25
    >>> round(vaf(y_e, y_e + 0.5), 6)                 # an offset does not count
    100.0
    >>> round(vaf(y_e, np.array([1.0, 2.0, 3.0, 5.0])), 6)  # error variance 0.1875
    85.0
    """
    a, b = _pair(y_e, y_m)
    var = np.var(a)
    if var == 0:
        raise ParameterError("y_e", "a constant signal", "a signal with non-zero variance")
    return float(100.0 * (1.0 - np.var(a - b) / var))


def rms_error(y_e: np.ndarray, y_m: np.ndarray) -> float:
    """Root-mean-square of ``y_e - y_m``.

    Parameters
    ----------
    y_e, y_m : array_like
        Reference and output, 1-D, same shape and unit (m for a displacement).

    Returns
    -------
    float
        RMS error, in the signals' unit.

    Examples
    --------
    >>> from piezostage.metrics import rms_error
    >>> rms_error([0.0, 0.0, 0.0, 0.0], [1.0, -1.0, 1.0, -1.0])
    1.0
    """
    a, b = _pair(y_e, y_m)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def max_abs_error(y_e: np.ndarray, y_m: np.ndarray) -> float:
    """Largest ``|y_e - y_m|``.

    Parameters
    ----------
    y_e, y_m : array_like
        Reference and output, 1-D, same shape and unit (m for a displacement).

    Returns
    -------
    float
        Maximum absolute error, in the signals' unit.
    """
    a, b = _pair(y_e, y_m)
    return float(np.max(np.abs(a - b)))


def steady_state_error(
    reference: np.ndarray, y: np.ndarray, *, window: int | None = None, hold_fraction: float = 0.2
) -> float:
    """Mean absolute error over the settled part of every constant segment of ``reference``.

    The reference is split into runs of constant value; in each run (of at least 10 samples)
    the last ``hold_fraction`` of its samples (or the last ``window`` samples) count. For a
    reference that never holds a value (a sine), the last ``hold_fraction`` of the record is
    used.

    Parameters
    ----------
    reference : array_like
        Reference, 1-D (m for a position reference).
    y : array_like
        Output, same shape and unit as ``reference``.
    window : int, optional
        Number of samples at the end of each run that count; default: ``hold_fraction`` of
        the run.
    hold_fraction : float
        Fraction of each run (or of the record) that counts, in (0, 1].

    Returns
    -------
    float
        Mean absolute error over the counted samples, in the signals' unit.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.metrics import steady_state_error
    >>> r = np.repeat([0.0, 1.0], 100)
    >>> y = r + np.where(np.arange(200) % 100 < 50, 0.5, 0.1)  # transient, then 0.1 off
    >>> round(steady_state_error(r, y), 12)
    0.1
    """
    r, yy = _pair(reference, y)
    check_range("hold_fraction", hold_fraction, 0.0, 1.0, low_open=True)
    # the held runs (>= 10 samples) in one compiled pass: a sine has none, and the numpy
    # form (diff, flatnonzero, bounds) made five record-long temporaries for it
    starts, ends = _held_runs(r, 10)
    return _mean_abs_error_held(r, yy, starts, ends, window=window, hold_fraction=hold_fraction)


def _held_picks(n: int, starts, ends, *, window, hold_fraction) -> list[tuple[int, int]]:
    # the sample ranges steady_state_error counts, in increasing order: the end of every held
    # run (starts, ends), or the record's end when there is none
    picks = []
    for a, b in zip(starts, ends, strict=True):
        m = window if window is not None else max(1, int(hold_fraction * (b - a)))
        picks.append((max(int(a), int(b) - m), int(b)))
    if not picks:
        m = window if window is not None else max(1, int(hold_fraction * n))
        picks = [(max(0, n - m), n)]  # (as in a run: at most the whole)
    return picks


def _mean_abs_error_held(r, yy, starts, ends, *, window, hold_fraction) -> float:
    # steady_state_error's mean over the held runs (starts, ends), or over the record's end
    # when there is none
    picks = _held_picks(r.size, starts, ends, window=window, hold_fraction=hold_fraction)
    if len(picks) == 1:  # one range: slices, the same values in the same order, no gather
        a, b = picks[0]
        return float(np.mean(np.abs(r[a:b] - yy[a:b])))
    idx = np.concatenate([np.arange(a, b) for a, b in picks])
    return float(np.mean(np.abs(r[idx] - yy[idx])))


@numba.njit(cache=True, error_model="numpy")
def _held_runs(r, min_length):
    # (starts, ends) of the runs of equal consecutive values (split where r[k + 1] - r[k] !=
    # 0, as np.diff(r) != 0 splits them) of at least min_length samples: counted, then filled
    n = r.shape[0]
    m = 0
    starts = np.empty(0, dtype=np.int64)
    ends = np.empty(0, dtype=np.int64)
    for stage in range(2):
        if stage == 1:
            if m == 0:
                break  # no run (a sine): no second pass
            starts = np.empty(m, dtype=np.int64)
            ends = np.empty(m, dtype=np.int64)
        m = 0
        a = 0
        for k in range(n):
            if k == n - 1 or r[k + 1] - r[k] != 0.0:
                if k + 1 - a >= min_length:
                    if stage == 1:
                        starts[m] = a
                        ends[m] = k + 1
                    m += 1
                a = k + 1
    return starts, ends


@frozen
class StepInfo:
    """Figures of a step response, as :func:`step_info` returns them.

    Attributes
    ----------
    rise_time : float
        Time from the lower to the upper rise limit, s (NaN if never reached).
    settling_time : float
        Time from the step after which the response stays in the band, s (NaN if it never
        settles).
    overshoot_percent : float
        Peak beyond the final value, percent of the step (0 without overshoot).
    peak : float
        Largest value of the response (in the direction of the step), in its unit.
    peak_time : float
        Time of the peak from the step, s.
    initial_value, final_value : float
        Values the step is measured between, in the response's unit.
    """

    rise_time: float
    settling_time: float
    overshoot_percent: float
    peak: float
    peak_time: float
    initial_value: float
    final_value: float


def step_info(
    t: np.ndarray,
    y: np.ndarray,
    *,
    initial_value: float | None = None,
    final_value: float | None = None,
    step_time: float = 0.0,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> StepInfo:
    """Rise time, settling time and overshoot of a step response.

    Parameters
    ----------
    t, y : array_like
        Time (s) and response (any unit, m for a displacement).
    initial_value, final_value : float, optional
        Values the step goes between, in the unit of ``y``. Default: ``y`` at the step time
        and the mean of the last 5 % of the record.
    step_time : float
        When the step is applied, s; times are measured from it.
    settling_band : float
        Half-width of the settling band as a fraction of the step size.
    rise_limits : (float, float)
        Fractions of the step that bound the rise time.

    Returns
    -------
    StepInfo
        ``settling_time`` is NaN if the response never settles, ``rise_time`` NaN if it never
        reaches the upper rise limit.

    Notes
    -----
    The figures are MATLAB's and python-control's (:func:`control.step_info`, which computes
    them here on the response normalised to go from 0 to 1); this function adds the step
    time, a non-zero initial value and the final value estimated from the record's end.

    Examples
    --------
    A first-order lag ``1 - exp(-t / tau)`` rises (10 to 90 %) in ``tau ln 9`` and settles
    into 2 % in ``tau ln 50``:

    >>> import numpy as np
    >>> from piezostage.metrics import step_info
    >>> tau = 0.1
    >>> t = np.arange(0.0, 2.0, 1e-4)
    >>> info = step_info(t, 1.0 - np.exp(-t / tau), final_value=1.0)
    >>> print(f"{info.rise_time:.3f} {tau * np.log(9):.3f}")  # to the 0.1 ms grid
    0.220 0.220
    >>> print(f"{info.settling_time:.3f} {tau * np.log(50):.3f}")
    0.391 0.391
    """
    tt, yy = _pair(t, y)
    check_range("settling_band", settling_band, 0.0, 1.0, low_open=True, high_open=True)
    lo, hi = rise_limits
    check_range("rise_limits[0]", lo, 0.0, 1.0, high_open=True)
    check_range("rise_limits[1]", hi, lo, 1.0, low_open=True)
    after = tt >= step_time
    if after.sum() < 2:
        raise ParameterError("step_time", step_time, f"< the last sample time {tt[-1]:g} s", unit="s")
    ta, ya = tt[after] - step_time, yy[after]
    y0 = float(ya[0]) if initial_value is None else float(initial_value)
    yf = float(np.mean(ya[-max(1, ya.size // 20):])) if final_value is None else float(final_value)
    span = yf - y0
    if span == 0:
        raise ParameterError("final_value", yf, f"different from the initial value {y0:g}")
    z = (ya - y0) / span  # normalised: 0 -> 1
    # python-control's step_info measures from 0 to its final value and puts the band around
    # that value; on the normalised response that is our definition, so it computes the rise
    # and settling times and the overshoot. Two cases it does not cover are handled here: a
    # response that never reaches a rise limit (it raises IndexError: ours is NaN) and the
    # peak, which it takes of |y| (an undershoot below -1 would count as the peak).
    if z.max() >= hi:
        import control  # lazily: python-control takes ~1 s to import

        info = control.step_info(z, T=ta, yfinal=1.0, SettlingTimeThreshold=settling_band,
                                 RiseTimeLimits=(lo, hi))
        rise = float(info["RiseTime"])
        settle = float(info["SettlingTime"])
        overshoot = float(info["Overshoot"])
    else:  # below the upper rise limit throughout: no rise, no overshoot
        rise, overshoot = float("nan"), 0.0
        outside = np.flatnonzero(np.abs(z - 1.0) >= settling_band)  # the band as control's
        k = outside[-1] + 1 if outside.size else 0
        settle = float(ta[k]) if k < z.size else float("nan")
    k_peak = int(np.argmax(z))
    return StepInfo(rise_time=rise, settling_time=settle, overshoot_percent=overshoot,
                    peak=float(ya[k_peak]), peak_time=float(ta[k_peak]), initial_value=y0,
                    final_value=yf)

"""Iterative learning control (ILC) for a reference repeated trial after trial.

Each trial is a fresh closed-loop run (:func:`~piezostage.control.track`) from the same initial
state, with its own noise seed (real sensor noise differs from trial to trial). Between trials
the learned signal ``l`` (m), added to the loop reference after the shaper and ZPETC
(``track(..., learned=l)``), is updated from the measured error of the trial just run::

    e_j     = r_d - y_meas,j                      (r_d: the reference the design asks for)
    l_{j+1} = Q[l_j] + gain * L[Q[e_j]]

- ``L`` is the inverse of the closed loop that ``l`` enters, taken from the design (i.e. from
  the identified models): the ZPETC filter of that loop (:attr:`TrackingDesign.zpetc_ff` with
  feedforward, :attr:`TrackingDesign.zpetc_pi` without), applied offline to the whole recorded
  error with its preview, so that ``L G_cl`` has zero phase (Tomizuka 1987).
- ``Q`` is a zero-phase Butterworth low-pass (``scipy.signal.sosfiltfilt``, forward and
  backward, so its gain is ``|H_butter|^2`` and its phase 0) with cut-off ``cutoff_frequency``:
  the robustness filter. Above its cut-off the model is not trusted and the measured error is
  mostly sensor noise, so nothing is learned there. With ``Q`` applied to the error before
  ``L`` (equal to ``Q[l + gain L e]`` inside the record, since both are linear time-invariant)
  the inverse never sees the noise it would amplify at the record's ends.
- ``r_d`` is the shaped reference for the architectures that shape it (the input shaper
  defines the motion the stage can make without ringing), the reference itself otherwise.

Learning law (``law``). ``"inverse"`` is the update above. ``"gradient"`` is the adjoint
(steepest-descent) law ``l_{j+1} = l_j + (gain / max|G|^2) G^T[Q[e_j]]`` (Owens 2016), with ``G``
the same identified closed loop (the ZPETC's ``loop_num/loop_den``, from ``l`` to ``y``) and
``G^T`` its adjoint over the record: the same filter run backwards in time from rest at the
record's end (:func:`ilc_adjoint`, the transpose of the lifted lower-triangular Toeplitz
matrix of ``G``'s impulse response). ``G^T G`` is real and non-negative at every frequency, so
the law has zero phase by construction (Q, zero phase too, is kept on the error: the stage's
resonance moved 20 % down from the model's puts the phase error past 90 degrees between the two
resonances, where the plain gradient diverges); per frequency the error contracts as
``1 - (gain / max|G|^2) |H_Q|^2 conj(G_model) G_true``: monotonically for ``0 < gain < 2`` wherever the
model's phase error is below 90 degrees, fastest where the loop gain is high and not at all
where ``|G|`` is small (above the loop's band the law learns nothing, the noise and the
unmodelled dynamics are left alone). It does not spread a corner's error over
``+-1/(2 f_c)`` as a zero-phase Q does; its correction reaches back before an error by the
loop's own impulse response (``G^T`` is anti-causal). ``hold`` (s) sets the update to 0 over
that long before each step of the reference (before the shaper starts it): the correction for
a step must not move the stage before the step, where it would count as overshoot of the
level before (the gradient of a corner where the command sits at a rail otherwise rings back
into the previous dwell). Q still defines the in-band error, the noise floor and the stop.

Saturation (``mask_saturation``, default on). Where the amplifier command sits at a limit and
the error asks to go further (below ``u_min`` with ``y > r_d``, above ``u_max`` with
``y < r_d``), no learned input can act: the amplifier clips it. Those samples' error is set to
zero before ``Q`` and ``L`` (ILC anti-windup), so the learned signal does not wind up into the
rail and lengthen the time spent there (measured on the 0-150 um sine with the integral
feedback: without it the command sits at 0 V for 5.5 % of the record instead of 4.4 %, and
the true error off the rail is 55 nm RMS instead of 48 nm).

Feedback during learning (``feedback``). ``"design"``: the design's PI. ``"integral"``: the
same loop with the proportional gain removed, the design's integral gain kept
(:func:`ilc_learning_design`): the learned feedforward carries the repeating motion, the
servo stays on to hold what does not repeat (creep, drift), as in commercial
"dynamic digital linearisation". The reason is the sensor noise: the proportional path puts
``kp * n`` on the stack at every frequency up to Nyquist (0.3 V RMS for the default design and
0.5 um noise), and the hysteresis and the play, being rate independent, turn every such
voltage reversal into a position change that differs from trial to trial; the integral path
low-passes the noise (``ki / s``). The loop is slower, so it suits smooth periodic references;
on steps its overshoot is larger (docs/control.md).

Gain schedule (``gain_schedule``). ``"constant"``: ``gain`` at every update. ``"harmonic"``:
``gain / j`` for the update after trial j. Near the floor each trial's correction
``L[Q[e_j]]`` is the repeating error plus that trial's in-band noise; with ``gain / j`` the
learned signal is their running mean (stochastic approximation), so the noise learned into it
falls as ``1 / sqrt(j)`` instead of staying at one trial's worth. With ``harmonic_start`` k
the gain stays at ``gain`` up to trial k and falls as ``gain k / j`` after it (the slow
gradient law needs the first trials at full gain). The noise-floor stop is not
applied then. Measured on the 150 um sine centred in the reachable band (integral feedback, Q
60 Hz, seeds 0-2): true RMS 46-53 nm from trial 4 on, against 57-101 nm with the constant gain
(Q 20 Hz) and 61-69 nm (Q 40 Hz).

Convergence (Norrlof & Gunnarsson 2002): for a linear loop the error contracts where
``|Q (1 - gain L G_cl)| < 1``; with ``L G_cl`` real and close to 1 below the cut-off, any
``0 < gain < 2`` converges there; model error up to ``|1 - L G_cl| < 1`` is tolerated.

Noise floor and stop rule. Only the error that repeats from trial to trial can be learned.
The first trial is run twice with the same learned signal and two noise seeds; the part of
the measured error that differs between the two, inside Q's band,
``rms(Q[e_1 - e_1']) / sqrt(2)``, is the **in-band noise floor**: sensor noise, and the stage's
response to the noise the loop feeds back (dither through the hysteresis), which no learning
removes. Learning stops when ``rms(Q[e_j]) <= stop_factor * floor``. Reported beside it: the
sensor noise estimated from the measured error itself, robustly,
``sigma = 1.4826 median(|d - median(d)|) / sqrt(2)`` (``d`` the first difference of the error:
the tracking error changes little from one sample to the next, the noise's difference has the
variance ``2 sigma^2``, and the median ignores the few samples at corners), and what white
noise of that sigma alone would leave in Q's band, ``sigma^2 mean_w(|H_Q|^2 |S|^2)`` with
``S = 1/(1 + C P)`` the design's sensitivity (:func:`ilc_noise_floor`).

References
----------
D. A. Bristow, M. Tharayil, A. G. Alleyne, "A survey of iterative learning control", IEEE
Control Systems 26 (2006) 96-114. M. Norrlof, S. Gunnarsson, "Time and frequency domain
convergence properties in iterative learning control", Int. J. Control 75 (2002) 1114-1126.
D. H. Owens, "Iterative Learning Control: An Optimization Paradigm", Springer (2016), ch. 7
(steepest-descent / gradient ILC).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numba
import numpy as np
import scipy.signal

from .._atomic import atomic_write_text
from .._errors import DataFileError, ParameterError
from .._frozen import frozen
from .._json import jsonable
from .._validate import check_choice, check_integer, check_positive, check_range
from .._zero_phase import ZeroPhaseFilter, zero_phase_butter
from ..metrics import reference_jumps
from ..signals import Signal
from ..stage import VirtualStage
from ._discrete import sensitivity
from ._pi import PIDesign
from ._tracking import (
    CONTROLLERS,
    TrackingDesign,
    TrackingResult,
    _with_ringing,
    design_tracking,
    track,
)

__all__ = ["ILC_FEEDBACK", "ILC_GAIN_SCHEDULES", "ILC_LAWS", "LEARNED_FORMAT", "ILCIteration", "ILCResult", "LearnedFeedforward",
           "ilc_adjoint", "ilc_learning_design", "ilc_noise_floor", "ilc_trial_seed", "learn_ilc",
           "noise_rms_estimate", "read_learned", "write_learned"]

ILC_FEEDBACK = ("design", "integral")
ILC_GAIN_SCHEDULES = ("constant", "harmonic")
ILC_LAWS = ("inverse", "gradient")

LEARNED_FORMAT = "piezostage-learned-feedforward"
_LEARNED_VERSION = 1

_MAD_TO_SIGMA = 1.482602218505602  # 1 / Phi^-1(3/4): MAD of a normal sample -> its sigma
_FLOOR_GRID = 20001  # frequency points from 0 to Nyquist for the in-band noise floor


@frozen
class ILCIteration:
    """Figures of one trial (m; VAF in percent).

    Attributes
    ----------
    trial : int
        1 for the first run (with the initial learned signal, zeros by default).
    seed : int
        Noise seed of the trial (:func:`ilc_trial_seed`).
    rms_error, vaf_percent, rms_error_true, max_error_true : float
        As :class:`TrackingMetrics` (``rms_error`` and VAF from the measured position).
    overshoot_percent : float
        As :class:`TrackingMetrics` (NaN for a reference without jumps).
    inband_error : float
        ``rms(Q[r_d - y_meas])``, the learnable part of the measured error, m.
    noise_rms : float
        Sensor noise estimated from this trial's measured error, m.
    learned_rms : float
        RMS of the learned signal applied in this trial, m.
    """

    trial: int
    seed: int
    rms_error: float
    vaf_percent: float
    rms_error_true: float
    max_error_true: float
    overshoot_percent: float
    inband_error: float
    noise_rms: float
    learned_rms: float

    def as_dict(self) -> dict:
        """Give the trial's figures as a JSON-able dict.

        Returns
        -------
        dict
            Field name -> value (m, percent), as in the attributes.
        """
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@frozen
class ILCResult:
    """Outcome of :func:`learn_ilc`.

    Attributes
    ----------
    controller : str
        The tracking architecture learned with (``"pi+ff+zpetc"``, ...).
    iterations : tuple of ILCIteration
        One per trial run, in order.
    learned : ndarray
        The learned signal (m) of the trial with the smallest in-band error ``rms(Q[e])``
        (``final``; the total RMS of the measured error is mostly sensor noise near the
        floor, the in-band error is what learning acts on): the one to reuse
        (``track(..., learned=...)``, ``piezostage track --learned-in``).
    final : TrackingResult
        That trial's run.
    best_trial : int
        The trial (1, 2, ...) ``learned`` comes from.
    noise_rms : float
        Sensor noise estimate, m: the median of the trials' estimates.
    inband_noise_floor : float
        Measured in-band noise floor ``rms(Q[e_1 - e_1']) / sqrt(2)``, m (the stop rule's).
    white_noise_floor : float
        What white sensor noise of ``noise_rms`` alone leaves in Q's band (:func:`ilc_noise_floor`),
        m.
    repeat_seed : int
        Noise seed of the repeated first trial (:func:`ilc_trial_seed` ``(seed, 0)``).
    stop_reason : str
        ``"noise floor"`` or ``"iterations"``.
    gain, cutoff_frequency, stop_factor : float
        Learning gain, Q's cut-off (Hz), stop factor.
    filter_order : int
        Order of the Butterworth prototype of Q (the zero-phase Q has twice that order).
    sample_time : float
        s.
    feedback : {"design", "integral"}
        The feedback the trials ran with (:func:`ilc_learning_design`).
    mask_saturation : bool
        Whether the error at the amplifier's limits was left out of the learning.
    design : TrackingDesign
        The design the trials ran with (the learned signal belongs to its loop).
    gain_schedule : {"constant", "harmonic"}
        ``gain`` at every update, or ``gain / j`` after trial j (module docstring).
    law : {"inverse", "gradient"}
        The learning law (module docstring).
    hold : float
        s, the update held at 0 before each reference step (gradient law).
    harmonic_start : int
        Last trial at full gain with the harmonic schedule.
    """

    controller: str
    iterations: tuple[ILCIteration, ...]
    learned: np.ndarray
    final: TrackingResult
    best_trial: int
    noise_rms: float
    inband_noise_floor: float
    white_noise_floor: float
    repeat_seed: int
    stop_reason: str
    gain: float
    cutoff_frequency: float
    stop_factor: float
    filter_order: int
    sample_time: float
    feedback: str = "design"
    mask_saturation: bool = True
    design: TrackingDesign | None = None
    gain_schedule: str = "constant"
    law: str = "inverse"
    hold: float = 0.0
    harmonic_start: int = 1

    def info(self) -> dict:
        """Summarise the learning for a JSON report.

        Returns
        -------
        dict
            ``ilc_*`` settings and outcome, and the noise figures (m), in SI.
        """
        return {"learning": "ilc", "ilc_gain": self.gain,
                "ilc_cutoff_frequency": self.cutoff_frequency,
                "ilc_filter_order": self.filter_order, "ilc_stop_factor": self.stop_factor,
                "ilc_trials": len(self.iterations), "ilc_best_trial": self.best_trial,
                "ilc_stop_reason": self.stop_reason, "ilc_feedback": self.feedback,
                "ilc_mask_saturation": self.mask_saturation,
                "ilc_gain_schedule": self.gain_schedule, "ilc_law": self.law,
                "ilc_hold": self.hold, "ilc_harmonic_start": self.harmonic_start,
                "noise_rms_estimate": self.noise_rms,
                "inband_noise_floor": self.inband_noise_floor,
                "white_noise_floor": self.white_noise_floor, "ilc_repeat_seed": self.repeat_seed}


def ilc_trial_seed(seed: int, trial: int) -> int:
    """Derive the noise seed of one trial from the base seed.

    The first word of ``numpy.random.SeedSequence((seed, trial))``, so trials differ and the
    same base seed gives the same trials.

    Parameters
    ----------
    seed : int
        Base seed of the learning.
    trial : int
        Trial number, 1, 2, ... (0: the repeated first trial of the noise floor).

    Returns
    -------
    int
        The trial's noise seed.
    """
    return int(np.random.SeedSequence((int(seed), int(trial))).generate_state(1)[0])


def noise_rms_estimate(error: np.ndarray) -> float:
    """Estimate the white-noise RMS in a measured error signal.

    From the median absolute deviation of its first difference (robust to the few large
    differences at reference corners).

    Parameters
    ----------
    error : array_like
        Measured tracking error, 1-D, >= 3 samples, m.

    Returns
    -------
    float
        Noise RMS, m.
    """
    e = np.ascontiguousarray(error, dtype=float)
    if e.ndim != 1 or e.size < 3:
        raise ParameterError("error", f"shape {e.shape}", "a 1-D array of >= 3 samples")
    return float(_MAD_TO_SIGMA * _mad_of_differences(e) / np.sqrt(2.0))


def _median_in_place(a: np.ndarray) -> float:
    # np.median(a)'s value, a reordered: one selection (numpy's introselect) of the middle
    # order statistic, the lower middle one for an even size the largest below it, their
    # mean (a + b) / 2 as np.median takes it; NaN if any element is. np.median selects three
    # (the two middle ones and the largest, its NaN check) in a copy
    if np.isnan(a.max()):
        return float("nan")
    h = a.size // 2
    a.partition(h)
    if a.size % 2:
        return float(a[h])
    return float((a[:h].max() + a[h]) / 2.0)


def _mad_of_differences(e: np.ndarray) -> float:
    # median(|d - median(d)|) with d = diff(e), in one buffer
    d = np.diff(e)
    m = _median_in_place(d)
    np.subtract(d, m, out=d)
    np.abs(d, out=d)
    return _median_in_place(d)


def _q_filter(cutoff: float, order: int, sample_time: float) -> ZeroPhaseFilter:
    nyq = 0.5 / sample_time
    check_range("cutoff_frequency", cutoff, 0.0, nyq, unit="Hz", low_open=True, high_open=True)
    return zero_phase_butter(order, cutoff / nyq)


def ilc_learning_design(design: TrackingDesign, stage: VirtualStage, *,
                        feedback: str = "integral") -> TrackingDesign:
    """Give the design whose loop the ILC trials run (module docstring, "Feedback during learning").

    ``"design"`` returns ``design``. ``"integral"`` redesigns it from the same models (the
    design's plant, delay, Bouc-Wen model, its rest state and play, shaper kind, structure, PI
    discretisation, anti-windup and notches: nothing new identified) with the PI's
    proportional gain set to 0 and its integral gain kept; the ZPETC filters (and so ``L``)
    are those of that loop.

    Parameters
    ----------
    design : TrackingDesign
        The tracking design (from :func:`design_tracking`).
    stage : VirtualStage
        The stage the trials run on.
    feedback : {"design", "integral"}
        The feedback during learning.

    Returns
    -------
    TrackingDesign
        ``design`` itself, or the integral-only redesign.
    """
    check_choice("feedback", feedback, ILC_FEEDBACK)
    if feedback == "design":
        return design
    if design.hysteresis_kind != "bouc-wen" or design.hysteresis is None:
        raise ParameterError("feedback", feedback, "'design' with a Prandtl-Ishlinskii "
                             "feedforward (the integral loop is redesigned from a Bouc-Wen "
                             "model)")
    st = design.settings
    return design_tracking(
        stage, plant=design.plant, plant_source=design.plant_source,
        pi=PIDesign(kp=0.0, ki=design.pi.ki, method="manual"), method=st.pi.method,
        anti_windup=st.anti_windup, notches=st.notches, hysteresis=design.hysteresis,
        hysteresis_source=design.hysteresis_source, hysteresis_play=design.hysteresis_play,
        hysteresis_rest_state=design.hysteresis_rest_state,
        feedforward_structure=design.feedforward_structure,
        feedforward_gain_from=design.feedforward_gain_from,
        shaper="none" if design.shaper is None else design.shaper.kind,
        shaper_phase="centroid" if design.shaper is None else design.shaper.phase,
        plant_delay=design.plant_delay)


def ilc_adjoint(num: np.ndarray, den: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Apply the adjoint of a causal filter over a finite record: ``G^T x``.

    ``G`` (``num/den``, ascending powers of z^-1) maps a record from rest to its response,
    the lifted lower-triangular Toeplitz matrix of its impulse response; ``G^T`` is the same
    filter run backwards in time from rest at the record's end (anti-causal, the phase
    reversed: ``G^T G`` has zero phase).

    Parameters
    ----------
    num, den : array_like
        The filter, ascending powers of z^-1, ``den[0] != 0``.
    signal : array_like
        The record, 1-D (any unit).

    Returns
    -------
    ndarray
        ``G^T x``, the record's length and unit times the filter's.
    """
    x = np.ascontiguousarray(signal, dtype=float)
    return scipy.signal.lfilter(num, den, x[::-1])[::-1]




def _step_hold(r: np.ndarray, lead: int, hold_steps: int) -> np.ndarray:
    """Mask (1 = learn) that is 0 over ``hold_steps`` samples before each step of ``r``.

    A step is what the overshoot metric calls a jump (``tracking_metrics``): a change from one
    sample to the next above 1 % of the reference's range; a smooth reference has none.
    """
    keep = np.ones(r.size)
    if hold_steps > 0:
        for k in reference_jumps(r):
            end = max(k - lead, 0)
            keep[max(end - hold_steps, 0):end] = 0.0
    return keep


def _peak_gain(num: np.ndarray, den: np.ndarray, sample_time: float) -> float:
    f = np.linspace(0.0, 0.5 / sample_time, _FLOOR_GRID)
    _, h = scipy.signal.freqz(num, den, worN=f, fs=1.0 / sample_time)
    return float(np.max(np.abs(h)))


@numba.njit(cache=True, error_model="numpy")
def _masked_error(r_d, r, y, u, u_min, u_max):
    # r_d - y, zero where the command u sits at a limit and the error r - y asks to go
    # further (module docstring, "Saturation"), in one pass
    e = np.empty(y.shape[0])
    for k in range(y.shape[0]):
        ek = r[k] - y[k]
        if (u[k] <= u_min and ek < 0) or (u[k] >= u_max and ek > 0):
            e[k] = 0.0
        else:
            e[k] = r_d[k] - y[k]
    return e


def ilc_noise_floor(design: TrackingDesign, *, noise_rms: float, cutoff_frequency: float,
                    filter_order: int = 2) -> float:
    """Compute the RMS that white sensor noise leaves in ``Q[e]``.

    The measured error's noise is ``-S n`` (``S = 1/(1 + P N C_y)`` of the design's loop,
    :func:`~piezostage.control.sensitivity`), filtered
    by the zero-phase Q (power gain ``|H_butter|^4``): ``sqrt(noise_rms^2 mean(|H|^4 |S|^2))``
    over 0 to Nyquist.

    Parameters
    ----------
    design : TrackingDesign
        The design whose PI loop ``S`` is taken from.
    noise_rms : float
        RMS of the white sensor noise, m.
    cutoff_frequency : float
        Cut-off of Q, Hz (below Nyquist).
    filter_order : int
        Order of Q's Butterworth prototype.

    Returns
    -------
    float
        The in-band noise floor, m.
    """
    pi = design.settings.pi
    ts = pi.sample_time
    q = _q_filter(cutoff_frequency, filter_order, ts)
    # S = 1 / (1 + P N C_y): not 1 - T once the proportional path filters the measurement
    s_num, s_den = sensitivity(design.plant, pi, notches=design.settings.notches,
                               delay=design.plant_delay)
    key = (np.ascontiguousarray(v, dtype=float).tobytes() for v in (s_num, s_den))
    return float(noise_rms * np.sqrt(_inband_gain(q, *key, ts)))


@functools.lru_cache(maxsize=32)
def _inband_gain(q: ZeroPhaseFilter, s_num: bytes, s_den: bytes, ts: float) -> float:
    # mean(|H_Q|^4 |S|^2) over 0 to Nyquist: the same for every learning on one loop and Q
    # (the four architectures share the design's S)
    f = np.linspace(0.0, 0.5 / ts, _FLOOR_GRID)
    _, hq = scipy.signal.sosfreqz(q.sos, worN=f, fs=1.0 / ts)
    _, s = scipy.signal.freqz(np.frombuffer(s_num), np.frombuffer(s_den), worN=f, fs=1.0 / ts)
    return np.mean(np.abs(hq) ** 4 * np.abs(s) ** 2)


def learn_ilc(
    reference: Signal | np.ndarray,
    controller: str = "pi+ff+zpetc",
    *,
    design: TrackingDesign | None = None,
    stage: VirtualStage | None = None,
    iterations: int = 10,
    gain: float = 1.0,
    cutoff_frequency: float = 10.0,
    filter_order: int = 2,
    stop_factor: float = 1.2,
    seed: int = 0,
    initial: np.ndarray | None = None,
    check_stroke: bool = True,
    progress=None,
    feedback: str = "design",
    mask_saturation: bool = True,
    gain_schedule: str = "constant",
    law: str = "inverse",
    hold: float = 0.0,
    harmonic_start: int = 1,
) -> ILCResult:
    """Learn a feedforward for ``reference`` repeated trial after trial (see the module).

    Parameters
    ----------
    reference : Signal or array_like
        Position reference of one trial, m, at the stage's sample time.
    controller : {"pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"}
        The architecture of the trials.
    design : TrackingDesign, optional
        Default :func:`design_tracking` of ``stage``. ``L`` and the noise floor come from it:
        design it from identified models.
    stage : VirtualStage, optional
        Default ``VirtualStage()``.
    iterations : int
        Most trials to run (>= 1); the first runs with ``initial``, and once more with
        another seed for the noise floor (``iterations + 1`` runs at most).
    gain : float
        Learning gain, in (0, 2).
    cutoff_frequency : float
        Cut-off of the zero-phase Butterworth Q, Hz (its -6 dB point: filtfilt squares the
        prototype's gain).
    filter_order : int
        Order of the Butterworth prototype, 1 to 8.
    stop_factor : float
        Stop once ``rms(Q[e]) <= stop_factor * ilc_noise_floor(...)`` (>= 1).
    seed : int
        Base noise seed; trial j uses :func:`ilc_trial_seed` ``(seed, j)``.
    initial : array_like, optional
        Learned signal of the first trial (e.g. from a file), m; default zeros.
    check_stroke : bool
        As :func:`track`.
    progress : callable, optional
        ``progress(done_runs, iterations + 1)`` after each run.
    feedback : {"design", "integral"}
        Feedback during the trials: the design's PI, or its integral part alone
        (:func:`ilc_learning_design`; for smooth periodic references).
    mask_saturation : bool
        Leave the error out of the learning where the amplifier sits at a limit and the error
        asks to go further (see the module).
    gain_schedule : {"constant", "harmonic"}
        ``"constant"``: every update uses ``gain``. ``"harmonic"``: the update after trial j
        uses ``gain / j``, so that the learned signal becomes the running mean of the trials'
        corrections and the noise learned into it averages out (module docstring); the
        noise-floor stop is then not applied (all ``iterations`` trials run).
    law : {"inverse", "gradient"}
        ``"inverse"``: ``l_{j+1} = Q[l_j] + gain L[Q[e_j]]`` with L the design's ZPETC.
        ``"gradient"``: ``l_{j+1} = l_j + (gain / max|G|^2) G^T[Q[e_j]]`` with G the
        identified closed loop from ``l`` to ``y`` and ``G^T`` its adjoint
        (:func:`ilc_adjoint`); no Q on ``l`` (module docstring).
    hold : float
        s, 0 to 1 (gradient law only): the update is held at 0 over this long before each
        step of the reference (a change between two samples above 1 % of its range, the
        overshoot metric's jump; less the shaper's advance), so that no correction moves the
        stage before a step. 0 (default): no hold; a smooth reference has no steps.
    harmonic_start : int
        With ``gain_schedule="harmonic"``: the update after trial j uses ``gain`` up to
        ``j = harmonic_start`` and ``gain * harmonic_start / j`` after it (1: ``gain / j``
        throughout).

    Returns
    -------
    ILCResult
        The trials' figures, the learned signal (m) and the best trial's run.
    """
    check_choice("controller", controller, CONTROLLERS)
    check_choice("feedback", feedback, ILC_FEEDBACK)
    check_choice("gain_schedule", gain_schedule, ILC_GAIN_SCHEDULES)
    check_choice("law", law, ILC_LAWS)
    check_range("hold", hold, 0.0, 1.0, unit="s")
    if hold > 0.0 and law != "gradient":
        raise ParameterError("hold", hold, "0 with the inverse law (a hold before the steps is "
                             "the gradient law's)", unit="s")
    harmonic_start = check_integer("harmonic_start", harmonic_start, low=1, high=1000)
    if harmonic_start > 1 and gain_schedule != "harmonic":
        raise ParameterError("harmonic_start", harmonic_start,
                             "1 unless gain_schedule='harmonic'")
    iterations = check_integer("iterations", iterations, low=1, high=1000)
    check_range("gain", gain, 0.0, 2.0, low_open=True, high_open=True)
    filter_order = check_integer("filter_order", filter_order, low=1, high=8)
    check_positive("stop_factor", stop_factor)
    if stop_factor < 1.0:
        raise ParameterError("stop_factor", stop_factor, ">= 1 (the floor is noise alone)")
    stage = stage if stage is not None else VirtualStage()
    ts = stage.params.sample_time
    q = _q_filter(cutoff_frequency, filter_order, ts)
    design = design if design is not None else design_tracking(stage)
    design = ilc_learning_design(design, stage, feedback=feedback)
    r = np.ascontiguousarray(reference.values if isinstance(reference, Signal) else reference,
                             dtype=float)
    use_ff = "ff" in controller.split("+")
    shaped = design.shaper is not None and controller != "pi"
    r_d = design.shaper.apply(r) if shaped else r
    inverse = design.zpetc_ff if use_ff else design.zpetc_pi
    if law == "gradient":
        step = gain / _peak_gain(inverse.loop_num, inverse.loop_den, ts) ** 2
        lead = design.shaper.advance_steps if shaped else 0
        keep = _step_hold(r, lead, int(round(hold / ts)))
    ell = np.zeros_like(r) if initial is None else np.array(initial, dtype=float)
    if ell.shape != r.shape or not np.all(np.isfinite(ell)):
        raise ParameterError("initial", f"array of shape {ell.shape}",
                             f"a finite 1-D array of the reference's length {r.size} (m)")
    rows: list[ILCIteration] = []
    noise: list[float] = []
    best: tuple[float, TrackingResult, np.ndarray] | None = None
    stop_reason = "iterations"
    runs = 0
    total = iterations + 1

    def run(sj):
        nonlocal runs
        # the ringing of the best trial alone is reported: measured once, at the end
        res = track(reference, controller, design=design, stage=stage, seed=sj,
                    check_stroke=check_stroke, learned=ell, ringing=False)
        runs += 1
        if progress is not None:
            progress(runs, total)
        if mask_saturation:
            u = res.u_command if res.u_command is not None else res.u
            e = _masked_error(r_d, r, res.y, u, design.settings.u_min, design.settings.u_max)
        else:
            e = r_d - res.y
        return res, q.apply(e)

    repeat_seed = ilc_trial_seed(seed, 0)
    _, eq_repeat = run(repeat_seed)
    floor = float("nan")
    for j in range(1, iterations + 1):
        sj = ilc_trial_seed(seed, j)
        res, eq = run(sj)
        if j == 1:
            floor = float(np.sqrt(np.mean((eq - eq_repeat) ** 2) / 2.0))
        noise.append(noise_rms_estimate(r - res.y))
        m = res.metrics
        rows.append(ILCIteration(
            trial=j, seed=sj, rms_error=m.rms_error, vaf_percent=m.vaf_percent,
            rms_error_true=m.rms_error_true, max_error_true=m.max_error_true,
            overshoot_percent=m.overshoot_percent, inband_error=float(np.sqrt(np.mean(eq**2))),
            noise_rms=noise[-1], learned_rms=float(np.sqrt(np.mean(ell**2)))))
        if best is None or rows[-1].inband_error < best[0]:
            best = (rows[-1].inband_error, res, ell)
        if gain_schedule == "constant" and rows[-1].inband_error <= stop_factor * floor:
            stop_reason = "noise floor"
            break
        if j < iterations:
            gj = 1.0 if gain_schedule == "constant" else min(1.0, harmonic_start / j)
            if law == "gradient":
                ell = ell + (gj * step) * keep * ilc_adjoint(inverse.loop_num,
                                                             inverse.loop_den, eq)
            else:
                ell = q.apply(ell) + (gj * gain) * inverse.apply(eq)
    if progress is not None:
        progress(total, total)
    sigma = float(np.median(noise))
    white = ilc_noise_floor(design, noise_rms=sigma, cutoff_frequency=cutoff_frequency,
                            filter_order=filter_order)
    assert best is not None
    best_trial = next(i for i, row in enumerate(rows, 1) if row.inband_error == best[0])
    return ILCResult(controller=controller, iterations=tuple(rows), learned=best[2],
                     final=_with_ringing(best[1], design, ts), best_trial=best_trial,
                     noise_rms=sigma, inband_noise_floor=floor, white_noise_floor=white,
                     repeat_seed=repeat_seed, stop_reason=stop_reason, gain=float(gain),
                     cutoff_frequency=float(cutoff_frequency), stop_factor=float(stop_factor),
                     filter_order=filter_order, sample_time=float(ts), feedback=feedback,
                     mask_saturation=bool(mask_saturation), design=design,
                     gain_schedule=gain_schedule, law=law, hold=float(hold),
                     harmonic_start=harmonic_start)


@frozen
class LearnedFeedforward:
    """A learned feedforward as stored in a file (:func:`write_learned`, :func:`read_learned`).

    Attributes
    ----------
    learned : ndarray
        m, one value per sample, added to the loop reference (``track(..., learned=...)``).
    sample_time : float
        s.
    controller : str
        Architecture it was learned with.
    reference : str
        Name of the reference (``"sine"``, ``"staircase"``, a file's stem).
    reference_values : ndarray
        The reference it was learned for, m.
    design : dict
        :meth:`TrackingDesign.info` of the design it came from.
    ilc : dict
        :meth:`ILCResult.info` and the per-trial figures.
    """

    learned: np.ndarray
    sample_time: float
    controller: str
    reference: str
    reference_values: np.ndarray
    design: dict
    ilc: dict


def write_learned(path: str | Path, result: ILCResult, *, design: TrackingDesign,
                  reference_name: str) -> Path:
    """Write ``result.learned`` atomically as JSON.

    Format ``piezostage-learned-feedforward``, version 1 (see ``docs/control.md``):
    ``sample_time`` (s), ``length``, ``unit`` ("m"), ``controller``, ``reference`` (name),
    ``reference_values`` (m), ``design``, ``ilc`` and ``learned`` (m, one value per sample).

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file to write.
    result : ILCResult
        The learning (from :func:`learn_ilc`).
    design : TrackingDesign
        The design it was learned with (stored as :meth:`TrackingDesign.info`).
    reference_name : str
        Name of the reference (``"sine"``, a file's stem).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    p = Path(path)
    doc = {"format": LEARNED_FORMAT, "version": _LEARNED_VERSION, "unit": "m",
           "sample_time": result.sample_time, "length": int(result.learned.size),
           "controller": result.controller, "reference": reference_name,
           "design": design.info(),
           "ilc": {**result.info(), "iterations": [it.as_dict() for it in result.iterations]},
           "reference_values": result.final.r.tolist(), "learned": result.learned.tolist()}
    atomic_write_text(p, json.dumps(jsonable(doc), indent=1) + "\n")
    return p


# every field a learned-feedforward file may hold (write_learned writes them all)
_LEARNED_KEYS = ("format", "version", "unit", "sample_time", "length", "controller", "reference",
                 "design", "ilc", "reference_values", "learned")


def read_learned(path: str | Path, *, length: int | None = None,
                 sample_time: float | None = None) -> LearnedFeedforward:
    """Read a learned-feedforward file; check it against the run it is for.

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file (from :func:`write_learned`).
    length : int, optional
        Samples of the reference it will be added to (must match).
    sample_time : float, optional
        The loop's sample time, s (must match to 1e-9 relative).

    Returns
    -------
    LearnedFeedforward
        The learned signal (m) and what it was learned with.

    Raises
    ------
    DataFileError
        Missing file, not JSON, another format, missing or non-finite values, or a length or
        sample time that does not match.
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(f"learned feedforward file {str(p)!r} does not exist")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataFileError(f"learned feedforward file {str(p)!r}: not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != LEARNED_FORMAT:
        raise DataFileError(f"learned feedforward file {str(p)!r}: format "
                            f"{doc.get('format') if isinstance(doc, dict) else None!r}; valid "
                            f"range is {LEARNED_FORMAT!r} (written by track --learned-out)")
    if doc.get("version") != _LEARNED_VERSION:
        raise DataFileError(f"learned feedforward file {str(p)!r}: version "
                            f"{doc.get('version')!r}; valid range is {_LEARNED_VERSION}")
    unknown = [k for k in doc if k not in _LEARNED_KEYS]
    if unknown:
        import difflib

        close = difflib.get_close_matches(str(unknown[0]), _LEARNED_KEYS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise DataFileError(f"learned feedforward file {str(p)!r}: unknown field "
                            f"{unknown[0]!r}{hint}; valid fields are {', '.join(_LEARNED_KEYS)}")
    for key, kind, what in (("sample_time", (int, float), "a number of s"),
                            ("length", (int,), "an integer"),
                            ("controller", (str,), "a text"), ("reference", (str,), "a text"),
                            ("design", (dict,), "an object"), ("ilc", (dict,), "an object")):
        if key in doc and (isinstance(doc[key], bool) or not isinstance(doc[key], kind)):
            raise DataFileError(f"learned feedforward file {str(p)!r}: field {key!r} = "
                                f"{doc[key]!r}; valid range is {what}")
    try:
        ell = np.asarray(doc["learned"], dtype=float)
        ts = float(doc["sample_time"])
        ref = np.asarray(doc.get("reference_values", []), dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFileError(f"learned feedforward file {str(p)!r}: missing or bad field "
                            f"({exc}); needs 'learned' (m) and 'sample_time' (s)") from None
    if ell.ndim != 1 or ell.size < 2 or not np.all(np.isfinite(ell)):
        raise DataFileError(f"learned feedforward file {str(p)!r}: 'learned' must be >= 2 "
                            "finite numbers (m)")
    if not (np.isfinite(ts) and ts > 0):
        raise DataFileError(f"learned feedforward file {str(p)!r}: field 'sample_time' = "
                            f"{ts!r}; valid range is > 0 s")
    if "length" in doc and doc["length"] != ell.size:
        raise DataFileError(f"learned feedforward file {str(p)!r}: field 'length' = "
                            f"{doc['length']!r}; valid range is {ell.size} (the samples of "
                            "'learned')")
    if doc.get("unit", "m") != "m":
        raise DataFileError(f"learned feedforward file {str(p)!r}: unit {doc.get('unit')!r}; "
                            "valid range is 'm'")
    if length is not None and ell.size != length:
        raise DataFileError(f"learned feedforward file {str(p)!r}: {ell.size} samples "
                            f"({ell.size * ts:g} s); valid range is the reference's {length} "
                            "samples (learn it on the same reference and --duration)")
    if sample_time is not None and abs(ts - sample_time) > 1e-9 * sample_time:
        raise DataFileError(f"learned feedforward file {str(p)!r}: sample time {ts:g} s; valid "
                            f"range is the loop's {sample_time:g} s")
    return LearnedFeedforward(learned=ell, sample_time=ts,
                              controller=str(doc.get("controller", "")),
                              reference=str(doc.get("reference", "")), reference_values=ref,
                              design=dict(doc.get("design", {})), ilc=dict(doc.get("ilc", {})))

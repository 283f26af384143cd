"""Tracking experiments of thesis 3.7 on the virtual stage: design, run and score the four
controllers (Fig. 3.22-3.25) on the staircase (Fig. 3.21) and the 1 Hz sine (Fig. 3.29).

- :func:`design_tracking` builds everything a run needs once: the PI (default: the thesis's
  specification 0.04 s / 0.08 s / 20 % met as closely as a PI can, :func:`spec_pi`), its
  discretisation, the two ZPETC filters (for the PI loop and for the PI + feedforward loop) and
  the Bouc-Wen parameters of the feedforward.
- :func:`track` runs one architecture and returns a :class:`TrackingResult` with the
  metrics of Tables 3.3/3.4 (:func:`tracking_metrics`).
- :func:`thesis_reference` gives the thesis's references in m; :func:`read_reference` reads a
  user's ``t, r`` file.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from pathlib import Path

import control as ct
import numpy as np

from .._errors import DataFileError, ParameterError
from .._validate import check_choice, check_positive, check_range
from ..hysteresis import (
    BoucWenParameters,
    PrandtlIshlinskiiInverse,
    bouc_wen_response,
    exercised_state,
)
from ..identification import BoucWenModel, PrandtlIshlinskiiModel
from ..metrics import max_abs_error, rms_error, steady_state_error, vaf
from ..runtime import controller_params
from ..signals import Signal, sine, staircase
from ..stage import VirtualStage
from ._discrete import Notch, closed_loop, discretize_pi
from ._identified import design_models
from ._loop import LoopSettings, run_closed_loop
from ._pi import PIDesign, check_plant, spec_pi
from ._shaper import SHAPERS, InputShaper, input_shaper, lightly_damped_pair
from ._zpetc import ZPETC, zpetc

__all__ = [
    "CONTROLLERS",
    "DESIGN_SOURCES",
    "FEEDFORWARD_STRUCTURES",
    "SHAPER_CHOICES",
    "TRUTH_HYSTERESIS_SOURCE",
    "TRUTH_PLANT_SOURCE",
    "TrackingDesign",
    "TrackingMetrics",
    "TrackingResult",
    "design_tracking",
    "identified_hysteresis",
    "read_reference",
    "stroke_limits",
    "thesis_reference",
    "track",
    "tracking_metrics",
]

CONTROLLERS = ("pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc")
DESIGN_SOURCES = ("identified", "truth")
TRUTH_PLANT_SOURCE = ("the twin's true parameters (design_from='truth'): virtual stage nominal "
                      "model, Eq. 3.1 shape, 153 um/150 V")
TRUTH_HYSTERESIS_SOURCE = ("the twin's true parameters (design_from='truth'): the virtual "
                           "stage's own Bouc-Wen operator and play")
FEEDFORWARD_STRUCTURES = ("series", "parallel")
SHAPER_CHOICES = ("auto", *SHAPERS)
_AUTO_SHAPER_DAMPING = 0.3  # "auto" shapes for a pole pair less damped than this
# ringing is measured from this long after a jump (a ZVD shaper's span at 132 Hz is 7.6 ms)
# until the next jump, at most _RINGING_WINDOW, in the band around the resonance
_RINGING_DELAY = 0.010
_RINGING_WINDOW = 0.2
_RINGING_BAND = (0.7, 1.4)
_SETTLING_BAND = 0.02  # fraction of the jump (or of the reference range for smooth references)
_JUMP = 0.01  # a sample-to-sample change above this fraction of the range is a jump


def thesis_reference(name: str, *, duration: float | None = None,
                     sample_time: float = 1e-4) -> Signal:
    """The thesis's tracking references, in m.

    ``"staircase"``: 0 to 120 um in 30 um steps and back, 1 s per level (Fig. 3.21; 9 s; a
    ``duration`` other than 9 s scales the dwell). ``"sine"``: 1 Hz, 0 to 150 um (Fig. 3.29;
    default 5 s).
    """
    check_choice("reference", name, ("staircase", "sine"))
    if name == "staircase":
        dwell = 1.0 if duration is None else check_positive("duration", duration, unit="s") / 9.0
        sig = staircase(amplitude=120e-6, offset=0.0, steps=4, dwell=dwell,
                        sample_time=sample_time)
    else:
        sig = sine(frequency=1.0, amplitude=75e-6, offset=75e-6,
                   duration=5.0 if duration is None else duration, sample_time=sample_time)
    return Signal(sig.t, sig.values, sig.name, unit="m", info=sig.info)


def read_reference(path: str | Path, *, sample_time: float = 1e-4) -> Signal:
    """Read a reference ``r`` [m] from a CSV file with columns ``t,r`` (a header row, ``#``
    comments) or from a piezostage record with an ``r`` column (.csv or .mat).

    The time column must be uniformly sampled at ``sample_time`` (the loop's rate).
    """
    from ..data import read_record

    p = Path(path)
    if not p.is_file():
        raise DataFileError(f"reference file {str(p)!r} does not exist")
    t = r = None
    header = None
    if p.suffix.lower() == ".csv":
        with open(p, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if s and not s.startswith("#"):
                    header = [h.strip().lower() for h in s.split(",")]
                    break
    if header is not None and "u" not in header:
        if header != ["t", "r"]:
            raise DataFileError(f"reference file {str(p)!r}: header {','.join(header)!r}; "
                                "valid range is 't,r' (s, m) or a record with an r column")
        try:
            data = np.loadtxt(p, delimiter=",", comments="#", skiprows=1, ndmin=2)
        except ValueError as exc:
            raise DataFileError(f"reference file {str(p)!r}: cannot parse numbers ({exc})") from None
        if data.shape[1] != 2 or data.shape[0] < 2:
            raise DataFileError(f"reference file {str(p)!r}: need >= 2 rows of t,r")
        t, r = data[:, 0], data[:, 1]
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r))):
            raise DataFileError(f"reference file {str(p)!r}: NaN or inf; valid range is finite")
    else:
        rec = read_record(p)
        if rec.r is None:
            raise DataFileError(f"reference file {str(p)!r}: no column 'r' (the reference, m)")
        t, r = rec.t, rec.r
    dt = np.diff(t)
    if np.any(np.abs(dt - sample_time) > 1e-3 * sample_time):
        i = int(np.argmax(np.abs(dt - sample_time)))
        raise DataFileError(f"reference file {str(p)!r}: time step {dt[i]:.6g} s at sample "
                            f"{i + 1}; valid range is the loop's sample time {sample_time:g} s "
                            "throughout")
    return Signal(t - t[0], np.ascontiguousarray(r, dtype=float), p.stem, unit="m",
                  info={"file": str(p)})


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
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _jumps(r: np.ndarray) -> np.ndarray:
    span = float(r.max() - r.min())
    if span == 0:
        return np.array([], dtype=np.int64)
    return np.flatnonzero(np.abs(np.diff(r)) > _JUMP * span) + 1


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

    ``lead_steps``: samples before each jump that are left out of the previous level's
    settling and overshoot, because a previewed (advanced) reference moves the stage there on
    purpose (the input shaper's advance, :class:`InputShaper`). ``resonance_frequency`` (Hz):
    the mode whose ringing is measured (``ringing_percent``; None: not measured).
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(r, dtype=float)
    ym = np.asarray(y_meas, dtype=float)
    yt = np.asarray(y_true, dtype=float)
    ts = float(t[1] - t[0])
    jumps = _jumps(r)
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
        band = _SETTLING_BAND * float(r.max() - r.min())
        out = np.flatnonzero(np.abs(yt - r) > band)
        if out.size == 0:
            settle = 0.0
        elif out[-1] == r.size - 1:
            settle = float("nan")
            unsettled = 1
        else:
            settle = float((out[-1] + 1) * ts)
        overshoot = float("nan")
    return TrackingMetrics(
        vaf_percent=vaf(r, ym), rms_error=rms_error(r, ym), max_error=max_abs_error(r, ym),
        steady_state_error=steady_state_error(r, ym), settling_time=settle,
        overshoot_percent=overshoot, unsettled_steps=unsettled,
        rms_error_true=rms_error(r, yt), max_error_true=max_abs_error(r, yt),
        ringing_percent=_ringing_percent(yt, r, jumps, ts, resonance_frequency))


@dataclass(frozen=True)
class TrackingDesign:
    """Everything the four architectures need, computed once.

    Attributes
    ----------
    plant : control.TransferFunction
        Design model u [V] -> x [m].
    plant_source : str
    pi : PIDesign
    settings : LoopSettings
    zpetc_pi : ZPETC
        For the PI loop ``C P / (1 + C P)``.
    zpetc_ff : ZPETC
        For the PI loop with the quasi-static feedforward path, ``P (1/K0 + C) / (1 + C P)``.
    feedforward_gain : float
        K0, the design plant's DC gain, m/V.
    hysteresis : BoucWenParameters
        Of the feedforward inverse.
    hysteresis_source : str
    feedforward_scale : float
        The reference is multiplied by this before the inverse, so that the feedforward's
        static gain over the full range equals the design plant's ``K0``:
        ``x_h(u_max) - x_h(u_min)`` on the rising branch from rest over ``K0 (u_max - u_min)``.
        For the twin it is ``1 / creep(1 s)``: ``d`` excludes the creep the stroke includes.
    hysteresis_rest_state : float
        Bouc-Wen state h of the exercised stage at rest (``u_min``), m; positions are measured
        from there (:func:`~piezostage.hysteresis.exercised_state`).
    hysteresis_play : float
        Half-width of the play ahead of the Bouc-Wen state in the feedforward inverse, V
        (:func:`~piezostage.hysteresis.play`; 0 for the thesis's plain operator).
    shaper : InputShaper or None
        Shapes the reference of the architectures with feedforward or ZPETC, before both
        (None: off); PI alone always gets the raw reference.
    feedforward_structure : {"series", "parallel"}
        Where the Bouc-Wen inverse sits: ``"series"``, between the PI and the amplifier, its
        model state following the commanded voltage (the PI then
        works on a linearised actuator); ``"parallel"``, its voltage for the reference alone
        added to the PI output.
    resonance_frequency : float or None
        The design plant's least damped resonance, Hz (None: no complex pole pair); where
        the tracking metrics measure ringing.
    design_from : str
        Where the models came from, in short: ``"identified"`` (on the virtual stage),
        ``"truth"`` (the twin's own parameters), ``"user models"`` (both given), or a mix
        (``"plant: user model, hysteresis: identified"``).
    plant_delay : float
        Pure delay of the design plant, s (in the PI design, closed loops and ZPETC).
    hysteresis_kind : {"bouc-wen", "prandtl-ishlinskii"}
        The feedforward's model. For ``"prandtl-ishlinskii"`` ``hysteresis`` is None and the
        feedforward is ``hysteresis_inverse`` (the model's exact analytic inverse, from its
        state at rest at ``voltage_min``), parallel structure only.
    hysteresis_inverse : PrandtlIshlinskiiInverse or None
    hysteresis_rest_output : float
        The Prandtl-Ishlinskii model's output at rest (m): positions are measured from it.
    hysteresis_output_range : (float, float) or None
        Its outputs at ``voltage_min`` and ``voltage_max`` (m): the inverse's target is held
        inside, so that the inverse never asks for a voltage the amplifier clips.
    """

    plant: ct.TransferFunction
    plant_source: str
    pi: PIDesign
    settings: LoopSettings
    zpetc_pi: ZPETC
    zpetc_ff: ZPETC
    feedforward_gain: float
    hysteresis: BoucWenParameters | None
    hysteresis_source: str
    feedforward_scale: float
    hysteresis_rest_state: float = 0.0
    hysteresis_play: float = 0.0
    shaper: InputShaper | None = None
    feedforward_structure: str = "series"
    resonance_frequency: float | None = None
    design_from: str = "user models"
    plant_delay: float = 0.0
    hysteresis_kind: str = "bouc-wen"
    hysteresis_inverse: PrandtlIshlinskiiInverse | None = None
    hysteresis_rest_output: float = 0.0
    hysteresis_output_range: tuple[float, float] | None = None

    def info(self) -> dict:
        """JSON-able summary (SI)."""
        return {
            "design_from": self.design_from,
            "plant_delay": self.plant_delay,
            "kp": self.pi.kp, "ki": self.pi.ki, "pi_method": self.pi.method,
            "discretisation": self.settings.pi.method, "anti_windup": self.settings.anti_windup,
            "notch_frequencies": [n.frequency for n in self.settings.notches],
            "plant_source": self.plant_source,
            "hysteresis_source": self.hysteresis_source,
            "hysteresis_kind": self.hysteresis_kind,
            "hysteresis_play": self.hysteresis_play,
            "feedforward_structure": self.feedforward_structure,
            "resonance_frequency": self.resonance_frequency,
            "feedforward_scale": self.feedforward_scale,
            "zpetc_preview_steps": {"pi+zpetc": self.zpetc_pi.preview_steps,
                                    "pi+ff+zpetc": self.zpetc_ff.preview_steps},
            "shaper": None if self.shaper is None else self.shaper.info(),
        }


def design_tracking(
    stage: VirtualStage | None = None,
    *,
    plant: ct.TransferFunction | None = None,
    plant_source: str | None = None,
    pi: PIDesign | None = None,
    method: str = "tustin",
    anti_windup: str = "back-calculation",
    notches: tuple[Notch, ...] = (),
    zero_radius: float = 1.0,
    minus_one_margin: float = 0.0,
    hysteresis: BoucWenParameters | None = None,
    hysteresis_source: str | None = None,
    hysteresis_play: float | None = None,
    feedforward_structure: str = "series",
    shaper: str = "auto",
    design_from: str = "identified",
    design_seed: int = 0,
    cache: bool | str | Path | None = None,
    hysteresis_rest_state: float | None = None,
    plant_delay: float | None = None,
) -> TrackingDesign:
    """Design the controllers for tracking on ``stage``.

    Parameters
    ----------
    stage : VirtualStage, optional
        Default ``VirtualStage()``; gives Ts and the amplifier range, and is what the
        identification experiments run on.
    plant : control.TransferFunction, optional
        Design model u [V] -> x [m]. Default (``design_from="identified"``): the 3rd-order fit of
        the chirp experiment on ``stage`` (:func:`design_models`); with ``design_from="truth"``
        the twin's own ``stage.nominal_model`` (Eq. 3.1's shape, 153 um / 150 V).
    pi : PIDesign, optional
        Default :func:`spec_pi` of the plant with the thesis's 0.04 s, 0.08 s, 20 %.
    method : {"tustin", "zoh"}
        PI discretisation.
    anti_windup : {"back-calculation", "clamping", "none"}
    notches : tuple of Notch
    zero_radius, minus_one_margin : float
        ZPETC's rule for unacceptable zeros (:func:`zpetc`).
    hysteresis : BoucWenParameters, BoucWenModel or PrandtlIshlinskiiModel, optional
        Feedforward model (a :class:`~piezostage.identification.BoucWenModel` with its rest
        state, ``rest_state`` / ``state_at``; a
        :class:`~piezostage.identification.PrandtlIshlinskiiModel`, whose exact analytic
        inverse then replaces the Bouc-Wen inverse, with ``feedforward_structure="parallel"``
        only). Default (``design_from="identified"``): the Bouc-Wen model the GA
        identifies on the triangle test on ``stage`` (:func:`design_models`), with its rest
        state; with ``design_from="truth"`` the twin's own parameters ``stage.hysteresis``.
    hysteresis_source : str, optional
        Where ``hysteresis`` came from (reported).
    hysteresis_play : float, optional
        Play half-width of the feedforward model, V; default the twin's ``bw_play`` with the
        twin's own parameters, 0 (the plain operator of Eq. 3.3) otherwise.
    feedforward_structure : {"series", "parallel"}
        Where the Bouc-Wen inverse sits (see :class:`TrackingDesign`).
    shaper : {"auto", "none", "zv", "zvd"}
        Input shaper on the reference (:func:`input_shaper`) for the design plant's least
        damped pole pair (:func:`lightly_damped_pair`), with preview, on the reference of
        PI+FF, PI+ZPETC and PI+FF+ZPETC (not PI alone); ``"auto"``: ZVD if that pair's
        damping is below 0.3, else none. A sharp corner asks an inverse (ZPETC, the
        feedforward) for an unbounded voltage; see ``docs/control.md``.
    design_from : {"identified", "truth"}
        Where the models that are not given come from: ``"identified"`` (default), identified
        on ``stage`` as a user would on hardware; ``"truth"``, the twin's own parameters (an
        oracle no user has: only to study the twin itself). Reported in
        :meth:`TrackingDesign.info`.
    design_seed : int
        Seed of the identification experiments (noise and GA).
    cache : bool or path, optional
        Cache of the identified models (:func:`design_models`): None/True the default
        directory, False none, a path that directory.
    hysteresis_rest_state : float, optional
        Bouc-Wen state h of the feedforward model with the stage at rest at ``voltage_min``, m.
        Default: the identified model's own, or (given ``hysteresis``, or the truth) the state
        of the exercised stage (:func:`~piezostage.hysteresis.exercised_state`).
    plant_delay : float, optional
        Pure delay of the plant beyond the ZOH, s, used by the discrete plant of the PI
        design, the closed loops and the ZPETC filters (whose preview grows by the whole
        samples of delay). Default: the plant's ``delay`` attribute (an identified model
        file's, :func:`~piezostage.identification.load_model`), else 0.
    """
    check_choice("shaper", shaper, SHAPER_CHOICES)
    check_choice("design_from", design_from, DESIGN_SOURCES)
    plant_given, hysteresis_given = plant is not None, hysteresis is not None
    check_choice("feedforward_structure", feedforward_structure, FEEDFORWARD_STRUCTURES)
    stage = stage if stage is not None else VirtualStage()
    p = stage.params
    identified = None
    if design_from == "identified" and (plant is None or hysteresis is None):
        identified = design_models(stage, seed=design_seed, plant=plant is None,
                                   hysteresis=hysteresis is None, cache=cache)
    if plant is None and identified is not None:
        plant, plant_source = identified.plant, identified.plant_source
    elif plant is None:
        plant = stage.nominal_model
        plant_source = plant_source or TRUTH_PLANT_SOURCE
    if plant_delay is None:
        plant_delay = float(getattr(plant, "delay", 0.0) or 0.0)
    delay = check_positive("plant_delay", plant_delay, unit="s", allow_zero=True)
    plant = check_plant(plant)
    if pi is None:
        pi = spec_pi(plant, sample_time=p.sample_time, method=method, delay=delay)
    dpi = discretize_pi(pi.kp, pi.ki, sample_time=p.sample_time, method=method)
    settings = LoopSettings(pi=dpi, anti_windup=anti_windup, notches=tuple(notches),
                            u_min=p.voltage_min, u_max=p.voltage_max)
    k0 = float(np.real(ct.dcgain(plant)))
    num, den = closed_loop(plant, dpi, notches=settings.notches, delay=delay)
    z_pi = zpetc(num, den, sample_time=p.sample_time, zero_radius=zero_radius,
                 minus_one_margin=minus_one_margin)
    num, den = closed_loop(plant, dpi, notches=settings.notches, feedforward_gain=k0,
                           delay=delay)
    z_ff = zpetc(num, den, sample_time=p.sample_time, zero_radius=zero_radius,
                 minus_one_margin=minus_one_margin)
    if hysteresis is None and identified is not None:
        hysteresis, hysteresis_source = identified.hysteresis, identified.hysteresis_source
    if isinstance(hysteresis, PrandtlIshlinskiiModel):
        if feedforward_structure != "parallel":
            raise ParameterError("feedforward_structure", feedforward_structure,
                                 "'parallel' with a Prandtl-Ishlinskii model (its analytic "
                                 "inverse runs on the reference; the in-loop series inverse "
                                 "is Bouc-Wen's)")
        return _design_with_pi_model(
            hysteresis, hysteresis_source or hysteresis.source or "user model", plant=plant,
            plant_source=plant_source, pi=pi, settings=settings, k0=k0, z_pi=z_pi, z_ff=z_ff,
            shaper=shaper, stage=stage,
            design_from=_design_label(design_from, plant_given, hysteresis_given),
            delay=delay)
    if isinstance(hysteresis, BoucWenModel):  # a model (file) carries its rest state
        if hysteresis_rest_state is None:
            hysteresis_rest_state = _model_rest_state(hysteresis, p.voltage_min)
        hysteresis_source = hysteresis_source or hysteresis.source or "user model"
        hysteresis = hysteresis.hysteresis
    elif hysteresis is None:
        hysteresis = stage.hysteresis
        hysteresis_source = TRUTH_HYSTERESIS_SOURCE
        if hysteresis_play is None:
            hysteresis_play = p.bw_play
    play = 0.0 if hysteresis_play is None else check_range(
        "hysteresis_play", hysteresis_play, 0.0, 0.1 * (p.voltage_max - p.voltage_min), unit="V")
    if hysteresis_rest_state is None:
        # the stage is at rest after being exercised (its sensor zeroed there): so is the model
        h0 = exercised_state(hysteresis, u_min=p.voltage_min, u_max=p.voltage_max, play=play)
    else:
        h0 = float(hysteresis_rest_state)
        if not np.isfinite(h0):
            raise ParameterError("hysteresis_rest_state", hysteresis_rest_state,
                                 "a finite state h", unit="m")
    ramp = np.linspace(p.voltage_min, p.voltage_max, 2001)
    xh, _ = bouc_wen_response(ramp, hysteresis, h0=h0, u0=p.voltage_min, play=play)
    ff_scale = float((xh[-1] - xh[0]) / (k0 * (p.voltage_max - p.voltage_min)))
    shp, pair = _shaper(plant, shaper, p.sample_time)
    return TrackingDesign(plant=plant, plant_source=plant_source or "user model", pi=pi,
                          settings=settings, zpetc_pi=z_pi, zpetc_ff=z_ff,
                          feedforward_gain=k0, hysteresis=hysteresis,
                          hysteresis_source=hysteresis_source or "user parameters",
                          feedforward_scale=ff_scale, hysteresis_rest_state=h0,
                          hysteresis_play=play, shaper=shp,
                          feedforward_structure=feedforward_structure,
                          resonance_frequency=None if pair is None else pair[0] / (2 * np.pi),
                          design_from=_design_label(design_from, plant_given, hysteresis_given),
                          plant_delay=delay)


def _shaper(plant, shaper: str, sample_time: float):
    """(InputShaper or None, (omega_n, zeta) or None) for the design plant."""
    poles = np.asarray(ct.poles(plant), dtype=complex)
    pair = lightly_damped_pair(plant) if np.any(poles.imag > 0) else None
    if shaper == "auto":
        shaper = "zvd" if pair is not None and pair[1] < _AUTO_SHAPER_DAMPING else "none"
    if shaper == "none":
        return None, pair
    if pair is None:
        raise ParameterError("shaper", shaper, "'none' for a plant without a complex pole "
                             "pair (nothing to shape for)")
    return input_shaper(shaper, *pair, sample_time=sample_time), pair


def _pi_model_at_rest(model: PrandtlIshlinskiiModel, u0: float) -> PrandtlIshlinskiiModel:
    """The model with its plays moved monotonically from its rest voltage to ``u0``: a play of
    threshold r driven from output p to input v ends at min(max(p, v - r), v + r)."""
    op = model.operator
    if not np.isfinite(model.rest_voltage) or model.rest_voltage == u0:
        return model
    v = u0 - op.u_offset
    moved = np.minimum(np.maximum(op.initial, v - op.thresholds), v + op.thresholds)
    return model.replace(operator=dataclasses.replace(op, initial=moved),
                         rest_voltage=float(u0))


def _design_with_pi_model(model, source, *, plant, plant_source, pi, settings, k0, z_pi, z_ff,
                          shaper, stage, design_from, delay) -> TrackingDesign:
    p = stage.params
    model = _pi_model_at_rest(model, p.voltage_min)
    ramp = np.linspace(p.voltage_min, p.voltage_max, 2001)
    y = model.simulate(np.concatenate([ramp, ramp[::-1]]))
    ff_scale = float((y[ramp.size - 1] - y[0]) / (k0 * (p.voltage_max - p.voltage_min)))
    # the outputs at the amplifier's limits, reached from anywhere in range (every play that
    # can move sits at v -/+ r there): the range the inverse's target is held to, so that
    # the inverse's state stays the state of a voltage the amplifier can give
    out_range = (float(y[-1]), float(y[ramp.size - 1]))
    shp, pair = _shaper(plant, shaper, p.sample_time)
    return TrackingDesign(plant=plant, plant_source=plant_source or "user model", pi=pi,
                          settings=settings, zpetc_pi=z_pi, zpetc_ff=z_ff,
                          feedforward_gain=k0, hysteresis=None, hysteresis_source=source,
                          feedforward_scale=ff_scale, shaper=shp,
                          feedforward_structure="parallel",
                          resonance_frequency=None if pair is None else pair[0] / (2 * np.pi),
                          design_from=design_from, plant_delay=delay,
                          hysteresis_kind="prandtl-ishlinskii",
                          hysteresis_inverse=model.inverse(),
                          hysteresis_rest_output=float(y[0]),
                          hysteresis_output_range=out_range)


def _model_rest_state(model, u0: float) -> float:
    """State h of an identified Bouc-Wen model with the actuator at rest at ``u0``, m."""
    state_at = getattr(model, "state_at", None)
    return float(state_at(u0)) if callable(state_at) else float(model.rest_state)


def _design_label(design_from: str, plant_given: bool, hysteresis_given: bool) -> str:
    if plant_given and hysteresis_given:
        return "user models"
    if not plant_given and not hysteresis_given:
        return design_from
    return (f"plant: {'user model' if plant_given else design_from}, "
            f"hysteresis: {'user model' if hysteresis_given else design_from}")


def identified_hysteresis(stage: VirtualStage, *, seed: int = 0,
                          cache: bool | str | Path | None = None,
                          ) -> tuple[BoucWenParameters, str]:
    """Bouc-Wen parameters identified on the stage itself, as a user would on hardware.

    The triangle test of Fig. 3.10 (0-150 V, 2 cycles in 4 s) open loop on ``stage`` and
    :func:`piezostage.identification.identify_bouc_wen` (GA seeded with ``seed``, Table 3.1's
    structure): :func:`design_models` (cached on disk).

    Returns
    -------
    (BoucWenParameters, str)
        The operator's parameters and a description for ``hysteresis_source``.
    """
    m = design_models(stage, seed=seed, plant=False, cache=cache)
    return m.hysteresis.hysteresis, m.hysteresis_source


@dataclass(frozen=True)
class TrackingResult:
    """A closed-loop run.

    Attributes
    ----------
    t : ndarray
        s.
    r : ndarray
        Reference, m.
    r_loop : ndarray
        Reference the loop received (after the shaper and ZPETC, when on, and the learned
        feedforward), m: the C runtime's internal loop reference.
    u_ff : ndarray
        Feedforward voltage, V: parallel, the inverse's voltage added to the PI output;
        series, the voltage the inverse gives for the feedforward target alone (the PI
        output set to 0) from its model state at that sample; 0 without feedforward.
    u : ndarray
        Stack voltage, V.
    y : ndarray
        Measured position, m.
    y_true : ndarray
        True position, m.
    controller : str
    metrics : TrackingMetrics
    seed : int
    u_command : ndarray or None
        The controller's command before DAC and amplifier, V.
    """

    t: np.ndarray
    r: np.ndarray
    r_loop: np.ndarray
    u_ff: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_true: np.ndarray
    controller: str
    metrics: TrackingMetrics
    seed: int
    u_command: np.ndarray | None = None


def stroke_limits(stage: VirtualStage) -> tuple[float, float]:
    """Positions the stage reaches quasi-statically: (K0 u_min, stroke at u_max), m."""
    p = stage.params
    k0 = p.stroke_at_max_voltage / p.voltage_max
    return k0 * p.voltage_min, p.stroke_at_max_voltage


def track(
    reference: Signal | np.ndarray,
    controller: str = "pi+ff+zpetc",
    *,
    design: TrackingDesign | None = None,
    stage: VirtualStage | None = None,
    seed: int = 0,
    check_stroke: bool = True,
    progress=None,
    learned: np.ndarray | None = None,
) -> TrackingResult:
    """Run one architecture on the virtual stage at its sample rate.

    Parameters
    ----------
    reference : Signal or array_like
        Position reference, m, sampled at the stage's Ts.
    controller : {"pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"}
    design : TrackingDesign, optional
        Default :func:`design_tracking` of ``stage``.
    stage : VirtualStage, optional
    seed : int
        Noise seed.
    check_stroke : bool
        Refuse a reference outside the stage's stroke (:func:`stroke_limits`). Turn off only
        to study saturation on purpose.
    progress : callable, optional
        ``progress(done, total)`` after each block of samples.
    learned : array_like, optional
        Learned feedforward (e.g. from ILC), m, of the reference's length: added to the loop
        reference after the input shaper and the ZPETC (so with feedforward it also enters the
        inverse's target); ``TrackingResult.r_loop`` includes it.

    The controller is the C runtime (:mod:`piezostage.runtime`), called once per sample by
    the compiled loop against the virtual stage (:func:`run_closed_loop`).
    """
    check_choice("controller", controller, CONTROLLERS)
    stage = stage if stage is not None else VirtualStage()
    p = stage.params
    r = np.ascontiguousarray(reference.values if isinstance(reference, Signal) else reference,
                             dtype=float)
    if r.ndim != 1 or r.size < 2 or not np.all(np.isfinite(r)):
        raise ParameterError("reference", f"array of shape {r.shape}",
                             "a finite 1-D array of >= 2 positions in m")
    if isinstance(reference, Signal) and abs(reference.sample_time - p.sample_time) > 1e-12:
        raise ParameterError("reference sample time", reference.sample_time,
                             f"{p.sample_time:g} s (the loop's)", unit="s")
    if check_stroke:
        lo, hi = stroke_limits(stage)
        tol = 1e-9
        if r.min() < lo - tol or r.max() > hi + tol:
            bad = float(r.min() if r.min() < lo - tol else r.max())
            raise ParameterError("reference", bad, f"[{lo:g}, {hi:g}] m (the stage's stroke, "
                                 f"{hi * 1e6:.4g} um at {p.voltage_max:g} V)", unit="m")
    design = design if design is not None else design_tracking(stage)
    if learned is not None:
        learned = np.ascontiguousarray(learned, dtype=float)
        if learned.shape != r.shape or not np.all(np.isfinite(learned)):
            raise ParameterError("learned", f"array of shape {learned.shape}",
                                 f"a finite 1-D array of the reference's length {r.size} (m)")
    params = controller_params(design, controller, learned=learned)
    use_ff_or_zpetc = controller != "pi"
    lead = design.shaper.advance_steps if design.shaper is not None and use_ff_or_zpetc else 0
    run = run_closed_loop(stage, r, params, seed=seed, progress=progress)
    u, y_true, y_meas = run.u, run.y_true, run.y_meas
    t = np.arange(r.size) * p.sample_time
    return TrackingResult(t=t, r=r, r_loop=run.r_loop, u_ff=run.u_ff, u=u, y=y_meas,
                          y_true=y_true, controller=controller,
                          metrics=tracking_metrics(
                              t, r, y_meas, y_true, lead_steps=lead,
                              resonance_frequency=design.resonance_frequency),
                          seed=int(seed), u_command=run.u_command)

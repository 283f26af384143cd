"""Tracking experiments of thesis 3.7 on the virtual stage: design, run and score.

The four controllers (Fig. 3.22-3.25) run on the staircase (Fig. 3.21) and the 1 Hz sine
(Fig. 3.29).

- :func:`design_tracking` builds everything a run needs once: the PI (default: the thesis's
  specification 0.04 s / 0.08 s / 20 % met as closely as a PI can, :func:`spec_pi`), its
  discretisation, the two ZPETC filters (for the PI loop and for the PI + feedforward loop) and
  the Bouc-Wen parameters of the feedforward.
- :func:`track` runs one architecture and returns a :class:`TrackingResult` with the
  metrics of Tables 3.3/3.4 (:func:`tracking_metrics`).

The references are :mod:`piezostage.data`'s (:func:`~piezostage.data.thesis_reference`,
:func:`~piezostage.data.read_reference`), the figures :mod:`piezostage.metrics`'
(:func:`~piezostage.metrics.tracking_metrics`), the options a :class:`TrackingOptions`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import control as ct
import numpy as np

from .._errors import ParameterError
from .._frozen import DeferredArray, frozen
from .._validate import check_choice, check_positive, check_range
from ..hysteresis import (
    BoucWenParameters,
    PrandtlIshlinskiiInverse,
    bouc_wen_response,
    exercised_state,
)
from ..identification import BoucWenModel, PlantModel, PrandtlIshlinskiiModel
from ..metrics import TrackingMetrics, TrackingScore, ringing_percent
from ..runtime import controller_params
from ..signals import Signal, UniformGrid
from ..stage import VirtualStage
from ._discrete import (
    closed_loop,
    discretize_pi,
    low_pass,
    low_pass_floor,
    notch,
    resonance_notches,
)
from ._identified import design_models
from ._loop import LoopSettings, _finite_range, run_closed_loop
from ._options import FEEDFORWARD_STRUCTURES, TrackingOptions
from ._pi import PIDesign, check_plant, design_pi
from ._shaper import InputShaper, input_shaper, lightly_damped_pair
from ._zpetc import ZPETC, zpetc

__all__ = [
    "CONTROLLERS",
    "TRUTH_HYSTERESIS_SOURCE",
    "TRUTH_PLANT_SOURCE",
    "TrackingDesign",
    "TrackingResult",
    "design_tracking",
    "stroke_limits",
    "track",
]

CONTROLLERS = ("pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc")
TRUTH_PLANT_SOURCE = ("the twin's true parameters (design_from='truth'): virtual stage nominal "
                      "model, Eq. 3.1 shape, 153 um/150 V")
TRUTH_HYSTERESIS_SOURCE = ("the twin's true parameters (design_from='truth'): the virtual "
                           "stage's own Bouc-Wen operator and play")
_AUTO_SHAPER_DAMPING = 0.3  # "auto" shapes for a pole pair less damped than this


@frozen
class TrackingDesign:
    """Everything the four architectures need, computed once.

    Attributes
    ----------
    plant : control.TransferFunction
        Design model u [V] -> x [m].
    plant_source : str
        Where the plant came from.
    pi : PIDesign
        The PI, ``kp`` in V/m and ``ki`` in V/(m s).
    settings : LoopSettings
        The discrete controller (PI, anti-windup, notches, command limits in V).
    zpetc_pi : ZPETC
        For the PI loop ``C P / (1 + C P)``.
    zpetc_ff : ZPETC
        For the PI loop with the quasi-static feedforward path, ``P (1/K0 + C) / (1 + C P)``.
    feedforward_gain : float
        K0, the design plant's DC gain, m/V.
    hysteresis : BoucWenParameters
        Of the feedforward inverse.
    hysteresis_source : str
        Where the hysteresis model came from.
    feedforward_scale : float
        The reference is multiplied by this before the inverse, so that the feedforward's
        static gain over the full range equals the design plant's ``K0``:
        ``x_h(u_max) - x_h(u_min)`` on the rising branch from rest over ``K0 (u_max - u_min)``.
        For the twin it is ``1 / creep(1 s)``: ``d`` excludes the creep the stroke includes.
        With ``feedforward_gain_from="hysteresis"`` it is 1 (the model's output is the
        position).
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
        The exact inverse of a Prandtl-Ishlinskii feedforward model (None for Bouc-Wen).
    hysteresis_rest_output : float
        The Prandtl-Ishlinskii model's output at rest (m): positions are measured from it.
    hysteresis_output_range : (float, float) or None
        Its outputs at ``voltage_min`` and ``voltage_max`` (m): the inverse's target is held
        inside, so that the inverse never asks for a voltage the amplifier clips.
    feedforward_gain_from : {"plant", "hysteresis"}
        The rule that set ``feedforward_scale`` (:class:`TrackingOptions`).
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
    feedforward_gain_from: str = "plant"

    def info(self) -> dict:
        """Summarise the design for a JSON report.

        Returns
        -------
        dict
            Gains (V/m, V/(m s)), delay (s), notch and resonance frequencies (Hz), sources,
            ZPETC previews (samples) and the shaper, in SI.
        """
        return {
            "design_from": self.design_from,
            "plant_delay": self.plant_delay,
            "kp": self.pi.kp, "ki": self.pi.ki, "pi_method": self.pi.method,
            "p_filter_frequency": None if self.settings.pi.p_filter is None
            else self.settings.pi.p_filter.frequency,
            "p_filter_order": None if self.settings.pi.p_filter is None
            else self.settings.pi.p_filter.order,
            "discretisation": self.settings.pi.method, "anti_windup": self.settings.anti_windup,
            "notch_frequencies": [n.frequency for n in self.settings.notches],
            "plant_source": self.plant_source,
            "hysteresis_source": self.hysteresis_source,
            "hysteresis_kind": self.hysteresis_kind,
            "hysteresis_play": self.hysteresis_play,
            "feedforward_structure": self.feedforward_structure,
            "resonance_frequency": self.resonance_frequency,
            "feedforward_scale": self.feedforward_scale,
            "feedforward_gain_from": self.feedforward_gain_from,
            "zpetc_preview_steps": {"pi+zpetc": self.zpetc_pi.preview_steps,
                                    "pi+ff+zpetc": self.zpetc_ff.preview_steps},
            "shaper": None if self.shaper is None else self.shaper.info(),
        }


def design_tracking(
    stage: VirtualStage | None = None,
    options: TrackingOptions | None = None,
    *,
    plant=None,
    plant_source: str | None = None,
    hysteresis=None,
    hysteresis_source: str | None = None,
    **option_changes,
) -> TrackingDesign:
    """Design the controllers for tracking on ``stage``.

    Parameters
    ----------
    stage : VirtualStage, optional
        Default ``VirtualStage()``; gives Ts and the amplifier range, and is what the
        identification experiments run on.
    options : TrackingOptions, optional
        How to design (PI tuning, discretisation, anti-windup, notches, ZPETC zeros, shaper,
        feedforward structure, where missing models come from); default
        ``TrackingOptions()``.
    plant : control.TransferFunction or PlantModel, optional
        Design model u [V] -> x [m] (a :class:`~piezostage.identification.PlantModel` brings
        its pure delay). Default (``design_from="identified"``): the 3rd-order fit of the chirp
        experiment on ``stage`` (:func:`design_models`); with ``design_from="truth"`` the
        twin's own ``stage.nominal_model`` (Eq. 3.1's shape, 153 um / 150 V).
    plant_source : str, optional
        Where ``plant`` came from (reported).
    hysteresis : BoucWenParameters, BoucWenModel or PrandtlIshlinskiiModel, optional
        Feedforward model (a :class:`~piezostage.identification.BoucWenModel` with its rest
        state, ``rest_state`` / ``state_at``; a
        :class:`~piezostage.identification.PrandtlIshlinskiiModel`, whose exact analytic
        inverse then replaces the Bouc-Wen inverse, parallel structure only). Default
        (``design_from="identified"``): the Bouc-Wen model the GA identifies on the triangle
        test on ``stage`` (:func:`design_models`), with its rest state; with
        ``design_from="truth"`` the twin's own parameters ``stage.hysteresis``.
    hysteresis_source : str, optional
        Where ``hysteresis`` came from (reported).
    **option_changes
        Fields of :class:`TrackingOptions` replacing those of ``options`` (the keyword form;
        ``method`` is accepted for ``discretisation``).

    Returns
    -------
    TrackingDesign
        The PI, its discretisation, the ZPETC filters, the feedforward model and the shaper.

    Notes
    -----
    The PI is ``options.pi`` if given, else :func:`design_pi` by ``options.pi_method`` (spec:
    the thesis's 0.04 s, 0.08 s, 20 %). The shaper (``"auto"``: ZVD if the design plant's
    least damped pole pair is damped below 0.3) and the automatic notches are for the
    plant's resonance, found once (:func:`lightly_damped_pair`, :func:`resonance_notches`).
    A sharp corner asks an inverse (ZPETC, the feedforward) for an unbounded voltage; see
    ``docs/control.md``. The plant's pure delay (``options.plant_delay``, default the model's)
    is in the PI design, the closed loops and the ZPETC filters (whose preview grows by the
    whole samples of delay).
    """
    if "method" in option_changes:
        option_changes["discretisation"] = option_changes.pop("method")
    options = options if options is not None else TrackingOptions()
    if option_changes:
        unknown = sorted(set(option_changes) - set(TrackingOptions.field_names()))
        if unknown:
            raise TypeError(f"design_tracking() got unexpected keyword argument(s): "
                            f"{', '.join(unknown)}")
        options = options.replace(**option_changes)
    o = options
    shaper, design_from, design_seed, cache = o.shaper, o.design_from, o.design_seed, o.cache
    shaper_phase = o.shaper_phase
    feedforward_structure = o.feedforward_structure
    hysteresis_play, hysteresis_rest_state = o.hysteresis_play, o.hysteresis_rest_state
    plant_given, hysteresis_given = plant is not None, hysteresis is not None
    stage = stage if stage is not None else VirtualStage()
    p = stage.params
    identified = None
    if design_from == "identified" and (plant is None or hysteresis is None):
        identified = design_models(stage, seed=design_seed, plant=plant is None,
                                   hysteresis=hysteresis is None, cache=cache,
                                   play=o.design_play)
    if plant is None and identified is not None:
        plant, plant_source = identified.plant, identified.plant_source
    elif plant is None:
        plant = stage.nominal_model
        plant_source = plant_source or TRUTH_PLANT_SOURCE
    plant_delay = o.plant_delay
    if isinstance(plant, PlantModel):
        plant_source = plant_source or plant.source or None
        if plant_delay is None:
            plant_delay = plant.delay
        plant = plant.tf
    if plant_delay is None:
        plant_delay = 0.0
    delay = check_positive("plant_delay", plant_delay, unit="s", allow_zero=True)
    plant = check_plant(plant)
    ts = p.sample_time
    pair = _resonance(plant)
    pi = o.pi if o.pi is not None else design_pi(plant, o.pi_method, sample_time=ts,
                                                 discretisation=o.discretisation, delay=delay)
    method = o.discretisation
    notches = o.notches + tuple(notch(f, damping=o.notch_damping, depth=o.notch_depth,
                                      sample_time=ts) for f in o.notch_frequencies)
    if o.notch_auto:
        notches += resonance_notches(plant, damping=o.notch_damping, sample_time=ts)
    if hysteresis is None and identified is not None:
        hysteresis, hysteresis_source = identified.hysteresis, identified.hysteresis_source
    if feedforward_structure == "auto":
        feedforward_structure = ("parallel" if isinstance(hysteresis, PrandtlIshlinskiiModel)
                                 else "series")
    check_choice("feedforward_structure", feedforward_structure, FEEDFORWARD_STRUCTURES)
    zero_radius, minus_one_margin, anti_windup = o.zero_radius, o.minus_one_margin, o.anti_windup
    p_filter = None
    if o.p_filter_frequency is not None:
        check_range("p_filter_frequency", o.p_filter_frequency, low_pass_floor(p.sample_time),
                    0.5 / p.sample_time, unit="Hz", high_open=True)
        p_filter = low_pass(o.p_filter_frequency, order=o.p_filter_order,
                            sample_time=p.sample_time)
    dpi = discretize_pi(pi.kp, pi.ki, sample_time=p.sample_time, method=method,
                        p_filter=p_filter)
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
    if isinstance(hysteresis, PrandtlIshlinskiiModel):
        if feedforward_structure != "parallel":
            raise ParameterError("feedforward_structure", feedforward_structure,
                                 "'parallel' with a Prandtl-Ishlinskii model (its analytic "
                                 "inverse runs on the reference; the in-loop series inverse "
                                 "is Bouc-Wen's)")
        return _design_with_pi_model(
            hysteresis, hysteresis_source or hysteresis.source or "user model", plant=plant,
            plant_source=plant_source, pi=pi, settings=settings, k0=k0, z_pi=z_pi, z_ff=z_ff,
            shaper=shaper, shaper_phase=shaper_phase, pair=pair, stage=stage,
            design_from=_design_label(design_from, plant_given, hysteresis_given),
            delay=delay, gain_from=o.feedforward_gain_from)
    if isinstance(hysteresis, BoucWenModel):  # a model (file) carries its rest state
        if hysteresis_rest_state is None:
            hysteresis_rest_state = _model_rest_state(hysteresis, p.voltage_min)
        if hysteresis_play is None:  # the model's own play (0 for the plain operator)
            hysteresis_play = hysteresis.play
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
    ff_scale = _feedforward_scale(float(xh[-1] - xh[0]), k0, p, o.feedforward_gain_from)
    shp = _shaper(shaper, pair, p.sample_time, shaper_phase)
    return TrackingDesign(plant=plant, plant_source=plant_source or "user model", pi=pi,
                          settings=settings, zpetc_pi=z_pi, zpetc_ff=z_ff,
                          feedforward_gain=k0, hysteresis=hysteresis,
                          hysteresis_source=hysteresis_source or "user parameters",
                          feedforward_scale=ff_scale, hysteresis_rest_state=h0,
                          hysteresis_play=play, shaper=shp,
                          feedforward_structure=feedforward_structure,
                          resonance_frequency=None if pair is None else pair[0] / (2 * np.pi),
                          design_from=_design_label(design_from, plant_given, hysteresis_given),
                          plant_delay=delay, feedforward_gain_from=o.feedforward_gain_from)


def _feedforward_scale(model_range: float, k0: float, p, gain_from: str) -> float:
    """Scale ``c`` of the reference before the inverse (:class:`TrackingOptions`).

    ``model_range`` is the hysteresis model's output over the full voltage range on the
    rising branch from rest, m.
    """
    if gain_from == "hysteresis":
        return 1.0
    return model_range / (k0 * (p.voltage_max - p.voltage_min))


def _resonance(plant) -> tuple[float, float] | None:
    """Find ``(omega_n [rad/s], zeta)`` of the design plant's least damped pole pair.

    None without a complex pair: the one place the design finds the resonance.
    """
    poles = np.asarray(ct.poles(plant), dtype=complex)
    return lightly_damped_pair(plant) if np.any(poles.imag > 0) else None


def _shaper(shaper: str, pair, sample_time: float,
            phase: str = "centroid") -> InputShaper | None:
    """Build the input shaper for the design plant's pole pair ``pair`` (None: off)."""
    if shaper == "auto":
        shaper = "zvd" if pair is not None and pair[1] < _AUTO_SHAPER_DAMPING else "none"
    if shaper == "none":
        return None
    if pair is None:
        raise ParameterError("shaper", shaper, "'none' for a plant without a complex pole "
                             "pair (nothing to shape for)")
    return input_shaper(shaper, *pair, sample_time=sample_time, phase=phase)


def _pi_model_at_rest(model: PrandtlIshlinskiiModel, u0: float) -> PrandtlIshlinskiiModel:
    """Move the model's plays monotonically from its rest voltage to ``u0``.

    A play of threshold r driven from output p to input v ends at min(max(p, v - r), v + r).
    """
    op = model.operator
    if not np.isfinite(model.rest_voltage) or model.rest_voltage == u0:
        return model
    v = u0 - op.u_offset
    moved = np.minimum(np.maximum(op.initial, v - op.thresholds), v + op.thresholds)
    return model.replace(operator=dataclasses.replace(op, initial=moved),
                         rest_voltage=float(u0))


def _design_with_pi_model(model, source, *, plant, plant_source, pi, settings, k0, z_pi, z_ff,
                          shaper, shaper_phase, pair, stage, design_from,
                          delay, gain_from) -> TrackingDesign:
    p = stage.params
    model = _pi_model_at_rest(model, p.voltage_min)
    ramp = np.linspace(p.voltage_min, p.voltage_max, 2001)
    y = model.simulate(np.concatenate([ramp, ramp[::-1]]))
    ff_scale = _feedforward_scale(float(y[ramp.size - 1] - y[0]), k0, p, gain_from)
    # the outputs at the amplifier's limits, reached from anywhere in range (every play that
    # can move sits at v -/+ r there): the range the inverse's target is held to, so that
    # the inverse's state stays the state of a voltage the amplifier can give
    out_range = (float(y[-1]), float(y[ramp.size - 1]))
    shp = _shaper(shaper, pair, p.sample_time, shaper_phase)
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
                          hysteresis_output_range=out_range, feedforward_gain_from=gain_from)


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


@frozen
class TrackingResult:
    """A closed-loop run.

    Attributes
    ----------
    t : ndarray
        Sample times ``k Ts``, s (computed when first read: a caller who needs only the
        metrics does not fill a record-long array for it).
    r : ndarray
        Reference, m.
    r_loop : ndarray
        Reference the loop received (after the shaper and ZPETC, when on, and the learned
        feedforward), m: the C runtime's internal loop reference.
    u_ff : ndarray
        Feedforward voltage, V: parallel, the inverse's voltage added to the PI output;
        series, the voltage the inverse gives for the feedforward target alone (the PI
        output set to 0) from its model state at that sample; 0 without feedforward. In
        series it is computed when first read (about 40 ns per sample, the inverse of the
        whole target), so a caller who never reads it does not pay for it.
    u : ndarray
        Stack voltage, V.
    y : ndarray
        Measured position, m.
    y_true : ndarray
        True position, m.
    controller : str
        The architecture run (``"pi"``, ``"pi+ff"``, ``"pi+zpetc"``, ``"pi+ff+zpetc"``).
    metrics : TrackingMetrics
        The figures of Tables 3.3/3.4 (m, percent).
    seed : int
        Noise seed of the run.
    u_command : ndarray or None
        The controller's command before DAC and amplifier, V.

    A run with ``outputs_only`` has ``r_loop``, ``u_ff``, ``u``, ``y`` and ``u_command`` None,
    and ``y_true`` too for a reference without steps.
    """

    t: np.ndarray = DeferredArray()
    r: np.ndarray
    r_loop: np.ndarray
    u_ff: np.ndarray = DeferredArray()
    u: np.ndarray
    y: np.ndarray
    y_true: np.ndarray
    controller: str
    metrics: TrackingMetrics
    seed: int
    u_command: np.ndarray | None = None


def _with_ringing(res: TrackingResult, design: TrackingDesign,
                  sample_time: float) -> TrackingResult:
    """Give a run scored with ``track(..., ringing=False)`` with its ringing measured.

    The same result otherwise: its deferred fields stay deferred.
    """
    metrics = dataclasses.replace(res.metrics, ringing_percent=ringing_percent(
        res.r, res.y_true, sample_time=sample_time,
        resonance_frequency=design.resonance_frequency))
    return DeferredArray.replace(res, metrics=metrics)


def stroke_limits(stage: VirtualStage) -> tuple[float, float]:
    """Give the positions the stage reaches quasi-statically.

    Parameters
    ----------
    stage : VirtualStage
        The stage (its voltage range and stroke).

    Returns
    -------
    low, high : float
        ``K0 u_min`` and the stroke at ``u_max``, m.
    """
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
    outputs_only: bool = False,
    y_true_sink: Callable[[int, np.ndarray], None] | None = None,
    ringing: bool = True,
) -> TrackingResult:
    """Run one architecture on the virtual stage at its sample rate.

    Parameters
    ----------
    reference : Signal or array_like
        Position reference, m, sampled at the stage's Ts.
    controller : {"pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"}
        The architecture.
    design : TrackingDesign, optional
        Default :func:`design_tracking` of ``stage``.
    stage : VirtualStage, optional
        Default ``VirtualStage()``.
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
    outputs_only : bool
        Keep only the true position ``y_true`` and the metrics: ``y``, ``u``,
        ``u_command``, ``r_loop`` and ``u_ff`` are then None, neither kept nor allocated
        record-long (a caller who needs only the figures saves their memory and first-touch
        page faults; the measured position is scored block by block,
        :class:`~piezostage.metrics.TrackingScore`); for a reference without steps (a sine:
        no per-step figure reads it) the true position is scored so too and ``y_true`` is
        None. The same run: the same ``y_true`` and metrics, bit for bit.
    y_true_sink : callable, optional
        ``y_true_sink(k0, block)`` with the true position (m) of samples ``k0`` onwards, in
        order: per block as the loop makes it where ``y_true`` is not kept, else once, whole,
        after the run (e.g. :class:`~piezostage.metrics.SettledScore`'s ``add``).
    ringing : bool
        Measure the metrics' ``ringing_percent`` (False: NaN; one zero-phase band-pass of the
        true position less, for a run whose ringing nobody reads, such as an ILC trial that
        is not the best: :func:`~piezostage.metrics.ringing_percent` gives it later).

    Returns
    -------
    TrackingResult
        The run's signals (s, m, V) and its metrics.

    Notes
    -----
    The controller is the C runtime (:mod:`piezostage.runtime`), called once per sample by
    the compiled loop against the virtual stage (:func:`run_closed_loop`).
    """
    check_choice("controller", controller, CONTROLLERS)
    stage = stage if stage is not None else VirtualStage()
    p = stage.params
    r = np.ascontiguousarray(reference.values if isinstance(reference, Signal) else reference,
                             dtype=float)
    finite, r_min, r_max = _finite_range(r) if r.ndim == 1 else (False, 0.0, 0.0)
    if r.ndim != 1 or r.size < 2 or not finite:
        raise ParameterError("reference", f"array of shape {r.shape}",
                             "a finite 1-D array of >= 2 positions in m")
    if r_min == r_max:
        raise ParameterError("reference", f"constant at {r_min:g} m",
                             "a reference that varies (VAF divides by its variance)")
    if isinstance(reference, Signal) and abs(reference.sample_time - p.sample_time) > 1e-12:
        raise ParameterError("reference sample time", reference.sample_time,
                             f"{p.sample_time:g} s (the loop's)", unit="s")
    if check_stroke:
        lo, hi = stroke_limits(stage)
        tol = 1e-9
        if r_min < lo - tol or r_max > hi + tol:
            bad = float(r_min if r_min < lo - tol else r_max)
            raise ParameterError("reference", bad, f"[{lo:g}, {hi:g}] m (the stage's stroke, "
                                 f"{hi * 1e6:.4g} um at {p.voltage_max:g} V)", unit="m")
    design = design if design is not None else design_tracking(stage)
    if learned is not None:
        learned = np.ascontiguousarray(learned, dtype=float)
        if learned.shape != r.shape or not _finite_range(learned)[0]:
            raise ParameterError("learned", f"array of shape {learned.shape}",
                                 f"a finite 1-D array of the reference's length {r.size} (m)")
    params = controller_params(design, controller, learned=learned)
    use_ff_or_zpetc = controller != "pi"
    lead = design.shaper.advance_steps if design.shaper is not None and use_ff_or_zpetc else 0
    # outputs_only: the measured position is scored block by block as the loop makes it, not
    # kept; else it is scored whole after the run (what tracking_metrics does: the same
    # figures either way)
    score = TrackingScore(r)
    stream_true = outputs_only and score.streams_true

    def true_sink(k0: int, block: np.ndarray) -> None:
        score.add_true(k0, block)
        if y_true_sink is not None:
            y_true_sink(k0, block)

    run = run_closed_loop(stage, r, params, seed=seed, progress=progress,
                          outputs_only=outputs_only,
                          y_meas_sink=score.add if outputs_only else None,
                          y_true_sink=true_sink if stream_true else None)
    u, y_true, y_meas = run.u, run.y_true, run.y_meas
    if y_true_sink is not None and not stream_true:
        y_true_sink(0, y_true)
    if not outputs_only:
        score.add(0, y_meas)
    metrics = score.metrics(p.sample_time, y_true, lead_steps=lead,
                            resonance_frequency=design.resonance_frequency, ringing=ringing)
    return TrackingResult(t=UniformGrid(r.size, p.sample_time), r=r, r_loop=run.r_loop,
                          u_ff=DeferredArray.stored(run, "u_ff"),
                          u=u, y=y_meas,
                          y_true=y_true, controller=controller,
                          metrics=metrics,
                          seed=int(seed), u_command=run.u_command)

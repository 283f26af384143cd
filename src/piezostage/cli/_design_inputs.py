"""The inputs of a controller design, shared by the tracking commands.

Option groups defined once (design, learning, loop plant) and given to ``track``, ``compare``
and ``export`` by decorators (:func:`option_group`); the plant of ``--model`` or
``--num/--den``; the design of :func:`tracking_design`; the reference of ``--reference``.
Errors name the flag as typed.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive, check_samples
from ._common import FIGURE, api_flags, output_option, renamed
from ._groups import option_group

if TYPE_CHECKING:
    from ..stage import VirtualStage

__all__ = ["DESIGN_OPTIONS", "LearningRequest", "design_options", "learning_request", "loop_stage",
           "tracking_design", "with_design_options", "with_learning_options",
           "with_plant_options"]

_DESIGN_FROM = typer.Option("identified", "--design-from", help="Where the design models "
                            "not given as files come from: identified (default: the chirp and "
                            "triangle experiments on the virtual stage, as on hardware, cached "
                            "on disk) or truth (the twin's own true parameters: an oracle no "
                            "user has).")
_DESIGN_SEED = typer.Option(0, "--design-seed", min=0, help="Seed of the identification "
                            "experiments (noise and GA) behind --design-from identified.")


def _source_kind(given, design_from: str) -> str:
    return "user model" if given else design_from


def _floats(text: str, flag: str) -> list[float]:
    import numpy as np

    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise ParameterError(flag, text, "comma-separated numbers, e.g. 1,635.8,7.6e5") from None
    if not vals or not all(np.isfinite(vals)):
        raise ParameterError(flag, text, "a non-empty list of finite numbers")
    return vals


def play_option(text: str, flag: str) -> float | str:
    """Read a play option (``--play-v``, ``--design-play-v``): ``fit`` or a half-width in V."""
    from ..identification import PLAY_BOUNDS

    valid = f"fit, or a half-width in V from {PLAY_BOUNDS[0]:g} to {PLAY_BOUNDS[1]:g}"
    text = str(text).strip()
    if text == "fit":
        return text
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(flag, text, valid) from None
    if not (PLAY_BOUNDS[0] <= value <= PLAY_BOUNDS[1]):
        raise ParameterError(flag, value, valid, unit="V")
    return value


def _choice(flag: str, value: str, name: str) -> str:
    """Return ``value`` if it is one of ``piezostage.control.<name>``, else refuse it.

    The list is the library's, not a copy; the ParameterError names ``flag``.
    """
    from .. import control

    choices = getattr(control, name)
    if value not in choices:
        raise ParameterError(flag, value, "one of: " + ", ".join(choices))
    return value


def _design_from(value: str) -> str:
    return _choice("--design-from", value, "DESIGN_SOURCES")


def _plant(model: Path | None, num: str | None, den: str | None, stage: VirtualStage, *,
           design_from: str = "identified", design_seed: int = 0):
    """Give (plant, source) from --model or --num/--den, else identified on the stage.

    Identified by the chirp experiment (cached) or, with --design-from truth, the twin's
    nominal model.
    """
    import control as ct

    from ..control import TRUTH_PLANT_SOURCE, design_models

    if model is not None and (num is not None or den is not None):
        raise ParameterError("--model", str(model), "either --model or --num/--den, not both")
    if model is not None:
        from ..identification import PlantModel, load_model

        m = load_model(model)
        if not isinstance(m, PlantModel):
            raise ParameterError("--model", str(model), "a model file of kind transfer_function "
                                 "(a bouc_wen model goes to --hysteresis-model)")
        # the file's pure delay (s) goes with the plant into the PI, loop and ZPETC design
        return m.of(m, tf=_checked(m.tf, "--model")), f"model file {model}"
    if (num is None) != (den is None):
        raise ParameterError("--num" if num is None else "--den", None,
                             "both --num and --den (descending powers of s)")
    if num is not None:
        n, d = _floats(num, "--num"), _floats(den, "--den")
        if len(n) > len(d):
            raise ParameterError("--num", num, f"at most {len(d)} coefficients (a proper, causal "
                                 "model: deg num <= deg den)")
        if d[0] == 0:
            raise ParameterError("--den", den, "a non-zero leading coefficient")
        return _checked(ct.tf(n, d), "--num/--den"), "--num/--den"
    if _design_from(design_from) == "truth":
        return stage.nominal_model, TRUTH_PLANT_SOURCE
    m = design_models(stage, seed=design_seed, hysteresis=False)
    return m.plant, m.plant_source


def _delay_and_tf(plant):
    """(pure delay [s], transfer function) of a PlantModel or a bare transfer function."""
    from ..identification import PlantModel

    if isinstance(plant, PlantModel):
        return plant.delay, plant.tf
    return 0.0, plant


def _checked(plant, flag):
    from ..control import check_plant

    try:
        return check_plant(plant, name=flag)
    except ParameterError as exc:
        raise ParameterError(flag, exc.value, exc.valid) from None


def _step_dict(info) -> dict:
    if info is None:
        return {"rise_time": None, "settling_time": None, "overshoot_percent": None}
    return {"rise_time": info.rise_time, "settling_time": info.settling_time,
            "overshoot_percent": info.overshoot_percent}

_OPTION_FLAGS = {
    "pi_method": "--pi", "discretisation": "--discretisation", "method": "--discretisation",
    "anti_windup": "--anti-windup", "notch_frequencies": "--notch-hz", "notch_auto": "--notch-auto",
    "notch_damping": "--notch-damping", "notch_depth": "--notch-depth",
    "notch frequency": "--notch-hz", "notch damping": "--notch-damping",
    "notch depth": "--notch-depth", "zero_radius": "--zero-radius",
    "feedforward_structure": "--ff-structure", "feedforward_gain_from": "--ff-gain-from",
    "shaper": "--shaper",
    "shaper_phase": "--shaper-phase",
    "design_from": "--design-from", "design_seed": "--design-seed", "kp, ki": "--kp-v-per-m/--ki-v-per-m-s",
    "design_play": "--design-play-v", "p_filter_frequency": "--p-filter-hz",
    "p_filter_order": "--p-filter-order",
    "kp": "--kp-v-per-m", "ki": "--ki-v-per-m-s",
}


def tracking_options(*, pi_method="spec", kp=None, ki=None, pi_file=None,
                     discretisation="tustin", anti_windup="back-calculation", notch_hz=None,
                     notch_damping=0.7, notch_depth=0.12, zero_radius=1.0,
                     design_from="identified", design_seed=0, notch_auto=False, shaper="auto",
                     ff_structure="auto", shaper_phase="centroid", ff_gain_from="plant",
                     design_play="0", p_filter_hz=None, p_filter_order=2, **_models):
    """Build the :class:`~piezostage.control.TrackingOptions` of the design options, once.

    The options are :data:`DESIGN_OPTIONS`; errors name the flag.
    """
    from ..control import TrackingOptions

    with api_flags(**_OPTION_FLAGS):
        pi = _given_pi(kp, ki, pi_file)
        play = play_option(design_play, "--design-play-v")
        return TrackingOptions(pi=pi, pi_method=pi_method, discretisation=discretisation,
                               anti_windup=anti_windup, notch_frequencies=tuple(notch_hz or ()),
                               notch_auto=notch_auto, notch_damping=notch_damping,
                               notch_depth=notch_depth, zero_radius=zero_radius,
                               feedforward_structure=ff_structure,
                               feedforward_gain_from=ff_gain_from, shaper=shaper,
                               shaper_phase=shaper_phase, design_from=design_from,
                               design_seed=design_seed, design_play=play,
                               p_filter_frequency=p_filter_hz, p_filter_order=p_filter_order)


def read_pi_file(path):
    """Read the PIDesign of a PI file (``control pi --out``)."""
    from ..control import read_pi

    return read_pi(path)


def _given_pi(kp, ki, pi_file):
    """Give the PIDesign of --kp-v-per-m/--ki-v-per-m-s or --pi-file (None: designed by --pi)."""
    from ..control import PIDesign

    if (kp is None) != (ki is None):
        raise ParameterError("--kp-v-per-m" if kp is None else "--ki-v-per-m-s", None,
                             "both --kp-v-per-m and --ki-v-per-m-s")
    if pi_file is not None and kp is not None:
        raise ParameterError("--pi-file", str(pi_file),
                             "either --pi-file or --kp-v-per-m/--ki-v-per-m-s")
    if pi_file is not None:
        return read_pi_file(pi_file)
    return None if kp is None else PIDesign(kp=kp, ki=ki, method="manual")


def tracking_design(stage, *, model=None, hysteresis_model=None, **options):
    """Design the TrackingDesign of the tracking commands (``track``, ``compare``, ``export``).

    The design options (:data:`DESIGN_OPTIONS`) as a TrackingOptions, models from --model /
    --hysteresis-model, the rest identified on the stage (cached, seeded by --design-seed)
    or, with --design-from truth, the twin's own.
    """
    from ..control import design_tracking

    # every file (--pi-file, --hysteresis-model, --model) is read and checked before any
    # design work: identifying the twin takes seconds
    opts = tracking_options(**options)
    hyst, hsource = None, None
    if opts.design_play != 0.0 and (hysteresis_model is not None
                                    or opts.design_from == "truth"):
        # the play is of the Bouc-Wen model the design identifies: unused otherwise
        raise ParameterError("--design-play-v", opts.design_play,
                             "0 (the default) with --hysteresis-model or --design-from truth: "
                             "the design's hysteresis model is then not identified", unit="V"
                             if opts.design_play != "fit" else "")
    if hysteresis_model is not None:
        from ..identification import BoucWenModel, PrandtlIshlinskiiModel, load_model

        # the feedforward inverts it: a Bouc-Wen loop that is not invertible is refused here,
        # naming the file and the field
        m = load_model(hysteresis_model, invertible=True)
        if not isinstance(m, BoucWenModel | PrandtlIshlinskiiModel):
            raise ParameterError("--hysteresis-model", str(hysteresis_model),
                                 "a model file of kind bouc_wen or prandtl_ishlinskii")
        if isinstance(m, PrandtlIshlinskiiModel) and opts.feedforward_structure == "series":
            raise ParameterError("--ff-structure", "series", "parallel or auto with a "
                                 "Prandtl-Ishlinskii model (its analytic inverse acts on the "
                                 "reference; the in-loop series inverse is Bouc-Wen's)")
        hyst, hsource = m, f"model file {hysteresis_model}"
    plant, source = _plant(model, None, None, stage, design_from=opts.design_from,
                           design_seed=opts.design_seed)
    with api_flags(**_OPTION_FLAGS):
        design = design_tracking(stage, opts, plant=plant, plant_source=source,
                                 hysteresis=hyst, hysteresis_source=hsource)
    # the plant was resolved here (file or identified/truth): name its origin, not "user model"
    label = {"plant": "user model" if model is not None else opts.design_from,
             "hysteresis": "user model" if hysteresis_model is not None else opts.design_from}
    kind = (label["plant"] if label["plant"] == label["hysteresis"]
            else f"plant: {label['plant']}, hysteresis: {label['hysteresis']}")
    return dataclasses.replace(design, design_from=kind)


def plant_options():
    """Make the options that replace the twin by the user's models as the closed loop's plant."""
    return dict(
        plant=typer.Option(None, "--plant", help="Run the closed loop on this identified "
                           "linear model (JSON, kind transfer_function, with its delay) "
                           "instead of the twin, on the twin's kernel (DAQ, amplifier, sensor "
                           "noise of --config; no creep)."),
        plant_hysteresis=typer.Option(None, "--plant-hysteresis", help="With --plant: the "
                                      "actuator's Bouc-Wen model (JSON, kind bouc_wen) ahead of "
                                      "the linear model (default: linear)."),
    )


#: ``--plant``, ``--plant-hysteresis`` (the keyword arguments of :func:`loop_stage` after
#: ``config``), as the dict ``plant_options``
with_plant_options = option_group("plant_options", plant_options(),
                                  {"plant": Path | None, "plant_hysteresis": Path | None})


def loop_stage(config, plant=None, plant_hysteresis=None):
    """Build the stage the closed loop runs on.

    The twin of --config, or (--plant) the user's models on the twin's kernel.
    """
    from ..stage import VirtualStage, load_stage_parameters

    params = load_stage_parameters(config)
    if plant is None:
        if plant_hysteresis is not None:
            raise ParameterError("--plant-hysteresis", str(plant_hysteresis), "only with --plant")
        return VirtualStage(params)
    from ..identification import BoucWenModel, PlantModel, load_model

    m = load_model(plant)
    if not isinstance(m, PlantModel):
        raise ParameterError("--plant", str(plant), "a model file of kind transfer_function")
    hyst = None
    if plant_hysteresis is not None:
        hyst = load_model(plant_hysteresis)
        if not isinstance(hyst, BoucWenModel):
            raise ParameterError("--plant-hysteresis", str(plant_hysteresis),
                                 "a model file of kind bouc_wen")
    with api_flags(**{"plant": "--plant", "plant DC gain": "--plant", "plant delay": "--plant",
                      "hysteresis": "--plant-hysteresis"}):
        return VirtualStage.from_model(m.of(m, tf=_checked(m.tf, "--plant")),
                                       hysteresis=hyst, params=params)


SINE_OFFSET_OPTION = typer.Option(
    None, "--sine-offset-um", help="Centre of the sine, um (default 75: 0-150 um, the "
    "thesis's; 76.68 centres it in the band a full-range 1 Hz sine reaches on the built-in "
    "stage, docs/control.md).")


def _reference(reference: str, duration: float | None, stage, offset_um=None):
    from ..control import read_reference, stroke_limits, thesis_reference

    ts = stage.params.sample_time
    if duration is not None:
        check_samples("--duration-s", check_positive("--duration-s", duration, unit="s"),
                      duration / ts)
    if offset_um is not None and (reference != "sine" or not offset_um >= 75.0):
        raise ParameterError("--sine-offset-um", offset_um, ">= 75 (troughs >= 0 um), with "
                             "--reference sine", unit="um")
    if reference in ("staircase", "sine"):
        sig = thesis_reference(reference, duration=duration, sample_time=ts,
                               offset=None if offset_um is None else offset_um * 1e-6)
    else:
        path = Path(reference)
        if not path.suffix:
            raise ParameterError("--reference", reference, "staircase, sine or a .csv/.mat file")
        sig = read_reference(path, sample_time=ts)
        if duration is not None:
            n = int(round(duration / ts))
            if not 2 <= n <= sig.values.size:
                raise ParameterError("--duration-s", duration,
                                     f"2 samples to the file's {sig.values.size * ts:g} s",
                                     unit="s")
            sig = type(sig)(sig.t[:n], sig.values[:n], sig.name, sig.unit, sig.info)
    lo, hi = stroke_limits(stage)
    vals = sig.values
    if vals.min() < lo - 1e-12 or vals.max() > hi + 1e-12:
        bad = float(vals.min() if vals.min() < lo - 1e-12 else vals.max())
        raise ParameterError("--reference", bad, f"[{lo:g}, {hi:g}] m (the stage's stroke, "
                             f"{hi * 1e6:.4g} um at {stage.params.voltage_max:g} V)", unit="m")
    return sig


def _zoom(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    vals = _floats(text, "--zoom-s")
    if len(vals) != 2 or not vals[0] < vals[1]:
        raise ParameterError("--zoom-s", text, "'t0,t1' with t0 < t1, s")
    return vals[0], vals[1]



_CONTROLLER_HELP = "Architecture: pi, pi+ff, pi+zpetc, pi+ff+zpetc (Fig. 3.22-3.25)."


def design_options():
    return dict(
        model=typer.Option(None, "--model", help="Plant model (JSON, kind transfer_function) "
                           "for the PI and ZPETC design; default identified on the virtual "
                           "stage (see --design-from)."),
        hysteresis_model=typer.Option(None, "--hysteresis-model", help="Hysteresis model (JSON, "
                                      "kind bouc_wen or prandtl_ishlinskii) for the feedforward, "
                                      "with its rest state (Prandtl-Ishlinskii: its exact "
                                      "analytic inverse); "
                                      "default identified on the virtual stage (see "
                                      "--design-from)."),
        pi_method=typer.Option("spec", "--pi", help="PI tuning: spec (0.04 s / 0.08 s / 20 %), "
                               "ziegler-nichols, or thesis (Eq. 3.7 in SI)."),
        kp=renamed(None, "--kp-v-per-m", "--kp", help="Proportional gain, V/m (with "
                    "--ki-v-per-m-s, overrides --pi)."),
        ki=renamed(None, "--ki-v-per-m-s", "--ki", help="Integral gain, V/(m s)."),
        pi_file=typer.Option(None, "--pi-file", help="PI gains from this file (`piezostage "
                             "control pi --out`), instead of --pi or --kp-v-per-m/--ki-v-per-m-s."),
        discretisation=typer.Option("tustin", "--discretisation", help="PI discretisation: "
                                    "tustin or zoh."),
        anti_windup=typer.Option("back-calculation", "--anti-windup", help="back-calculation, "
                                 "clamping or none."),
        notch_hz=typer.Option(None, "--notch-hz", help="Notch filter centre on the command, Hz "
                              "(repeat for a second one; the stage's resonance is 132 Hz)."),
        notch_auto=typer.Option(False, "--notch-auto", help="Notches at the design model's "
                                "lightly damped resonances (damping < 0.3), cancelling them."),
        notch_damping=typer.Option(0.7, "--notch-damping", help="Damping ratio of the notch "
                                   "poles (width), dimensionless."),
        notch_depth=typer.Option(0.12, "--notch-depth", help="Notch gain at its centre, "
                                 "dimensionless (0.12 = 0.086 / 0.7 cancels the resonance)."),
        zero_radius=typer.Option(1.0, "--zero-radius", help="ZPETC: zeros with |z| >= R are not "
                                 "cancelled."),
        shaper=typer.Option("auto", "--shaper", help="Input shaper on the reference of "
                            "PI+FF, PI+ZPETC, PI+FF+ZPETC (not PI alone): auto (zvd if the "
                            "design model has a pole pair damped below 0.3), none, zv or zvd, "
                            "for its least damped pole pair, with preview."),
        shaper_phase=typer.Option("centroid", "--shaper-phase", help="Shaper placement: "
                                  "centroid (Singer-Seering impulses advanced by their "
                                  "centroid) or zero (time-symmetric impulses cancelling the "
                                  "mode, Hann-smoothed over a quarter period; zero phase)."),
        ff_structure=typer.Option("auto", "--ff-structure", help="Hysteresis inverse: series "
                                  "(between PI and amplifier, its state following the command; "
                                  "Bouc-Wen only), parallel (its voltage for the reference "
                                  "added to the PI output), or auto (series for Bouc-Wen, "
                                  "parallel for Prandtl-Ishlinskii)."),
        ff_gain_from=typer.Option("plant", "--ff-gain-from", help="Feedforward's static "
                                  "gain: plant (its voltage over the full range is r / K0, the "
                                  "design plant's DC gain) or hysteresis (the hysteresis "
                                  "model's output is the position, scale 1: consistent with "
                                  "models identified on measured positions)."),
        design_from=_DESIGN_FROM,
        design_seed=_DESIGN_SEED,
        design_play=typer.Option("0", "--design-play-v", help="Play of the Bouc-Wen model "
                                 "identified for the design (ahead of its state), V: 0 (the "
                                 "thesis's plain operator) or fit (a GA variable in 0-5 V); "
                                 "the feedforward inverts the model with it."),
        p_filter_hz=typer.Option(None, "--p-filter-hz", help="Low-pass on the measurement the "
                                 "PI's proportional path sees, cut-off in Hz (default off; the "
                                 "integrator sees the raw error, the ZPETC inverts the loop "
                                 "with it)."),
        p_filter_order=typer.Option(2, "--p-filter-order", help="Order of that low-pass: 1 "
                                    "or 2 (Butterworth)."),
    )


DESIGN_OPTIONS = design_options()
_D = DESIGN_OPTIONS
# the annotations of the design options (typer reads the type of each from them)
DESIGN_OPTION_TYPES = {
    "model": Path | None, "hysteresis_model": Path | None, "pi_method": str,
    "kp": float | None, "ki": float | None, "pi_file": Path | None, "discretisation": str, "anti_windup": str,
    "notch_hz": list[float] | None, "notch_auto": bool, "notch_damping": float,
    "notch_depth": float, "zero_radius": float, "shaper": str, "shaper_phase": str,
    "ff_structure": str, "ff_gain_from": str,
    "design_from": str, "design_seed": int, "design_play": str, "p_filter_hz": float | None,
    "p_filter_order": int,
}


#: every design option of ``track``, ``compare`` and ``export`` (the keyword arguments of
#: :func:`tracking_design`), as the dict ``design_options``
with_design_options = option_group("design_options", DESIGN_OPTIONS, DESIGN_OPTION_TYPES)


_LEARNING = ("none", "ilc")


def _learning_options():
    return dict(
        learning=typer.Option("none", "--learning", help="none, or ilc: iterative learning "
                              "control, the reference repeated trial after trial (each a fresh "
                              "run with its own noise seed), a feedforward learned between "
                              "trials (docs/control.md)."),
        iterations=typer.Option(10, "--iterations", help="ILC: most trials (the first is also "
                                "run once more for the noise floor)."),
        ilc_gain=typer.Option(1.0, "--ilc-gain", help="ILC learning gain, dimensionless, in "
                              "(0, 2)."),
        ilc_cutoff_hz=typer.Option(10.0, "--ilc-cutoff-hz", help="ILC: cut-off of the "
                                   "zero-phase Butterworth robustness filter Q, Hz."),
        ilc_filter_order=typer.Option(2, "--ilc-filter-order", help="ILC: order of Q's "
                                      "Butterworth prototype (1 to 8; filtfilt doubles it)."),
        ilc_stop_factor=typer.Option(1.2, "--ilc-stop-factor", help="ILC: stop when the "
                                     "in-band error is within this factor of the measured "
                                     "in-band noise floor, dimensionless (>= 1)."),
        ilc_feedback=typer.Option("design", "--ilc-feedback", help="ILC: feedback during the "
                                  "trials: design (the design's PI) or integral (its integral "
                                  "part alone: less sensor noise on the stack; smooth "
                                  "periodic references)."),
        ilc_gain_schedule=typer.Option("constant", "--ilc-gain-schedule", help="ILC: constant "
                                       "gain, or harmonic (gain / j after trial j: the learned "
                                       "noise averages out; no noise-floor stop)."),
        ilc_law=typer.Option("inverse", "--ilc-law", help="ILC: learning law: inverse (the "
                             "identified loop's ZPETC, Q on the learned signal) or gradient "
                             "(the loop's adjoint, G^T Q e: zero phase, monotone; the "
                             "staircase's, docs/control.md)."),
        ilc_hold_ms=typer.Option(0.0, "--ilc-hold-ms", help="ILC, gradient law: hold the "
                                 "update at 0 over this long before each reference step, ms "
                                 "(no correction moves the stage before a step)."),
        ilc_harmonic_from=typer.Option(1, "--ilc-harmonic-from", help="ILC, harmonic "
                                       "schedule: full gain up to this trial k, then gain k / "
                                       "j (1: gain / j throughout)."),
        ilc_plot=output_option(FIGURE, None, "--ilc-plot", help="ILC: write the iteration curve (error "
                              "per trial beside the noise floor) to this .png/.svg/.pdf."),
    )


LEARNING_OPTION_TYPES = {
    "learning": str, "iterations": int, "ilc_gain": float, "ilc_cutoff_hz": float,
    "ilc_filter_order": int, "ilc_stop_factor": float, "ilc_feedback": str,
    "ilc_gain_schedule": str, "ilc_law": str, "ilc_hold_ms": float, "ilc_harmonic_from": int,
    "ilc_plot": Path | None,
}
#: the ILC options of ``track`` and ``compare``, as the dict ``learning_options``
with_learning_options = option_group("learning_options", _learning_options(),
                                     LEARNING_OPTION_TYPES)


# learn_ilc's argument -> the flag that sets it
_ILC_FLAGS = {"iterations": "--iterations", "gain": "--ilc-gain",
              "cutoff_frequency": "--ilc-cutoff-hz", "filter_order": "--ilc-filter-order",
              "stop_factor": "--ilc-stop-factor", "feedback": "--ilc-feedback",
              "gain_schedule": "--ilc-gain-schedule", "law": "--ilc-law",
              "hold": "--ilc-hold-ms", "harmonic_start": "--ilc-harmonic-from"}


@frozen
class LearningRequest:
    """The ILC settings of ``--learning ilc`` and its options (see :func:`learning_request`)."""

    iterations: int
    gain: float
    cutoff_frequency: float
    filter_order: int
    stop_factor: float
    feedback: str
    gain_schedule: str
    plot: Path | None
    law: str = "inverse"
    hold: float = 0.0
    harmonic_start: int = 1

    def run(self, sig, controller, *, design, stage, seed, initial=None, progress=None):
        """Run :func:`piezostage.control.learn_ilc` with these settings; errors name the flag."""
        from ..control import learn_ilc

        try:
            return learn_ilc(sig, controller, design=design, stage=stage,
                             iterations=self.iterations, gain=self.gain,
                             cutoff_frequency=self.cutoff_frequency,
                             filter_order=self.filter_order, stop_factor=self.stop_factor,
                             feedback=self.feedback, gain_schedule=self.gain_schedule,
                             law=self.law, hold=self.hold,
                             harmonic_start=self.harmonic_start, seed=seed, initial=initial, progress=progress)
        except ParameterError as exc:
            if exc.name == "hold":  # the flag is in ms
                raise ParameterError("--ilc-hold-ms", self.hold * 1e3, "0 to 1000 ms, and 0 "
                                     "unless --ilc-law gradient") from None
            if exc.name in _ILC_FLAGS:
                raise ParameterError(_ILC_FLAGS[exc.name], exc.value, exc.valid) from None
            raise


def learning_request(options: dict) -> LearningRequest | None:
    """Give the LearningRequest of the learning options, or None for ``--learning none``.

    ILC-only options given without ``--learning ilc`` are refused, naming the flag.
    """
    from ..control import ILC_FEEDBACK, ILC_GAIN_SCHEDULES, ILC_LAWS

    learning = options["learning"]
    if learning not in _LEARNING:
        raise ParameterError("--learning", learning, "one of: " + ", ".join(_LEARNING))
    for flag, key, valid in (("--ilc-feedback", "ilc_feedback", ILC_FEEDBACK),
                             ("--ilc-gain-schedule", "ilc_gain_schedule", ILC_GAIN_SCHEDULES),
                             ("--ilc-law", "ilc_law", ILC_LAWS)):
        if options[key] not in valid:
            raise ParameterError(flag, options[key], "one of: " + ", ".join(valid))
    if learning != "ilc":
        # any ILC option moved from its default would be silently unused
        for key, opt in _learning_options().items():
            if key != "learning" and options[key] != opt.default:
                raise ParameterError(opt.param_decls[0], str(options[key]),
                                     "only with --learning ilc")
        return None
    return LearningRequest(iterations=options["iterations"], gain=options["ilc_gain"],
                           cutoff_frequency=options["ilc_cutoff_hz"],
                           filter_order=options["ilc_filter_order"],
                           stop_factor=options["ilc_stop_factor"],
                           feedback=options["ilc_feedback"],
                           gain_schedule=options["ilc_gain_schedule"], plot=options["ilc_plot"],
                           law=options["ilc_law"], hold=options["ilc_hold_ms"] * 1e-3,
                           harmonic_start=options["ilc_harmonic_from"])

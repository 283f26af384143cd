"""``piezostage control pi|zpetc``, ``piezostage track`` and ``piezostage compare``.

PI design, ZPETC design and closed-loop tracking on the virtual stage (thesis 3.5-3.7). SI
units.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import typer

from .._errors import ParameterError
from .._validate import check_positive, check_samples
from ._common import (
    FIGURE,
    JSON_OPTION,
    MODEL,
    RECORD,
    STAGE_CONFIG_OPTION,
    api_flags,
    emit,
    output_option,
    progress_bar,
    renamed,
    seed_option,
    warn,
)
from ._main import app

if TYPE_CHECKING:
    from ..stage import VirtualStage

__all__ = ["DESIGN_OPTIONS", "control_app", "design_options", "tracking_design"]

control_app = typer.Typer(
    help="Controller design (thesis 3.5-3.6): PI tuning and ZPETC filters. SI units: gains in "
    "V/m and V/(m s), times in s.",
    no_args_is_help=True,
)
app.add_typer(control_app, name="control")

_JSON = JSON_OPTION
_MODEL = typer.Option(None, "--model", help="Plant model file (JSON, kind transfer_function, "
                      "u [V] -> y [m], descending powers of s) from `piezostage identify`.")
_NUM = typer.Option(None, "--num", help="Plant numerator, comma-separated, descending powers of "
                    "s (u [V] -> y [m]); with --den instead of --model.")
_DEN = typer.Option(None, "--den", help="Plant denominator, comma-separated, descending powers "
                    "of s.")
_CONFIG = STAGE_CONFIG_OPTION
_DISC = typer.Option("tustin", "--discretisation", help="PI discretisation: tustin or zoh.")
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
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise ParameterError(flag, text, "comma-separated numbers, e.g. 1,635.8,7.6e5") from None
    if not vals or not all(np.isfinite(vals)):
        raise ParameterError(flag, text, "a non-empty list of finite numbers")
    return vals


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
        from ..identification import load_model

        m = load_model(model)
        if not isinstance(m, ct.TransferFunction):
            raise ParameterError("--model", str(model), "a model file of kind transfer_function "
                                 "(a bouc_wen model goes to --hysteresis-model)")
        from ..identification import PlantModel

        # the file's pure delay (s) goes with the plant into the PI, loop and ZPETC design
        return PlantModel.of(m, tf=_checked(m, "--model")), f"model file {model}"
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


@control_app.command("pi")
def pi_command(
    method: str = typer.Option("spec", "--method", help="ziegler-nichols (process reaction, "
                               "tangent at the inflection point) or spec (rise/settling/overshoot "
                               "targets)."),
    model: Path | None = _MODEL,
    num: str | None = _NUM,
    den: str | None = _DEN,
    rise_time: float = typer.Option(0.04, "--rise-time-s", help="Target 10-90 % rise time, s "
                                    "(spec; thesis 0.04 s)."),
    settling_time: float = typer.Option(0.08, "--settling-time-s", help="Target 2 % settling "
                                        "time, s (spec; thesis 0.08 s)."),
    overshoot: float = typer.Option(20.0, "--overshoot-percent", help="Target overshoot, percent "
                                    "(spec; thesis 20 %)."),
    sample_time: float = renamed(1e-4, "--sample-time-s", "--ts", help="Sample time of the "
                                 "discrete loop whose step figures are reported, s."),
    discretisation: str = _DISC,
    design_from: str = _DESIGN_FROM,
    design_seed: int = _DESIGN_SEED,
    out: Path | None = output_option(MODEL, None, "--out", help="Write the PI design (JSON: kp, "
                                     "ki, method, plant, step figures) to this .json, for "
                                     "`control zpetc --pi-file` and `track --pi-file`."),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Tune a PI controller kp + ki/s (V/m, V/(m s)) for a plant model.

    The plant defaults to the one identified on the virtual stage.
    """
    from ..control import design_pi, thesis_pi, write_pi
    from ..stage import VirtualStage, load_stage_parameters

    if method not in ("ziegler-nichols", "spec"):  # design_pi's methods that use the plant
        raise ParameterError("--method", method, "one of: ziegler-nichols, spec")
    _choice("--discretisation", discretisation, "DISCRETISATIONS")
    check_positive("--sample-time-s", sample_time, unit="s")
    if method == "spec" and not sample_time < rise_time:
        raise ParameterError("--sample-time-s", sample_time,
                             f"(0, {rise_time:g}) s (below --rise-time-s)",
                             unit="s")
    stage = VirtualStage(load_stage_parameters(config))
    plant, source = _plant(model, num, den, stage, design_from=design_from,
                           design_seed=design_seed)
    delay, plant = _delay_and_tf(plant)
    targets = {} if method != "spec" else {"rise_time": rise_time,
                                            "settling_time": settling_time,
                                            "overshoot_percent": overshoot}
    d = design_pi(plant, method, sample_time=sample_time, discretisation=discretisation,
                  delay=delay, **targets)
    th = thesis_pi()
    result = {"method": method, "kp": d.kp, "ki": d.ki, "integral_time": d.integral_time,
              "plant_source": source, "design_from": _source_kind(model or num, design_from),
              "sample_time": sample_time, "plant_delay": delay,
              "discretisation": discretisation, **_step_dict(d.step),
              "thesis_kp": th.kp, "thesis_ki": th.ki}
    if d.process is not None:
        result.update(gain=d.process.gain, dead_time=d.process.dead_time,
                      time_constant=d.process.time_constant,
                      inflection_time=d.process.inflection_time)
    if d.targets is not None:
        result["targets"] = d.targets
    if out is not None:
        write_pi(out, d, **{k: v for k, v in result.items() if k not in ("kp", "ki", "method")})
        result["out"] = str(out)

    def lines() -> list[str]:
        out = [f"PI ({method}) for {source}:",
               f"  kp = {d.kp:.6g} V/m, ki = {d.ki:.6g} V/(m s), Ti = {d.integral_time:.4g} s"]
        if d.process is not None:
            p = d.process
            out.append(f"  process reaction: K = {p.gain:.4g} m/V, L = {p.dead_time * 1e3:.4g} ms, "
                       f"T = {p.time_constant * 1e3:.4g} ms")
        if d.step is not None:
            out.append(f"  closed-loop step ({discretisation}, Ts = {sample_time:g} s): rise "
                       f"{d.step.rise_time:.4g} s, settling {d.step.settling_time:.4g} s, "
                       f"overshoot {d.step.overshoot_percent:.3g} %")
        else:
            out.append("  warning: the discrete closed loop with these gains is unstable")
        out.append(f"  thesis Eq. (3.7) in SI: kp = {th.kp:.4g} V/m, ki = {th.ki:.4g} V/(m s)")
        if "out" in result:
            out.append(f"  PI file: {result['out']}")
        return out

    emit(result, as_json=as_json, lines=lines)


@control_app.command("zpetc")
def zpetc_command(
    num: str | None = typer.Option(None, "--num", help="Closed-loop numerator b0,b1,... in "
                                   "ascending powers of z^-1 (leading zeros = delay). Default: "
                                   "the stage's PI loop."),
    den: str | None = typer.Option(None, "--den", help="Closed-loop denominator 1,a1,... in "
                                   "ascending powers of z^-1."),
    ts: float = renamed(1e-4, "--sample-time-s", "--ts", help="Sample time, s."),
    zero_radius: float = typer.Option(1.0, "--zero-radius", help="Zeros with |z| >= R are "
                                      "unacceptable (not cancelled); 1 = Tomizuka's rule."),
    minus_one_margin: float = typer.Option(0.0, "--minus-one-margin", help="Zeros closer than "
                                           "this to z = -1 are unacceptable too (0: off)."),
    model: Path | None = typer.Option(None, "--model", help="Plant model file (JSON, kind "
                                      "transfer_function, with its delay) whose PI loop the "
                                      "ZPETC inverts; default identified on the virtual stage."),
    kp: float | None = renamed(None, "--kp-v-per-m", "--kp", help="PI proportional gain of "
                                    "the loop, V/m (with --ki-v-per-m-s; default the spec PI "
                                    "of the plant)."),
    ki: float | None = renamed(None, "--ki-v-per-m-s", "--ki", help="PI integral gain of the "
                                "loop, V/(m s)."),
    pi_file: Path | None = renamed(None, "--pi-file", "--pi", help="PI gains of the loop from "
                                   "this file "
                                        "(`piezostage control pi --out`)."),
    discretisation: str = _DISC,
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the Bode plots of ZPETC, closed "
                                     "loop and product (Fig. 3.20) to this .png/.svg/.pdf."),
    design_from: str = _DESIGN_FROM,
    design_seed: int = _DESIGN_SEED,
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Design a ZPETC filter G_zpetc(z) = z^p num(z^-1)/den(z^-1) for a discrete closed loop.

    The loop defaults to the spec PI loop of the plant identified on the virtual stage.
    """
    from ..control import closed_loop, design_pi, discretize_pi, zpetc
    from ..stage import VirtualStage, load_stage_parameters

    if (num is None) != (den is None):
        raise ParameterError("--num" if num is None else "--den", None, "both --num and --den")
    if num is not None and (model is not None or kp is not None or ki is not None
                            or pi_file is not None):
        raise ParameterError("--num", num, "either --num/--den (a closed loop) or --model and "
                             "the PI (--kp-v-per-m/--ki-v-per-m-s, --pi-file), not both")
    _choice("--discretisation", discretisation, "DISCRETISATIONS")
    if num is None:
        check_positive("--sample-time-s", ts, unit="s")
        with api_flags(kp="--kp-v-per-m", ki="--ki-v-per-m-s",
                       **{"kp, ki": "--kp-v-per-m/--ki-v-per-m-s"}):
            given = _given_pi(kp, ki, None)
        if pi_file is not None:
            if given is not None:
                raise ParameterError("--pi-file", str(pi_file),
                                     "either --pi-file or --kp-v-per-m/--ki-v-per-m-s")
            given = read_pi_file(pi_file)
        stage = VirtualStage(load_stage_parameters(config))
        plant, psource = _plant(model, None, None, stage, design_from=design_from,
                                design_seed=design_seed)
        delay, plant = _delay_and_tf(plant)
        design = given if given is not None else design_pi(
            plant, "spec", sample_time=ts, discretisation=discretisation, delay=delay)
        b, a = closed_loop(plant, discretize_pi(design.kp, design.ki, sample_time=ts,
                                                method=discretisation), delay=delay)
        kind = {"spec": "spec PI", "manual": "PI"}.get(design.method, f"{design.method} PI")
        source = (f"{kind} loop (kp = {design.kp:.4g} V/m, ki = {design.ki:.4g} V/(m s)) of "
                  f"{psource}" + (f", delay {delay:g} s" if delay else ""))
    else:
        b, a = np.array(_floats(num, "--num")), np.array(_floats(den, "--den"))
        source = "--num/--den"
        if a[0] == 0:
            raise ParameterError("--den", den, "den[0] != 0 (a causal loop)")
    with api_flags(num="--num", den="--den", zero_radius="--zero-radius",
                   sample_time="--sample-time-s", minus_one_margin="--minus-one-margin"):
        f = zpetc(b, a, sample_time=ts, zero_radius=zero_radius, minus_one_margin=minus_one_margin)
    freq = np.logspace(-2, np.log10(0.5 / ts), 400)[:-1]
    prod = f.frequency_response(freq) * f.loop_response(freq)
    result = {
        "num": f.num, "den": f.den, "preview_steps": f.preview_steps, "delay": f.delay,
        "unacceptable_zeros": [[z.real, z.imag] for z in f.unacceptable_zeros],
        "cancelled_zeros": [[z.real, z.imag] for z in f.cancelled_zeros],
        "sample_time": ts, "loop_source": source,
        "design_from": "user model" if num is not None or model is not None else design_from,
        "max_phase_error": float(np.max(np.abs(np.angle(prod)))),
        "dc_gain": float(np.real(np.sum(f.num) / np.sum(f.den)
                                 * np.sum(f.loop_num) / np.sum(f.loop_den))),
    }
    if plot is not None:
        from ..plotting import plot_zpetc_bode, save_figure

        result["plot"] = str(save_figure(plot_zpetc_bode(f), plot))

    def lines() -> list[str]:
        out = [f"ZPETC for {source}, Ts = {ts:g} s:",
               f"  G_zpetc(z) = z^{f.preview_steps} num(z^-1) / den(z^-1)",
               "  num = [" + ", ".join(f"{c:.6g}" for c in f.num) + "]",
               "  den = [" + ", ".join(f"{c:.6g}" for c in f.den) + "]",
               f"  unacceptable zeros: {len(f.unacceptable_zeros)}"
               + "".join(f"  {z:.5g}" for z in f.unacceptable_zeros),
               f"  max |phase| of G_zpetc G_cl up to Nyquist: {result['max_phase_error']:.2e} rad,"
               f" DC gain {result['dc_gain']:.12g}"]
        if plot is not None:
            out.append(f"  Bode plots: {result['plot']}")
        return out

    emit(result, as_json=as_json, lines=lines)


# the flags of the TrackingOptions fields and of the design's own checks (errors name the flag)
_OPTION_FLAGS = {
    "pi_method": "--pi", "discretisation": "--discretisation", "method": "--discretisation",
    "anti_windup": "--anti-windup", "notch_frequencies": "--notch-hz", "notch_auto": "--notch-auto",
    "notch_damping": "--notch-damping", "notch_depth": "--notch-depth",
    "notch frequency": "--notch-hz", "notch damping": "--notch-damping",
    "notch depth": "--notch-depth", "zero_radius": "--zero-radius",
    "feedforward_structure": "--ff-structure", "shaper": "--shaper",
    "shaper_phase": "--shaper-phase",
    "design_from": "--design-from", "design_seed": "--design-seed", "kp, ki": "--kp-v-per-m/--ki-v-per-m-s",
    "kp": "--kp-v-per-m", "ki": "--ki-v-per-m-s",
}


def tracking_options(*, pi_method="spec", kp=None, ki=None, pi_file=None,
                     discretisation="tustin", anti_windup="back-calculation", notch_hz=None,
                     notch_damping=0.7, notch_depth=0.12, zero_radius=1.0,
                     design_from="identified", design_seed=0, notch_auto=False, shaper="auto",
                     ff_structure="auto", shaper_phase="centroid", **_models):
    """Build the :class:`~piezostage.control.TrackingOptions` of the design options, once.

    The options are :data:`DESIGN_OPTIONS`; errors name the flag.
    """
    from ..control import TrackingOptions

    with api_flags(**_OPTION_FLAGS):
        pi = _given_pi(kp, ki, pi_file)
        return TrackingOptions(pi=pi, pi_method=pi_method, discretisation=discretisation,
                               anti_windup=anti_windup, notch_frequencies=tuple(notch_hz or ()),
                               notch_auto=notch_auto, notch_damping=notch_damping,
                               notch_depth=notch_depth, zero_radius=zero_radius,
                               feedforward_structure=ff_structure, shaper=shaper,
                               shaper_phase=shaper_phase, design_from=design_from, design_seed=design_seed)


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


_P = plant_options()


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
    import control as ct

    from ..identification import BoucWenModel, PlantModel, load_model

    m = load_model(plant)
    if not isinstance(m, ct.TransferFunction):
        raise ParameterError("--plant", str(plant), "a model file of kind transfer_function")
    hyst = None
    if plant_hysteresis is not None:
        hyst = load_model(plant_hysteresis)
        if not isinstance(hyst, BoucWenModel):
            raise ParameterError("--plant-hysteresis", str(plant_hysteresis),
                                 "a model file of kind bouc_wen")
    with api_flags(**{"plant": "--plant", "plant DC gain": "--plant", "plant delay": "--plant",
                      "hysteresis": "--plant-hysteresis"}):
        return VirtualStage.from_model(PlantModel.of(m, tf=_checked(m, "--plant")),
                                       hysteresis=hyst, params=params)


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


def _loop_plant(plant, plant_hysteresis) -> str:
    if plant is None:
        return "the virtual stage (twin)"
    return f"model file {plant}" + (f" with hysteresis {plant_hysteresis}"
                                    if plant_hysteresis is not None else " (linear)")


def _coefficients(design, controller) -> dict:
    """List every designed coefficient the controller runs with, SI.

    The C runtime's parameters: PI, notches, ZPETC num/den and preview, shaper taps,
    feedforward inverse.
    """
    from ..runtime import controller_params, params_fields

    fields = params_fields(controller_params(design, controller))
    fields.pop("learned", None)  # not designed: --learned-in / --learned-out hold it
    return fields


def _metrics_dict(res) -> dict:
    return {"controller": res.controller, **res.metrics.as_dict()}


def _divergence_warning(res) -> str | None:
    """Warn when the loop did not follow.

    A limit cycle: the linear design is stable but saturation and the slew-rate limit are not
    in it.

    Judged after the first settling only: a reference that starts away from where the stage
    rests (a sine from 60 um) gives a start-up transient, which is no limit cycle. Settled means
    within 5 % of the reference's scale (its span, or its largest value for a constant one);
    after that the loop must keep its error below half that scale and its VAF above 90 %.
    """
    e = np.asarray(res.r - res.y_true, dtype=float)
    r = np.asarray(res.r, dtype=float)
    scale = max(float(r.max() - r.min()), float(np.max(np.abs(r))), 1e-12)
    inside = np.flatnonzero(np.abs(e) <= 0.05 * scale)
    if inside.size == 0:
        seen = (f"never came within 5 % ({0.05 * scale * 1e6:.2g} um) of the reference "
                f"(max error {float(np.max(np.abs(e))) * 1e6:.1f} um)")
    else:
        k = int(inside[0])
        rest, r_rest = e[k:], r[k:]
        var_r = float(np.var(r_rest))
        vaf = 100.0 * (1.0 - float(np.var(rest)) / var_r) if var_r > 0 else 100.0
        worst = float(np.max(np.abs(rest)))
        if worst <= 0.5 * scale and vaf >= 90.0:
            return None
        seen = (f"after settling at {float(res.t[k]):.3g} s its error still reached "
                f"{worst * 1e6:.1f} um (VAF {vaf:.1f} %)")
    return warn(f"{res.controller} did not track: it {seen}; check the plant model's "
                "units (y in m, u in V) and, if they are right, the gains, which are too high "
                "for the amplifier's range and slew rate (a limit cycle): lower "
                "--kp-v-per-m/--ki-v-per-m-s or use --pi spec")


# written out, not built from control.CONTROLLERS, so --help need not import python-control
# (tests/core/test_cli_startup.py checks it against CONTROLLERS)
_CONTROLLER_HELP = "Architecture: pi, pi+ff, pi+zpetc, pi+ff+zpetc (Fig. 3.22-3.25)."


def _shaper_line(sh) -> str:
    phase = " zero-phase" if sh.phase == "zero" else ""
    return (f"shaper: {sh.kind.upper()}{phase} at {sh.frequency:.2f} Hz, damping "
            f"{sh.damping:.3f}, "
            f"preview {sh.advance_steps} samples (PI+FF, PI+ZPETC, PI+FF+ZPETC)")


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
        design_from=_DESIGN_FROM,
        design_seed=_DESIGN_SEED,
    )


DESIGN_OPTIONS = design_options()
_D = DESIGN_OPTIONS
# the annotations of the design options (typer reads the type of each from them)
DESIGN_OPTION_TYPES = {
    "model": Path | None, "hysteresis_model": Path | None, "pi_method": str,
    "kp": float | None, "ki": float | None, "pi_file": Path | None, "discretisation": str, "anti_windup": str,
    "notch_hz": list[float] | None, "notch_auto": bool, "notch_damping": float,
    "notch_depth": float, "zero_radius": float, "shaper": str, "shaper_phase": str,
    "ff_structure": str,
    "design_from": str, "design_seed": int,
}


def with_design_options(fn):
    """Give a command every design option of ``track`` (defined once, in :data:`_D`).

    The options are added to the command's signature before its last two parameters
    (``--config``, ``--json``); the command receives them as one dict ``design_options``
    (the keyword arguments of :func:`tracking_design`).
    """
    sig = inspect.signature(fn, eval_str=True)
    own = [p for p in sig.parameters.values() if p.name != "design_options"]
    extra = [inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=_D[name],
                               annotation=t) for name, t in DESIGN_OPTION_TYPES.items()]

    @functools.wraps(fn)
    def wrapper(**kwargs):
        opts = {name: kwargs.pop(name) for name in DESIGN_OPTION_TYPES}
        return fn(**kwargs, design_options=opts)

    params = own[:-2] + extra + own[-2:]
    wrapper.__signature__ = sig.replace(parameters=params)
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    del wrapper.__wrapped__  # typer must see the new signature, not the wrapped one
    return wrapper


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
        ilc_plot=output_option(FIGURE, None, "--ilc-plot", help="ILC: write the iteration curve (error "
                              "per trial beside the noise floor) to this .png/.svg/.pdf."),
    )


def _save_ilc_plot(ilcs, path):
    from ..plotting import plot_ilc, save_figure

    return str(save_figure(plot_ilc(ilcs), path))


_L = _learning_options()
_SINE_OFFSET = typer.Option(None, "--sine-offset-um", help="Centre of the sine, um (default 75: "
                            "0-150 um, the thesis's; 76.68 centres it in the band a full-range "
                            "1 Hz sine reaches on the built-in stage, docs/control.md).")


def _check_learning(learning: str, feedback: str = "design",
                    gain_schedule: str = "constant") -> bool:
    from ..control import ILC_FEEDBACK, ILC_GAIN_SCHEDULES

    if learning not in _LEARNING:
        raise ParameterError("--learning", learning, "one of: " + ", ".join(_LEARNING))
    for flag, value, valid in (("--ilc-feedback", feedback, ILC_FEEDBACK),
                               ("--ilc-gain-schedule", gain_schedule, ILC_GAIN_SCHEDULES)):
        if value not in valid:
            raise ParameterError(flag, value, "one of: " + ", ".join(valid))
    return learning == "ilc"


def _run_ilc(sig, controller, *, design, stage, seed, iterations, gain, cutoff, order,
             stop_factor, initial=None, progress=None, feedback="design",
             gain_schedule="constant"):
    flags = {"iterations": "--iterations", "gain": "--ilc-gain",
             "cutoff_frequency": "--ilc-cutoff-hz", "filter_order": "--ilc-filter-order",
             "stop_factor": "--ilc-stop-factor", "feedback": "--ilc-feedback",
             "gain_schedule": "--ilc-gain-schedule"}
    try:
        from ..control import learn_ilc

        return learn_ilc(sig, controller, design=design, stage=stage, iterations=iterations,
                         gain=gain, cutoff_frequency=cutoff, filter_order=order,
                         stop_factor=stop_factor, seed=seed, initial=initial,
                         progress=progress, feedback=feedback, gain_schedule=gain_schedule)
    except ParameterError as exc:
        if exc.name in flags:
            raise ParameterError(flags[exc.name], exc.value, exc.valid) from None
        raise


def _iterations_list(ilc) -> list[dict]:
    return [it.as_dict() for it in ilc.iterations]


def _ilc_lines(ilc) -> list[str]:
    out = [f"  ILC: {len(ilc.iterations)} trial(s), {ilc.gain_schedule} gain {ilc.gain:g}, "
           f"{ilc.feedback} feedback, Q cut-off "
           f"{ilc.cutoff_frequency:g} Hz; stopped: {ilc.stop_reason}; best trial "
           f"{ilc.best_trial}",
           f"  noise: {ilc.noise_rms * 1e9:.0f} nm RMS (estimated from the error); in-band floor "
           f"{ilc.inband_noise_floor * 1e9:.1f} nm measured, {ilc.white_noise_floor * 1e9:.1f} "
           "nm from white noise alone",
           f"  {'trial':>7}{'VAF %':>10}{'RMS nm':>9}{'true RMS nm':>13}{'in-band nm':>12}"]
    for it in ilc.iterations:
        out.append(f"  {it.trial:>7}{it.vaf_percent:>10.4f}{it.rms_error * 1e9:>9.0f}"
                   f"{it.rms_error_true * 1e9:>13.0f}{it.inband_error * 1e9:>12.1f}")
    return out


@app.command("track")
@with_design_options
def track_command(
    controller: str = typer.Option("pi+ff+zpetc", "--controller", help=_CONTROLLER_HELP),
    reference: str = typer.Option("staircase", "--reference", help="staircase (0-120 um, 30 um "
                                  "steps, 1 s each), sine (1 Hz, 0-150 um), or a file with "
                                  "columns t [s], r [m] (.csv) or a record with r."),
    duration: float | None = renamed(None, "--duration-s", "--duration", help="Length, s "
                                     "(staircase: 9 s, scales the dwell; sine: 5 s)."),
    sine_offset_um: float | None = _SINE_OFFSET,
    seed: int = seed_option(),
    out: Path | None = output_option(RECORD, None, "--out", help="Write t [s], u [V], y [m, measured], "
                                    "r [m], u_ff [V, feedforward voltage] and r_loop [m, the "
                                    "loop's reference after shaper, ZPETC and learned "
                                    "feedforward] to this .csv/.mat (atomically)."),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the tracking and error figure "
                                     "to this .png/.svg/.pdf."),
    zoom: str | None = typer.Option(None, "--zoom-s", help="Time window of the figure, "
                                    "'t0,t1' in s (Fig. 3.27: 3.98,4.2)."),
    learning: str = _L["learning"],
    iterations: int = _L["iterations"],
    ilc_gain: float = _L["ilc_gain"],
    ilc_cutoff_hz: float = _L["ilc_cutoff_hz"],
    ilc_filter_order: int = _L["ilc_filter_order"],
    ilc_stop_factor: float = _L["ilc_stop_factor"],
    ilc_feedback: str = _L["ilc_feedback"],
    ilc_gain_schedule: str = _L["ilc_gain_schedule"],
    ilc_plot: Path | None = _L["ilc_plot"],
    learned_out: Path | None = output_option(MODEL, None, "--learned-out", help="ILC: write the "
                                            "learned feedforward (JSON: design, reference, "
                                            "sample time, signal in m) to this file "
                                            "(atomically)."),
    learned_in: Path | None = typer.Option(None, "--learned-in", help="Add a learned "
                                           "feedforward from this file (--learned-out) to the "
                                           "loop reference; with --learning ilc, start from "
                                           "it."),
    plant: Path | None = _P["plant"],
    plant_hysteresis: Path | None = _P["plant_hysteresis"],
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
    design_options: dict | None = None,
) -> None:
    """Track a reference in closed loop on the virtual stage at 10 kHz (thesis 3.7).

    Optionally with iterative learning control over repeated trials (--learning ilc).
    """
    from ..control import CONTROLLERS, read_learned, track, write_learned
    from ..data import Record, write_record

    if controller not in CONTROLLERS:
        raise ParameterError("--controller", controller, "one of: " + ", ".join(CONTROLLERS))
    use_ilc = _check_learning(learning, ilc_feedback, ilc_gain_schedule)
    if learned_out is not None and not use_ilc:
        raise ParameterError("--learned-out", str(learned_out), "only with --learning ilc")
    if ilc_plot is not None and not use_ilc:
        raise ParameterError("--ilc-plot", str(ilc_plot), "only with --learning ilc")
    window = _zoom(zoom)
    stage = loop_stage(config, plant, plant_hysteresis)
    sig = _reference(reference, duration, stage, sine_offset_um)
    initial = None
    if learned_in is not None:
        initial = read_learned(learned_in, length=len(sig),
                               sample_time=stage.params.sample_time).learned
    design = tracking_design(stage, **design_options)
    ilc = None
    if use_ilc:
        with progress_bar(f"learning {sig.name} ({controller})", total=iterations + 1) as upd:
            ilc = _run_ilc(sig, controller, design=design, stage=stage, seed=seed,
                           iterations=iterations, gain=ilc_gain, cutoff=ilc_cutoff_hz,
                           order=ilc_filter_order, stop_factor=ilc_stop_factor,
                           initial=initial, progress=upd, feedback=ilc_feedback,
                           gain_schedule=ilc_gain_schedule)
        res = ilc.final
    else:
        with progress_bar(f"tracking {sig.name} ({controller})", total=len(sig)) as update:
            res = track(sig, controller, design=design, stage=stage, seed=seed,
                        progress=update, learned=initial)
    result = {**_metrics_dict(res), "reference": sig.name, "duration": len(sig) *
              stage.params.sample_time, "seed": seed, **design.info(),
              "loop_plant": _loop_plant(plant, plant_hysteresis)}
    result["coefficients"] = _coefficients(design, controller)
    if learned_in is not None:
        result["learned_in"] = str(learned_in)
    if ilc is not None:
        result.update(ilc.info())
        result["trial_seed"] = res.seed  # the noise seed of the trial reported
        result["iterations"] = _iterations_list(ilc)
        if learned_out is not None:
            write_learned(learned_out, ilc, design=design, reference_name=sig.name)
            result["learned_out"] = str(learned_out)
        if ilc_plot is not None:
            result["ilc_plot"] = _save_ilc_plot([ilc], ilc_plot)
    _divergence_warning(res)  # printed now, and in --json under "warnings"
    if out is not None:
        meta = {"controller": controller, "reference": sig.name, "seed": seed,
                "kp": design.pi.kp, "ki": design.pi.ki}
        write_record(out, Record(t=res.t, u=res.u, y=res.y, r=res.r, meta=meta,
                                 u_ff=res.u_ff, r_loop=res.r_loop))
        result["out"] = str(out)
    if plot is not None:
        from ..plotting import plot_tracking, save_figure

        result["plot"] = str(save_figure(plot_tracking([res], zoom=window), plot))
    m = res.metrics

    def lines() -> list[str]:
        out_lines = [
            f"{controller} on {sig.name} ({result['duration']:g} s, seed {seed}"
            + (f", ILC trial {ilc.best_trial}" if ilc is not None else "") + "), "
            f"kp = {design.pi.kp:.4g} V/m, ki = {design.pi.ki:.4g} V/(m s)",
            f"  VAF {m.vaf_percent:.3f} %   RMS error {m.rms_error * 1e6:.3f} um   max error "
            f"{m.max_error * 1e6:.3f} um",
            f"  steady-state error {m.steady_state_error * 1e6:.3f} um   settling time "
            f"{m.settling_time * 1e3:.1f} ms   overshoot {m.overshoot_percent:.1f} %   ringing "
            f"{m.ringing_percent:.1f} %",
            f"  design from {design.design_from}: plant {design.plant_source}",
            f"  closed loop on {result['loop_plant']}",
            f"  feedforward: {design.hysteresis_source} ({design.feedforward_structure})",
        ]
        if design.shaper is not None:
            out_lines.append("  " + _shaper_line(design.shaper))
        if ilc is not None:
            out_lines += _ilc_lines(ilc)
            if learned_out is not None:
                out_lines.append(f"  learned feedforward: {learned_out}")
            if ilc_plot is not None:
                out_lines.append(f"  iteration curve: {result['ilc_plot']}")
        if learned_in is not None:
            out_lines.append(f"  learned feedforward added: {learned_in}")
        if out is not None:
            out_lines.append(f"  record: {out}")
        if plot is not None:
            out_lines.append(f"  figure: {result['plot']}")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


@app.command("compare")
@with_design_options
def compare_command(
    reference: str = typer.Option("staircase", "--reference", help="staircase, sine, or a "
                                  "t,r file (m)."),
    duration: float | None = renamed(None, "--duration-s", "--duration", help="Length, s."),
    sine_offset_um: float | None = _SINE_OFFSET,
    seed: int = seed_option(),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the tracking and error figure "
                                     "of the four runs to this .png/.svg/.pdf."),
    zoom: str | None = typer.Option(None, "--zoom-s", help="Time window of the figure, "
                                    "'t0,t1' in s (Fig. 3.27: 3.98,4.2)."),
    learning: str = _L["learning"],
    iterations: int = _L["iterations"],
    ilc_gain: float = _L["ilc_gain"],
    ilc_cutoff_hz: float = _L["ilc_cutoff_hz"],
    ilc_filter_order: int = _L["ilc_filter_order"],
    ilc_stop_factor: float = _L["ilc_stop_factor"],
    ilc_feedback: str = _L["ilc_feedback"],
    ilc_gain_schedule: str = _L["ilc_gain_schedule"],
    ilc_plot: Path | None = _L["ilc_plot"],
    plant: Path | None = _P["plant"],
    plant_hysteresis: Path | None = _P["plant_hysteresis"],
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
    design_options: dict | None = None,
) -> None:
    """Compare the four architectures on one reference, as Tables 3.3 / 3.4.

    Same seed for all; with --learning ilc, each after iterative learning (the best trial's
    figures).
    """
    from ..control import CONTROLLERS, track

    use_ilc = _check_learning(learning, ilc_feedback, ilc_gain_schedule)
    if ilc_plot is not None and not use_ilc:
        raise ParameterError("--ilc-plot", str(ilc_plot), "only with --learning ilc")
    window = _zoom(zoom)
    stage = loop_stage(config, plant, plant_hysteresis)
    sig = _reference(reference, duration, stage, sine_offset_um)
    design = tracking_design(stage, **design_options)
    runs, ilcs = [], []
    if use_ilc:
        with progress_bar(f"learning on {sig.name}", total=4 * (iterations + 1)) as update:
            for i, c in enumerate(CONTROLLERS):
                ilcs.append(_run_ilc(
                    sig, c, design=design, stage=stage, seed=seed, iterations=iterations,
                    gain=ilc_gain, cutoff=ilc_cutoff_hz, order=ilc_filter_order,
                    stop_factor=ilc_stop_factor, feedback=ilc_feedback,
                    gain_schedule=ilc_gain_schedule,
                    progress=lambda done, tot, i=i: update(i * tot + done, 4 * tot)))
        runs = [x.final for x in ilcs]
    else:
        with progress_bar(f"comparing on {sig.name}", total=4 * len(sig)) as update:
            for i, c in enumerate(CONTROLLERS):
                runs.append(track(sig, c, design=design, stage=stage, seed=seed,
                                  progress=lambda done, tot, i=i: update(i * tot + done,
                                                                         4 * tot)))
    rows = [_metrics_dict(r) for r in runs]
    for row, x in zip(rows, ilcs, strict=False):
        row.update(x.info(), trial_seed=x.final.seed, iterations=_iterations_list(x))
    result = {"reference": sig.name, "seed": seed, "rows": rows, **design.info(),
              "loop_plant": _loop_plant(plant, plant_hysteresis)}
    if use_ilc:
        result.update(learning="ilc", ilc_gain=ilc_gain, ilc_cutoff_frequency=ilc_cutoff_hz)
        if ilc_plot is not None:
            result["ilc_plot"] = _save_ilc_plot(ilcs, ilc_plot)
    for r in runs:
        _divergence_warning(r)  # printed now, and in --json under "warnings"
    if plot is not None:
        from ..plotting import plot_tracking, save_figure

        result["plot"] = str(save_figure(plot_tracking(runs, zoom=window), plot))

    def lines() -> list[str]:
        out = [f"{sig.name}, seed {seed}: kp = {design.pi.kp:.4g} V/m, ki = {design.pi.ki:.4g} "
               f"V/(m s) ({design.pi.method})"
               + (", after ILC (each architecture's best trial)" if use_ilc else ""),
               f"{'controller':<13}{'VAF %':>9}{'RMS um':>9}{'max um':>9}{'SSE um':>9}"
               f"{'settle ms':>11}{'overshoot %':>13}{'ringing %':>11}"]
        for r in runs:
            m = r.metrics
            out.append(f"{r.controller:<13}{m.vaf_percent:>9.3f}{m.rms_error * 1e6:>9.3f}"
                       f"{m.max_error * 1e6:>9.2f}{m.steady_state_error * 1e6:>9.3f}"
                       f"{m.settling_time * 1e3:>11.1f}{m.overshoot_percent:>13.1f}"
                       f"{m.ringing_percent:>11.1f}")
        out.append(f"design from {design.design_from}: plant {design.plant_source}")
        out.append(f"closed loop on {result['loop_plant']}")
        out.append(f"feedforward: {design.hysteresis_source} ({design.feedforward_structure})")
        if design.shaper is not None:
            out.append(_shaper_line(design.shaper))
        for x in ilcs:
            out.append(f"ILC {x.controller}: {len(x.iterations)} trial(s), best {x.best_trial}, "
                       f"stopped: {x.stop_reason}; true RMS per trial [nm]: "
                       + " ".join(f"{it.rms_error_true * 1e9:.0f}" for it in x.iterations))
        if plot is not None:
            out.append(f"figure: {result['plot']}")
        return out

    emit(result, as_json=as_json, lines=lines)

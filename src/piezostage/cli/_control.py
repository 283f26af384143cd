"""``piezostage control pi|zpetc``, ``piezostage track`` and ``piezostage compare``.

PI design, ZPETC design and closed-loop tracking on the virtual stage (thesis 3.5-3.7). SI
units.
"""

from __future__ import annotations

from pathlib import Path

import typer

from .._errors import ParameterError
from .._validate import check_positive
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
from ._design_inputs import (
    _CONTROLLER_HELP,
    _DESIGN_FROM,
    _DESIGN_SEED,
    SINE_OFFSET_OPTION,
    _choice,
    _delay_and_tf,
    _floats,
    _given_pi,
    _plant,
    _reference,
    _source_kind,
    _step_dict,
    _zoom,
    learning_request,
    loop_stage,
    read_pi_file,
    tracking_design,
    with_design_options,
    with_learning_options,
    with_plant_options,
)
from ._main import app

__all__ = ["control_app"]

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
    import numpy as np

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


def _settled_score(sig):
    """Give the divergence check's score, fed block by block by a run that keeps no y_true."""
    from ..metrics import SettledScore

    r = sig.values
    return SettledScore(r, band=0.05 * _reference_scale(r))


def _reference_scale(r) -> float:
    hi, lo = float(r.max()), float(r.min())
    return max(hi - lo, abs(hi), abs(lo), 1e-12)  # max |r| without an |r| array


def _divergence_warning(res, settled=None) -> str | None:
    """Warn when the loop did not follow.

    A limit cycle: the linear design is stable but saturation and the slew-rate limit are not
    in it.

    Judged after the first settling only: a reference that starts away from where the stage
    rests (a sine from 60 um) gives a start-up transient, which is no limit cycle. Settled means
    within 5 % of the reference's scale (its span, or its largest value for a constant one);
    after that the loop must keep its error below half that scale and its VAF above 90 %.
    """
    import numpy as np

    from ..metrics import settled_error

    r = np.asarray(res.r, dtype=float)
    scale = _reference_scale(r)
    # compiled passes, no record-long temporaries (they cost page faults in a fresh process);
    # `settled` (a SettledScore) was fed the true position by a run that did not keep it
    fig = (settled.result() if settled is not None
           else settled_error(r, res.y_true, band=0.05 * scale))
    if fig.index < 0:
        seen = (f"never came within 5 % ({0.05 * scale * 1e6:.2g} um) of the reference "
                f"(max error {fig.max_error * 1e6:.1f} um)")
    else:
        if fig.max_error <= 0.5 * scale and fig.vaf_percent >= 90.0:
            return None
        seen = (f"after settling at {float(res.t[fig.index]):.3g} s its error still reached "
                f"{fig.max_error * 1e6:.1f} um (VAF {fig.vaf_percent:.1f} %)")
    return warn(f"{res.controller} did not track: it {seen}; check the plant model's "
                "units (y in m, u in V) and, if they are right, the gains, which are too high "
                "for the amplifier's range and slew rate (a limit cycle): lower "
                "--kp-v-per-m/--ki-v-per-m-s or use --pi spec")


# written out, not built from control.CONTROLLERS, so --help need not import python-control
# (tests/core/test_cli_startup.py checks it against CONTROLLERS)
def _shaper_line(sh) -> str:
    phase = " zero-phase" if sh.phase == "zero" else ""
    return (f"shaper: {sh.kind.upper()}{phase} at {sh.frequency:.2f} Hz, damping "
            f"{sh.damping:.3f}, preview {sh.advance_steps} samples (PI+FF, PI+ZPETC, PI+FF+ZPETC)")


def _save_ilc_plot(ilcs, path):
    from ..plotting import plot_ilc, save_figure

    return str(save_figure(plot_ilc(ilcs), path))


def _iterations_list(ilc) -> list[dict]:
    return [it.as_dict() for it in ilc.iterations]


def _ilc_lines(ilc) -> list[str]:
    law = ("gradient law" + (f" (hold {ilc.hold * 1e3:g} ms)" if ilc.hold > 0 else "")
           if ilc.law == "gradient" else "inverse law")
    sched = (f"{ilc.gain_schedule} gain {ilc.gain:g}" + (f" from trial {ilc.harmonic_start}"
             if ilc.harmonic_start > 1 else ""))
    out = [f"  ILC: {len(ilc.iterations)} trial(s), {law}, {sched}, "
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


def _track_result(res, *, controller, sig, seed, stage, design, plant_options, ilc=None,
                  learned_in=None) -> dict:
    """Assemble the JSON of ``track``: the run's figures, its design and every coefficient."""
    result = {**_metrics_dict(res), "reference": sig.name, "duration": len(sig) *
              stage.params.sample_time, "seed": seed, **design.info(),
              "loop_plant": _loop_plant(**plant_options),
              "coefficients": _coefficients(design, controller)}
    if learned_in is not None:
        result["learned_in"] = str(learned_in)
    if ilc is not None:
        result.update(ilc.info())
        result["trial_seed"] = res.seed  # the noise seed of the trial reported
        result["iterations"] = _iterations_list(ilc)
    return result


def _track_lines(res, result, *, design, ilc) -> list[str]:
    """Write the text of ``track``: figures, where the design came from, the files written."""
    m = res.metrics
    out = [
        f"{res.controller} on {result['reference']} ({result['duration']:g} s, seed "
        f"{result['seed']}" + (f", ILC trial {ilc.best_trial}" if ilc is not None else "") + "), "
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
        out.append("  " + _shaper_line(design.shaper))
    if ilc is not None:
        out += _ilc_lines(ilc)
    for key, label in (("learned_out", "learned feedforward"), ("ilc_plot", "iteration curve"),
                       ("learned_in", "learned feedforward added"), ("out", "record"),
                       ("plot", "figure")):
        if key in result:
            out.append(f"  {label}: {result[key]}")
    return out


@app.command("track")
@with_design_options
@with_learning_options
@with_plant_options
def track_command(
    controller: str = typer.Option("pi+ff+zpetc", "--controller", help=_CONTROLLER_HELP),
    reference: str = typer.Option("staircase", "--reference", help="staircase (0-120 um, 30 um "
                                  "steps, 1 s each), sine (1 Hz, 0-150 um), or a file with "
                                  "columns t [s], r [m] (.csv) or a record with r."),
    duration: float | None = renamed(None, "--duration-s", "--duration", help="Length, s "
                                     "(staircase: 9 s, scales the dwell; sine: 5 s)."),
    sine_offset_um: float | None = SINE_OFFSET_OPTION,
    seed: int = seed_option(),
    out: Path | None = output_option(RECORD, None, "--out", help="Write t [s], u [V], y [m, measured], "
                                    "r [m], u_ff [V, feedforward voltage] and r_loop [m, the "
                                    "loop's reference after shaper, ZPETC and learned "
                                    "feedforward] to this .csv/.mat (atomically)."),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the tracking and error figure "
                                     "to this .png/.svg/.pdf."),
    zoom: str | None = typer.Option(None, "--zoom-s", help="Time window of the figure, "
                                    "'t0,t1' in s (Fig. 3.27: 3.98,4.2)."),
    learned_out: Path | None = output_option(MODEL, None, "--learned-out", help="ILC: write the "
                                            "learned feedforward (JSON: design, reference, "
                                            "sample time, signal in m) to this file "
                                            "(atomically)."),
    learned_in: Path | None = typer.Option(None, "--learned-in", help="Add a learned "
                                           "feedforward from this file (--learned-out) to the "
                                           "loop reference; with --learning ilc, start from "
                                           "it."),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
    design_options: dict | None = None,
    learning_options: dict | None = None,
    plant_options: dict | None = None,
) -> None:
    """Track a reference in closed loop on the virtual stage at 10 kHz (thesis 3.7).

    Optionally with iterative learning control over repeated trials (--learning ilc).
    """
    from ..control import CONTROLLERS, read_learned, track, write_learned
    from ..data import Record, write_record

    if controller not in CONTROLLERS:
        raise ParameterError("--controller", controller, "one of: " + ", ".join(CONTROLLERS))
    learn = learning_request(learning_options)
    if learned_out is not None and learn is None:
        raise ParameterError("--learned-out", str(learned_out), "only with --learning ilc")
    window = _zoom(zoom)
    stage = loop_stage(config, **plant_options)
    sig = _reference(reference, duration, stage, sine_offset_um)
    initial = None
    if learned_in is not None:
        initial = read_learned(learned_in, length=len(sig),
                               sample_time=stage.params.sample_time).learned
    design = tracking_design(stage, **design_options)
    ilc = None
    settled = None
    if learn is not None:
        with progress_bar(f"learning {sig.name} ({controller})",
                          total=learn.iterations + 1) as update:
            ilc = learn.run(sig, controller, design=design, stage=stage, seed=seed,
                            initial=initial, progress=update)
        res = ilc.final
    else:
        with progress_bar(f"tracking {sig.name} ({controller})", total=len(sig)) as update:
            # without --out and --plot only the positions and the figures are read: the
            # loop then stores no u, u_command, r_loop (same run, same figures)
            settled = _settled_score(sig) if out is None and plot is None else None
            res = track(sig, controller, design=design, stage=stage, seed=seed,
                        progress=update, learned=initial,
                        outputs_only=settled is not None,
                        y_true_sink=None if settled is None else settled.add)
    result = _track_result(res, controller=controller, sig=sig, seed=seed, stage=stage,
                           design=design, plant_options=plant_options, ilc=ilc,
                           learned_in=learned_in)
    if learned_out is not None:
        write_learned(learned_out, ilc, design=design, reference_name=sig.name)
        result["learned_out"] = str(learned_out)
    if ilc is not None and learn.plot is not None:
        result["ilc_plot"] = _save_ilc_plot([ilc], learn.plot)
    _divergence_warning(res, settled)  # printed now, and in --json under "warnings"
    if out is not None:
        meta = {"controller": controller, "reference": sig.name, "seed": seed,
                "kp": design.pi.kp, "ki": design.pi.ki}
        write_record(out, Record(t=res.t, u=res.u, y=res.y, r=res.r, meta=meta,
                                 u_ff=res.u_ff, r_loop=res.r_loop))
        result["out"] = str(out)
    if plot is not None:
        from ..plotting import plot_tracking, save_figure

        result["plot"] = str(save_figure(plot_tracking([res], zoom=window), plot))
    emit(result, as_json=as_json, lines=lambda: _track_lines(res, result, design=design, ilc=ilc))


def _compare_lines(runs, ilcs, result, *, design) -> list[str]:
    """Write the text of ``compare``: Table 3.3 / 3.4 rows, where the design came from."""
    out = [f"{result['reference']}, seed {result['seed']}: kp = {design.pi.kp:.4g} V/m, ki = "
           f"{design.pi.ki:.4g} V/(m s) ({design.pi.method})"
           + (", after ILC (each architecture's best trial)" if ilcs else ""),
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
    if "plot" in result:
        out.append(f"figure: {result['plot']}")
    return out


@app.command("compare")
@with_design_options
@with_learning_options
@with_plant_options
def compare_command(
    reference: str = typer.Option("staircase", "--reference", help="staircase, sine, or a "
                                  "t,r file (m)."),
    duration: float | None = renamed(None, "--duration-s", "--duration", help="Length, s."),
    sine_offset_um: float | None = SINE_OFFSET_OPTION,
    seed: int = seed_option(),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the tracking and error figure "
                                     "of the four runs to this .png/.svg/.pdf."),
    zoom: str | None = typer.Option(None, "--zoom-s", help="Time window of the figure, "
                                    "'t0,t1' in s (Fig. 3.27: 3.98,4.2)."),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
    design_options: dict | None = None,
    learning_options: dict | None = None,
    plant_options: dict | None = None,
) -> None:
    """Compare the four architectures on one reference, as Tables 3.3 / 3.4.

    Same seed for all; with --learning ilc, each after iterative learning (the best trial's
    figures).
    """
    from ..control import CONTROLLERS, track

    learn = learning_request(learning_options)
    window = _zoom(zoom)
    stage = loop_stage(config, **plant_options)
    sig = _reference(reference, duration, stage, sine_offset_um)
    design = tracking_design(stage, **design_options)
    runs, ilcs, settled = [], [], []
    if learn is not None:
        with progress_bar(f"learning on {sig.name}", total=4 * (learn.iterations + 1)) as update:
            for i, c in enumerate(CONTROLLERS):
                ilcs.append(learn.run(
                    sig, c, design=design, stage=stage, seed=seed,
                    progress=lambda done, tot, i=i: update(i * tot + done, 4 * tot)))
        runs = [x.final for x in ilcs]
    else:
        with progress_bar(f"comparing on {sig.name}", total=4 * len(sig)) as update:
            for i, c in enumerate(CONTROLLERS):
                settled.append(_settled_score(sig) if plot is None else None)
                runs.append(track(sig, c, design=design, stage=stage, seed=seed,
                                  progress=lambda done, tot, i=i: update(i * tot + done,
                                                                         4 * tot),
                                  outputs_only=settled[-1] is not None,
                                  y_true_sink=None if settled[-1] is None
                                  else settled[-1].add))
    rows = [_metrics_dict(r) for r in runs]
    for row, x in zip(rows, ilcs, strict=False):
        row.update(x.info(), trial_seed=x.final.seed, iterations=_iterations_list(x))
    result = {"reference": sig.name, "seed": seed, "rows": rows, **design.info(),
              "loop_plant": _loop_plant(**plant_options)}
    if learn is not None:
        result.update(learning="ilc", ilc_gain=learn.gain,
                      ilc_cutoff_frequency=learn.cutoff_frequency, ilc_law=learn.law)
        if learn.plot is not None:
            result["ilc_plot"] = _save_ilc_plot(ilcs, learn.plot)
    for r, score in zip(runs, settled or [None] * len(runs), strict=True):
        _divergence_warning(r, score)  # printed now, and in --json under "warnings"
    if plot is not None:
        from ..plotting import plot_tracking, save_figure

        result["plot"] = str(save_figure(plot_tracking(runs, zoom=window), plot))
    emit(result, as_json=as_json, lines=lambda: _compare_lines(runs, ilcs, result, design=design))

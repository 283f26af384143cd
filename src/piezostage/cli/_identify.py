"""``piezostage identify ...``: FRF, transfer-function fit, Bouc-Wen identification, model
validation and the inverse feedforward check (thesis 3.2-3.4)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import typer

from .._atomic import atomic_write_text
from .._errors import ParameterError
from ._common import (
    FIGURE,
    JSON_OPTION,
    MODEL,
    TABLE,
    api_flags,
    emit,
    output_option,
    progress_bar,
    seed_option,
)
from ._main import app

__all__ = ["identify_app"]

identify_app = typer.Typer(
    help="Identify models from a record (t [s], u [V], y [m] in CSV or MAT, from the virtual "
    "stage or a rig): FRF, transfer functions, Bouc-Wen hysteresis; validate them.",
    no_args_is_help=True,
)
app.add_typer(identify_app, name="identify")

_DATA = typer.Option(..., "--data", help="Record file (.csv or .mat) with t [s], u [V], y [m].")
_JSON = JSON_OPTION
_FMIN = typer.Option(None, "--f-min-hz", help="Lowest frequency used, Hz (default: where the "
                     "input's excitation starts).")
_FMAX = typer.Option(None, "--f-max-hz", help="Highest frequency used, Hz (below Nyquist; "
                     "default: where the input's excitation ends).")
_METHOD = typer.Option("fft", "--method", help="FRF estimator: fft (full-point FFT, as the "
                       "thesis) or h1 (Welch-averaged H1 with coherence).")
_PLOT = output_option(FIGURE, None, "--plot", help="Also save a figure (.png, .svg, .pdf).")


@contextlib.contextmanager
def _flags(**names: str):
    """Report a ParameterError of the API under the CLI flag the user wrote."""
    with api_flags(**names):
        yield


_FRF_FLAGS = dict(f_min="--f-min-hz", f_max="--f-max-hz", method="--method",
                  detrend="--detrend", resolution="--resolution-hz")


def _frf(data: Path, method: str, f_min, f_max, detrend: str, resolution):
    from ..data import read_record
    from ..identification import estimate_frf

    rec = read_record(data)
    with _flags(**_FRF_FLAGS):
        return rec, estimate_frf(rec, method=method, f_min=f_min, f_max=f_max,
                                 detrend=None if detrend == "none" else detrend,
                                 resolution=resolution)


@identify_app.command("frf")
def frf_command(
    data: Path = _DATA,
    method: str = _METHOD,
    f_min: float | None = _FMIN,
    f_max: float | None = _FMAX,
    detrend: str = typer.Option("constant", "--detrend", help="Removed from u and y first: "
                                "constant (the mean), linear or none."),
    resolution: float | None = typer.Option(None, "--resolution-hz", help="H1 segment "
                                            "resolution, Hz (default f-min / 4)."),
    out: Path | None = output_option(TABLE, None, "--out", help="CSV of frequency_hz, re, im, "
                                    "magnitude [m/V], phase_rad, coherence (atomic)."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
) -> None:
    """Frequency response u -> y (m/V) from a chirp or multisine record (Fig. 3.4)."""
    _, frf = _frf(data, method, f_min, f_max, detrend, resolution)
    if out is not None:
        buf = io.StringIO()
        buf.write(f"# piezostage FRF ({frf.method}) of {data}: u [V] -> y [m]\n")
        buf.write("frequency_hz,re,im,magnitude,phase_rad,coherence\n")
        np.savetxt(buf, np.column_stack([frf.frequency, frf.response.real, frf.response.imag,
                                         frf.magnitude, frf.phase, frf.coherence]),
                   fmt="%.10g", delimiter=",")
        atomic_write_text(out, buf.getvalue())
    if plot is not None:
        from ..plotting import plot_bode, save_figure

        save_figure(plot_bode(frf), plot)
    mag = frf.magnitude
    k_peak = int(np.argmax(mag))
    coh = frf.coherence
    result = {
        "method": frf.method, "points": len(frf), "f_min_hz": float(frf.frequency[0]),
        "f_max_hz": float(frf.frequency[-1]), "sample_time": frf.sample_time,
        "low_frequency_gain": float(mag[0]), "peak_gain": float(mag[k_peak]),
        "peak_frequency_hz": float(frf.frequency[k_peak]),
        "mean_coherence": None if np.all(np.isnan(coh)) else float(np.mean(coh)),
        "out": None if out is None else str(out),
    }

    def lines():
        out_lines = [
            f"FRF ({frf.method}) of {data}: {len(frf)} points, {result['f_min_hz']:.4g} to "
            f"{result['f_max_hz']:.4g} Hz",
            f"  gain at {result['f_min_hz']:.3g} Hz: {mag[0] * 1e6:.4g} um/V; peak "
            f"{mag[k_peak] * 1e6:.4g} um/V at {result['peak_frequency_hz']:.4g} Hz",
        ]
        if result["mean_coherence"] is not None:
            out_lines.append(f"  mean coherence {result['mean_coherence']:.4f}")
        if out is not None:
            out_lines.append(f"  written to {out}")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


def _orders(text: str) -> list[int]:
    try:
        orders = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ParameterError("--orders", text, "comma-separated integers in [1, 8], e.g. 2,3,4") \
            from None
    if not orders or any(n < 1 or n > 8 for n in orders):
        raise ParameterError("--orders", text, "comma-separated integers in [1, 8], e.g. 2,3,4")
    return orders


@identify_app.command("tf")
def tf_command(
    data: Path = _DATA,
    orders: str = typer.Option("2,3,4", "--orders", help="Model orders (number of poles) to "
                               "fit, comma-separated, 1 to 8."),
    relative_degree: int = typer.Option(1, "--relative-degree", help="Poles minus zeros of "
                                        "every model (Eq. 3.1: 1)."),
    f_min: float | None = typer.Option(1.0, "--f-min-hz", help="Lowest frequency fitted, Hz."),
    f_max: float | None = typer.Option(150.0, "--f-max-hz", help="Highest frequency fitted, "
                                       "Hz (below Nyquist)."),
    method: str = _METHOD,
    weighting: str = typer.Option("resonance", "--weighting", help="Frequency weighting: "
                                  "resonance (stresses the resonance, like Fig. 3.5), relative "
                                  "(Bode fit, equal weight per decade) or uniform."),
    resonance: float | None = typer.Option(None, "--resonance-hz", help="Centre of the "
                                           "resonance weighting, Hz (default: the |G| peak)."),
    stable: bool = typer.Option(True, "--stable/--no-stable", help="Force poles into Re s < 0."),
    min_phase: bool = typer.Option(False, "--min-phase", help="Force zeros into Re s < 0."),
    dc_gain: float | None = typer.Option(None, "--dc-gain", help="Fix the DC gain, m/V."),
    phase_offset: bool = typer.Option(True, "--phase-offset/--no-phase-offset", help="Fit a "
                                      "constant phase lag (hysteresis) beside the model."),
    delay: float | None = typer.Option(None, "--delay", help="Known delay removed before "
                                       "fitting, s (default: half a sample, the DAQ's ZOH)."),
    select: int | None = typer.Option(None, "--select", help="Order written to --out "
                                      "(default: the smallest within 1 point of the best fit)."),
    out: Path | None = output_option(MODEL, None, "--out", help="Model file (JSON) of the selected "
                                    "order, read by 'identify validate' and the control commands."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
) -> None:
    """Fit continuous-time transfer functions u [V] -> y [m] to the FRF (Fig. 3.6, Eq. 3.1)."""
    from ..identification import fit_orders, save_model, select_order

    order_list = _orders(orders)
    if relative_degree < 0 or any(relative_degree > n for n in order_list):
        raise ParameterError("--relative-degree", relative_degree,
                             f"0 to the smallest order ({min(order_list)})")
    _, frf = _frf(data, method, f_min, f_max, "constant", None)
    fits = []
    with progress_bar("fitting", total=len(order_list)) as update, _flags(
            weighting="--weighting", resonance="--resonance-hz", dc_gain="--dc-gain",
            delay="--delay", order="--orders", orders="--orders"):
        for i, n in enumerate(order_list):
            fits += fit_orders(frf, [n], n_zeros=n - relative_degree, weighting=weighting,
                               stable=stable, min_phase=min_phase, dc_gain=dc_gain,
                               fit_phase_offset=phase_offset, delay=delay, resonance=resonance,
                               source=f"identify tf --data {data} ({frf.method}, order {n})")
            update(i + 1, len(order_list))
    chosen = select_order(fits) if select is None else select
    if chosen not in order_list:
        raise ParameterError("--select", chosen, "one of --orders " + orders)
    best = next(f for f in fits if f.order == chosen)
    if out is not None:
        save_model(out, best.model)
    if plot is not None:
        from ..plotting import plot_bode, save_figure

        save_figure(plot_bode(frf, fits=fits), plot)
    result = {"models": [f.to_dict() for f in fits], "selected_order": chosen,
              "out": None if out is None else str(out)}

    def lines():
        out_lines = [f"transfer functions u [V] -> y [m] fitted to the {frf.method} FRF of "
                     f"{data} ({len(frf)} points, {frf.frequency[0]:.3g}-"
                     f"{frf.frequency[-1]:.4g} Hz, {weighting} weighting)"]
        for f in fits:
            mark = "  <- selected" if f.order == chosen else ""
            out_lines.append(f"order {f.order} ({f.n_zeros} zeros): fit {f.fit_percent:.2f} %, "
                             f"DC gain {f.dc_gain * 1e6:.4g} um/V, phase offset "
                             f"{np.degrees(f.phase_offset):.2f} deg{mark}")
            for label, roots, wn, zeta in (("pole", f.poles, f.natural_frequencies,
                                            f.damping_ratios),
                                           ("zero", f.zeros, f.zero_frequencies,
                                            f.zero_damping_ratios)):
                for r, w, z in zip(roots, wn, zeta, strict=True):
                    if r.imag < 0:
                        continue
                    out_lines.append(f"    {label} {r.real:.5g}{r.imag:+.5g}j rad/s: "
                                     f"{w / (2 * np.pi):.4g} Hz, damping {z:.4g}")
        if out is not None:
            out_lines.append(f"order {chosen} written to {out}")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


@identify_app.command("hysteresis")
def hysteresis_command(
    data: Path = _DATA,
    seed: int = seed_option(),
    population: int = typer.Option(200, "--population", help="GA population (thesis: 200)."),
    generations: int = typer.Option(20, "--generations", help="GA generations (thesis: 20)."),
    crossover: float = typer.Option(0.8, "--crossover", help="GA crossover probability "
                                    "(thesis: 0.8)."),
    bound: float = typer.Option(2.0, "--bound", help="Search alpha, beta [1/V], gamma [1/V] in "
                                "[-bound, bound] (Eq. 3.6: 2)."),
    mass: float | None = typer.Option(None, "--mass", help="Structure mass, kg (default Table "
                                      "3.1: 0.1)."),
    stiffness: float | None = typer.Option(None, "--stiffness", help="Structure stiffness, "
                                           "N/m (default Table 3.1: 76.7e3)."),
    damping: float | None = typer.Option(None, "--damping", help="Structure damping, N s/m "
                                         "(default Table 3.1 read as 470 N s/m)."),
    linear_model: Path | None = typer.Option(None, "--linear-model", help="Transfer-function "
                                             "model file: take stiffness and damping from it "
                                             "(moment match, with --mass)."),
    d: float | None = typer.Option(None, "--d", help="Fix the voltage-to-displacement "
                                   "coefficient, m/V (default: fitted)."),
    offset: float | None = typer.Option(None, "--offset", help="Fix the output offset, m "
                                        "(default: fitted)."),
    n: float = typer.Option(1.0, "--n", help="Bouc-Wen exponent n (thesis: 1)."),
    refine: bool = typer.Option(True, "--refine/--no-refine", help="Polish the GA's best with "
                                "Nelder-Mead."),
    out: Path | None = output_option(MODEL, None, "--out", help="Bouc-Wen model file (JSON)."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
) -> None:
    """Fit the Bouc-Wen model (Eq. 3.2, 3.3) to a triangle test with the GA (thesis 3.4)."""
    from ..data import read_record
    from ..identification import (
        TABLE_3_1,
        identify_bouc_wen,
        load_model,
        save_model,
        structure_from_transfer_function,
    )

    rec = read_record(data)
    structure = dict(TABLE_3_1)
    if linear_model is not None:
        lin = load_model(linear_model)
        if not hasattr(lin, "num"):
            raise ParameterError("--linear-model", str(linear_model),
                                 "a transfer_function model file")
        structure = structure_from_transfer_function(
            lin, mass=mass if mass is not None else TABLE_3_1["mass"])
    for key, val in (("mass", mass), ("stiffness", stiffness), ("damping", damping)):
        if val is not None:
            structure[key] = val
    for key, unit in (("mass", "kg"), ("stiffness", "N/m"), ("damping", "N s/m")):
        v = structure[key]
        ok = np.isfinite(v) and (v >= 0 if key == "damping" else v > 0)
        if not ok:
            raise ParameterError(f"--{key}", v, ">= 0" if key == "damping" else "> 0", unit=unit)
    if not (np.isfinite(bound) and bound > 0):
        raise ParameterError("--bound", bound, "> 0")
    with progress_bar("GA", total=generations) as update, _flags(
            population="--population", generations="--generations", crossover="--crossover",
            n="--n", d="--d", offset="--offset", mass="--mass", stiffness="--stiffness",
            damping="--damping", seed="--seed"):
        res = identify_bouc_wen(rec, **structure, n=n, d=d, offset=offset,
                                bounds=(-bound, bound), population=population,
                                generations=generations, crossover=crossover, seed=seed,
                                refine=refine, source=f"identify hysteresis --data {data} "
                                f"--seed {seed}", progress=update)
    model = res.model
    if out is not None:
        save_model(out, model)
    if plot is not None:
        from ..plotting import plot_bouc_wen_identification, save_figure

        save_figure(plot_bouc_wen_identification(res, rec), plot)
    result = {k: v for k, v in model.to_dict().items() if k not in ("kind", "source")}
    result.update({"vaf_percent": res.vaf_percent, "objective": res.objective,
                   "history": res.history.tolist(), "ga_best": res.ga_best.tolist(),
                   "evaluations": res.evaluations, "physical_problems": res.physical_problems,
                   "seed": seed, "population": population, "generations": generations,
                   "out": None if out is None else str(out)})

    def lines():
        m = model
        out_lines = [
            f"Bouc-Wen model of {data} (GA {population} x {generations}, seed {seed}"
            f"{', refined' if refine else ''}): VAF {res.vaf_percent:.3f} % "
            f"(objective 100 - VAF = {res.objective:.4f})",
            f"  alpha {m.alpha:.5g}, beta {m.beta:.5g} 1/V, gamma {m.gamma:.5g} 1/V, n {m.n:g}",
            f"  d {m.d * 1e6:.5g} um/V, offset {m.offset * 1e6:.4g} um",
            f"  structure: m {m.mass:g} kg, k {m.stiffness / 1e3:.4g} N/mm, "
            f"b {m.damping:.4g} N s/m (zeta {m.damping_ratio:.3g})",
            "  best objective per generation: "
            + " ".join(f"{v:.3g}" for v in res.history),
            f"  {res.evaluations} model simulations in {res.wall_time:.2f} s",
        ]
        for p in res.physical_problems:
            out_lines.append(f"  warning: {p}")
        if out is not None:
            out_lines.append(f"  written to {out}")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


@identify_app.command("validate")
def validate_command(
    model: Path = typer.Option(..., "--model", help="Model file (transfer_function or "
                               "bouc_wen JSON)."),
    data: Path = _DATA,
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
) -> None:
    """Simulate a model on a record's input and compare with its output (Fig. 3.7, 3.15)."""
    from ..data import read_record
    from ..identification import load_model, validate_model

    mdl = load_model(model)
    rec = read_record(data)
    res = validate_model(mdl, rec)
    if plot is not None:
        from ..plotting import plot_validation, save_figure

        save_figure(plot_validation(res), plot)
    result = {"model": str(model), "data": str(data), **res.to_dict()}

    def lines():
        out_lines = [f"{model} on {data}: VAF {res.vaf_percent:.3f} %, RMS error "
                     f"{res.rms_error * 1e6:.4g} um, max error {res.max_error * 1e6:.4g} um"]
        if res.measured_step is not None:
            for name, s in (("measured", res.measured_step), ("model", res.model_step)):
                out_lines.append(
                    f"  {name:8s} step: peak {s.peak * 1e6:.4g} um at {s.peak_time * 1e3:.3g} ms,"
                    f" overshoot {s.overshoot_percent:.2f} %, settling (2 %) "
                    f"{s.settling_time * 1e3:.4g} ms, final {s.final_value * 1e6:.4g} um")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


@identify_app.command("feedforward")
def feedforward_command(
    model: Path = typer.Option(..., "--model", help="Bouc-Wen model file (JSON)."),
    x_min_um: float = typer.Option(15.0, "--x-min-um", help="Lowest desired displacement, um."),
    x_max_um: float = typer.Option(140.0, "--x-max-um", help="Highest desired displacement, um."),
    frequency: float = typer.Option(1.0, "--frequency-hz", help="Desired sine frequency, Hz."),
    cycles: int = typer.Option(2, "--cycles", help="Cycles; the last is evaluated."),
    static: bool = typer.Option(False, "--static", help="Invert the hysteresis only, not the "
                                "structure's dynamics."),
    seed: int = seed_option(),
    config: Path | None = typer.Option(None, "--config", help="TOML whose [stage] table "
                                       "overrides the virtual stage (SI)."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
) -> None:
    """Open-loop hysteresis on the virtual stage without and with inverse Bouc-Wen
    feedforward (thesis 3.3)."""
    from ..identification import BoucWenModel, compare_feedforward, load_model
    from ..stage import VirtualStage, load_stage_parameters

    mdl = load_model(model)
    if not isinstance(mdl, BoucWenModel):
        raise ParameterError("--model", str(model), "a bouc_wen model file")
    stage = VirtualStage(load_stage_parameters(config))
    with _flags(x_min=("--x-min-um", 1e6, "um"), x_max=("--x-max-um", 1e6, "um"),
                frequency="--frequency-hz",
                cycles="--cycles"):
        res = compare_feedforward(mdl, stage, x_min=x_min_um * 1e-6, x_max=x_max_um * 1e-6,
                                  frequency=frequency, cycles=cycles, dynamics=not static,
                                  seed=seed)
    if plot is not None:
        from ..plotting import plot_feedforward, save_figure

        save_figure(plot_feedforward(res), plot)
    result = {"model": str(model), "x_min": x_min_um * 1e-6, "x_max": x_max_um * 1e-6,
              "frequency": frequency, "seed": seed, **res.to_dict()}

    def lines():
        return [
            f"open-loop tracking of a {frequency:g} Hz sine, {x_min_um:g} to {x_max_um:g} um, "
            f"on the virtual stage (seed {seed}):",
            f"  linear voltage map:     loop width {100 * res.width_linear:.2f} % of range, "
            f"RMS error {res.rms_linear * 1e6:.3g} um",
            f"  Bouc-Wen feedforward:   loop width {100 * res.width_feedforward:.2f} % of "
            f"range, RMS error {res.rms_feedforward * 1e6:.3g} um "
            f"({res.reduction:.1f}x narrower)",
        ] + ([f"  {res.saturated} feedforward samples at the amplifier's limits"]
             if res.saturated else [])

    emit(result, as_json=as_json, lines=lines)

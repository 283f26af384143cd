"""``piezostage identify ...``: FRF, fits, hysteresis identification, validation (thesis 3.2-3.4).

FRF, transfer-function fit, Bouc-Wen identification, model validation and the inverse
feedforward check.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import typer

from .._errors import ParameterError
from ._common import (
    FIGURE,
    JSON_OPTION,
    MODEL,
    TABLE,
    api_flags,
    check_record,
    emit,
    output_option,
    progress_bar,
    renamed,
    seed_option,
    warn,
)
from ._groups import option_group
from ._main import app

__all__ = ["identify_app"]

identify_app = typer.Typer(
    help="Identify models from a record (t [s], u [V], y [m] in CSV or MAT, from the virtual "
    "stage or a rig): FRF, transfer functions, Bouc-Wen hysteresis; validate them.",
    no_args_is_help=True,
)
app.add_typer(identify_app, name="identify")

_DATA = typer.Option(..., "--data", help="Record file (.csv or .mat with t [s], u [V], y [m]; "
                     "other layouts and .dat/.txt with --columns).")
_COLUMNS = typer.Option(None, "--columns", help="Column map of a file from another rig: "
                        "name=source[:unit] for t, u, y (r), source a header name, a MAT "
                        "variable or a 1-based column number, unit e.g. us, mV, um, nm, rad "
                        "(converted to SI), e.g. 'u=1,y=5:um'.")
_TS = typer.Option(None, "--sample-time-s", help="Sample time, s, of a file without a time "
                   "column.")
_LAG = typer.Option(0, "--lag-samples", help="Samples by which y lags u in the file (u[k] is "
                    "paired with y[k + lag]).")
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
                  detrend="--detrend", resolution="--resolution-hz", periods="--periods",
                  drop_periods="--drop-periods")


#: the options that say how to read a record from another rig (``_read``'s keywords), as
#: the dict ``record_format``
with_record_format = option_group(
    "record_format", {"columns": _COLUMNS, "sample_time": _TS, "lag": _LAG},
    {"columns": str | None, "sample_time": float | None, "lag": int})


def _read(data: Path, columns: str | None, sample_time: float | None, lag: int):
    from .._errors import DataFileError
    from ..data import parse_columns, read_record

    try:
        column_map = None if columns is None else parse_columns(columns)
    except DataFileError as exc:
        raise DataFileError(f"--columns: {exc}") from None
    rec = read_record(data, columns=column_map, sample_time=sample_time, lag_samples=lag)
    check_record(rec, path=data)
    return rec


def _frf(rec, method: str, f_min, f_max, detrend: str, resolution, periods=None,
         drop_periods=0):
    from ..identification import estimate_frf

    with _flags(**_FRF_FLAGS):
        return rec, estimate_frf(rec, method=method, f_min=f_min, f_max=f_max,
                                 detrend=None if detrend == "none" else detrend,
                                 resolution=resolution, periods=periods,
                                 drop_periods=drop_periods)


@identify_app.command("frf")
@with_record_format
def frf_command(
    data: Path = _DATA,
    method: str = _METHOD,
    f_min: float | None = _FMIN,
    f_max: float | None = _FMAX,
    detrend: str = typer.Option("constant", "--detrend", help="Removed from u and y first: "
                                "constant (the mean), linear or none."),
    resolution: float | None = typer.Option(None, "--resolution-hz", help="H1 segment "
                                            "resolution, Hz (default f-min / 4)."),
    periods: int | None = typer.Option(None, "--periods", help="The record is this many "
                                       "periods of a periodic excitation (multisine): H1 over "
                                       "the periods (replaces --method)."),
    drop_periods: int = typer.Option(0, "--drop-periods", help="Periods dropped at the start "
                                     "(the transient), with --periods."),
    out: Path | None = output_option(TABLE, None, "--out", help="CSV of frequency_hz [Hz], re, im "
                                    "[m/V], magnitude [m/V], phase_rad [rad], coherence, with "
                                    "the sample time (atomic); 'identify tf --frf' reads it."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
    record_format: dict | None = None,
) -> None:
    """Frequency response u -> y (m/V) from a chirp or multisine record (Fig. 3.4)."""
    import numpy as np

    from ..identification import write_frf

    _, frf = _frf(_read(data, **record_format), method, f_min, f_max, detrend,
                  resolution, periods, drop_periods)
    if out is not None:
        write_frf(out, frf, title=str(data))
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


def _delay_option(text: str | None):
    import numpy as np

    if text is None or text == "auto":
        return text
    try:
        v = float(text)
    except ValueError:
        raise ParameterError("--delay-s", text, "a delay in s >= 0 or 'auto'") from None
    if not (np.isfinite(v) and v >= 0):
        raise ParameterError("--delay-s", text, "a delay in s >= 0 or 'auto'")
    return v


def _tf_plausibility(frf, fits) -> None:
    """Warn of a fit that is valid but means little.

    A pole above the data's Nyquist frequency (the data cannot show it, so its "fit %" says
    nothing about it). Too few points for the parameters is refused by the fit itself.
    """
    import numpy as np

    ts = float(frf.sample_time)
    if not (np.isfinite(ts) and ts > 0):
        return
    nyquist = 0.5 / ts
    for f in fits:
        above = [w / (2 * np.pi) for w in f.natural_frequencies if w / (2 * np.pi) > nyquist]
        if above:
            warn(f"order {f.order}: pole at {max(above):.4g} Hz, above the data's Nyquist "
                 f"frequency {nyquist:.4g} Hz: the data cannot show it, so its fit "
                 f"{f.fit_percent:.1f} % says nothing there; check --orders and "
                 "--relative-degree")


@identify_app.command("tf")
@with_record_format
def tf_command(
    data: Path | None = typer.Option(None, "--data", help="Record file (t [s], u [V], y [m]; "
                                     "see 'identify frf'); or --frf."),
    frf_file: Path | None = typer.Option(None, "--frf", help="Measured FRF, CSV with "
                                         "frequency_hz [Hz] and re, im [m/V] (or magnitude_db "
                                         "[dB re 1 m/V], phase_deg [deg]), optional coherence: "
                                         "what 'identify frf --out' writes, or a stepped sine / "
                                         "network analyser's."),
    orders: str = typer.Option("2,3,4", "--orders", help="Model orders (number of poles) to "
                               "fit, comma-separated, 1 to 8."),
    relative_degree: int = typer.Option(1, "--relative-degree", help="Poles minus zeros of "
                                        "every model (Eq. 3.1: 1)."),
    f_min: float | None = typer.Option(None, "--f-min-hz", help="Lowest frequency fitted, Hz "
                                       "(default 1 for a record, the whole file for --frf)."),
    f_max: float | None = typer.Option(None, "--f-max-hz", help="Highest frequency fitted, "
                                       "Hz, below Nyquist (default 150 for a record, the whole "
                                       "file for --frf)."),
    method: str = _METHOD,
    periods: int | None = typer.Option(None, "--periods", help="Periodic record: periods "
                                       "(see 'identify frf')."),
    drop_periods: int = typer.Option(0, "--drop-periods", help="Periods dropped at the start."),
    weighting: str = typer.Option("resonance", "--weighting", help="Frequency weighting: "
                                  "resonance (stresses the resonance, like Fig. 3.5), relative "
                                  "(Bode fit, equal weight per decade) or uniform."),
    resonance: float | None = typer.Option(None, "--resonance-hz", help="Centre of the "
                                           "resonance weighting, Hz (default: the |G| peak)."),
    stable: bool = typer.Option(True, "--stable/--no-stable", help="Force poles into Re s < 0."),
    min_phase: bool = typer.Option(False, "--min-phase", help="Force zeros into Re s < 0."),
    dc_gain: float | None = renamed(None, "--dc-gain-m-per-v", "--dc-gain",
                                         help="Fix the DC gain, m/V."),
    phase_offset: bool = typer.Option(False, "--phase-offset/--no-phase-offset", help="Also fit "
                                      "a constant phase lag (hysteresis) beside the model; "
                                      "reported and stored in the model file as phase_lag."),
    delay: str | None = renamed(None, "--delay-s", "--delay", help="Plant delay, s, or 'auto' to "
                                     "estimate it with the model (default: half a sample, the "
                                     "DAQ's ZOH; 0 for an FRF file without a sample time). The "
                                     "model file stores what exceeds the ZOH's half sample."),
    max_delay: float | None = typer.Option(None, "--max-delay-s", help="Largest delay "
                                           "searched by --delay-s auto, s (default 10 samples)."),
    zoh: bool = typer.Option(True, "--zoh/--no-zoh", help="The input is a zero-order-hold "
                             "command (its half sample is then not part of the plant's delay); "
                             "--no-zoh for a measured input."),
    select: int | None = typer.Option(None, "--select", help="Order written to --out "
                                      "(default: the smallest within 1 point of the best fit)."),
    out: Path | None = output_option(MODEL, None, "--out", help="Model file (JSON) of the selected "
                                    "order, read by 'identify validate' and the control commands."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
    record_format: dict | None = None,
) -> None:
    """Fit continuous-time transfer functions u [V] -> y [m] to the FRF (Fig. 3.6, Eq. 3.1)."""
    import numpy as np

    from ..identification import fit_orders, read_frf, save_model, select_order

    order_list = _orders(orders)
    if relative_degree < 0 or any(relative_degree > n for n in order_list):
        raise ParameterError("--relative-degree", relative_degree,
                             f"0 to the smallest order ({min(order_list)})")
    delay_v = _delay_option(delay)
    if (data is None) == (frf_file is None):
        raise ParameterError("--data/--frf", "both" if data is not None else "neither",
                             "exactly one of --data (a record) or --frf (an FRF file)")
    if frf_file is not None:
        from ..identification import FrequencyResponse

        full = read_frf(frf_file)
        lo = -np.inf if f_min is None else f_min
        hi = np.inf if f_max is None else f_max
        sel = (full.frequency >= lo) & (full.frequency <= hi)
        if not sel.any():
            raise ParameterError("--f-min-hz", f_min, f"a band holding the file's frequencies "
                                 f"({full.frequency[0]:g}-{full.frequency[-1]:g} Hz)", unit="Hz")
        frf = FrequencyResponse(frequency=full.frequency[sel], response=full.response[sel],
                                coherence=full.coherence[sel], method=full.method,
                                sample_time=full.sample_time)
        where = f"--frf {frf_file}"
    else:
        _, frf = _frf(_read(data, **record_format), method,
                      1.0 if f_min is None else f_min, 150.0 if f_max is None else f_max,
                      "constant", None, periods, drop_periods)
        where = f"--data {data}"
    fits = []
    with progress_bar("fitting", total=len(order_list)) as update, _flags(
            weighting="--weighting", resonance="--resonance-hz", dc_gain="--dc-gain-m-per-v",
            delay="--delay-s", max_delay="--max-delay-s", order="--orders", orders="--orders"):
        for i, n in enumerate(order_list):
            fits += fit_orders(frf, [n], n_zeros=n - relative_degree, weighting=weighting,
                               stable=stable, min_phase=min_phase, dc_gain=dc_gain,
                               fit_phase_offset=phase_offset, delay=delay_v,
                               max_delay=max_delay, zoh=zoh, resonance=resonance,
                               source=f"identify tf {where} ({frf.method}, order {n}"
                               f"{', delay auto' if delay_v == 'auto' else ''})")
            update(i + 1, len(order_list))
    _tf_plausibility(frf, fits)
    chosen = select_order(fits) if select is None else select
    if chosen not in order_list:
        raise ParameterError("--select", chosen, "one of --orders " + orders)
    best = next(f for f in fits if f.order == chosen)
    if out is not None:
        save_model(out, best.plant)
    if plot is not None:
        from ..plotting import plot_bode, save_figure

        save_figure(plot_bode(frf, fits=fits), plot)
    result = {"models": [f.to_dict() for f in fits], "selected_order": chosen,
              "out": None if out is None else str(out)}

    def lines():
        out_lines = [f"transfer functions u [V] -> y [m] fitted to the {frf.method} FRF of "
                     f"{data if data is not None else frf_file} ({len(frf)} points, "
                     f"{frf.frequency[0]:.3g}-{frf.frequency[-1]:.4g} Hz, {weighting} weighting)"]
        for f in fits:
            mark = "  <- selected" if f.order == chosen else ""
            lag_txt = (f", constant phase lag {-np.degrees(f.phase_offset):.2f} deg (stored)"
                       if phase_offset else "")
            out_lines.append(f"order {f.order} ({f.n_zeros} zeros): fit {f.fit_percent:.2f} %, "
                             f"DC gain {f.dc_gain * 1e6:.4g} um/V, delay "
                             f"{f.plant_delay * 1e3:.4g} ms beyond the ZOH"
                             f"{' (estimated)' if f.delay_estimated else ''}{lag_txt}{mark}")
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


def _refuse_unused(given: dict[str, tuple[object, object]], *, valid: str) -> None:
    """Refuse options set to other than their default that the chosen method does not use.

    ``given`` maps each flag to ``(value, default)``.
    """
    for flag, (value, default) in given.items():
        if value != default:
            raise ParameterError(flag, value, valid)


_STATE_HELP = ("State of the actuator at the first sample: fit (estimated with the parameters), "
               "virgin (relaxed at the first voltage) or exercised (cycled over the record's "
               "range, back to its lowest voltage, then to the first). Stored in the model file.")


@identify_app.command("hysteresis")
@with_record_format
def hysteresis_command(
    data: Path = _DATA,
    model_kind: str = typer.Option("bouc-wen", "--model", help="Hysteresis model: bouc-wen "
                                   "(GA, thesis 3.4) or prandtl-ishlinskii (constrained least "
                                   "squares, convex)."),
    initial_state: str = typer.Option("fit", "--initial-state", help=_STATE_HELP),
    play: str = typer.Option("0", "--play-v", help="Bouc-Wen: half-width of a play operator "
                             "ahead of the state, V (0: the thesis's plain operator), or fit "
                             "(a GA variable in 0-5 V). Stored in the model file."),
    operators: int = typer.Option(16, "--operators", help="Prandtl-Ishlinskii: play operators "
                                  "(2 to 32)."),
    dead_zones: int = typer.Option(0, "--dead-zones", help="Prandtl-Ishlinskii: dead-zone "
                                   "operators of the saturation, 0 (classical) or 2 to 32 "
                                   "(modified, asymmetric; Kuhnen 2003)."),
    seed: int = seed_option(),
    population: int = typer.Option(200, "--population", help="GA population (thesis: 200)."),
    generations: int = typer.Option(20, "--generations", help="GA generations (thesis: 20)."),
    crossover: float = typer.Option(0.8, "--crossover", help="GA crossover probability "
                                    "(thesis: 0.8)."),
    bound: float = typer.Option(2.0, "--bound", help="Search alpha, beta [1/V], gamma [1/V] in "
                                "[-bound, bound] (Eq. 3.6: 2)."),
    mass: float | None = renamed(None, "--mass-kg", "--mass", help="Structure mass, kg "
                                 "(default Table 3.1: 0.1)."),
    stiffness: float | None = renamed(None, "--stiffness-n-per-m", "--stiffness",
                                      help="Structure stiffness, N/m (default Table 3.1: "
                                      "76.7e3)."),
    damping: float | None = renamed(None, "--damping-n-s-per-m", "--damping",
                                    help="Structure damping, N s/m (default Table 3.1 read as "
                                    "470 N s/m)."),
    linear_model: Path | None = typer.Option(None, "--linear-model", help="Transfer-function "
                                             "model file: take stiffness and damping from it "
                                             "(moment match, with --mass-kg)."),
    d: float | None = renamed(None, "--d-m-per-v", "--d", help="Fix the voltage-to-displacement "
                                   "coefficient, m/V (default: fitted)."),
    offset: float | None = renamed(None, "--offset-m", "--offset", help="Fix the output offset, m "
                                        "(default: fitted)."),
    n: float = typer.Option(1.0, "--n", help="Bouc-Wen exponent n (thesis: 1)."),
    refine: bool = typer.Option(True, "--refine/--no-refine", help="Polish the GA's best with "
                                "Nelder-Mead."),
    out: Path | None = output_option(MODEL, None, "--out", help="Hysteresis model file (JSON), read by "
                                    "'identify validate/feedforward' and --hysteresis-model."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
    record_format: dict | None = None,
) -> None:
    """Fit a hysteresis model to a triangle or sine test.

    Bouc-Wen (Eq. 3.2, 3.3) with the GA (thesis 3.4), or Prandtl-Ishlinskii (classical or
    modified) by least squares.
    """
    import numpy as np

    from ..identification import (
        INITIAL_STATES,
        TABLE_3_1,
        PlantModel,
        identify_bouc_wen,
        identify_prandtl_ishlinskii,
        load_model,
        save_model,
        structure_from_transfer_function,
    )

    if model_kind not in ("bouc-wen", "prandtl-ishlinskii"):
        raise ParameterError("--model", model_kind, "bouc-wen or prandtl-ishlinskii")
    if initial_state not in INITIAL_STATES:
        raise ParameterError("--initial-state", initial_state, ", ".join(INITIAL_STATES))
    # the other model's options, set: refused rather than silently unused
    _refuse_unused(
        {"--population": (population, 200), "--generations": (generations, 20),
         "--crossover": (crossover, 0.8), "--bound": (bound, 2.0), "--mass-kg": (mass, None),
         "--stiffness-n-per-m": (stiffness, None), "--damping-n-s-per-m": (damping, None),
         "--linear-model": (linear_model, None), "--d-m-per-v": (d, None),
         "--offset-m": (offset, None), "--n": (n, 1.0), "--no-refine": (refine, True),
         "--play-v": (play.strip(), "0")}
        if model_kind == "prandtl-ishlinskii" else
        {"--operators": (operators, 16), "--dead-zones": (dead_zones, 0)},
        valid=f"its default with --model {model_kind} (an option of the other model)")
    rec = _read(data, **record_format)
    if model_kind == "prandtl-ishlinskii":
        with _flags(n_play="--operators", n_deadzone="--dead-zones",
                    initial_state="--initial-state"):
            res = identify_prandtl_ishlinskii(
                rec, n_play=operators, n_deadzone=dead_zones, initial_state=initial_state,
                source=f"identify hysteresis --model prandtl-ishlinskii --data {data} "
                f"--operators {operators} --dead-zones {dead_zones}")
        _pi_report(res, data, out, plot, rec, as_json)
        return
    structure = dict(TABLE_3_1)
    if linear_model is not None:
        lin = load_model(linear_model)
        if not isinstance(lin, PlantModel):
            raise ParameterError("--linear-model", str(linear_model),
                                 "a transfer_function model file")
        structure = structure_from_transfer_function(
            lin.tf, mass=mass if mass is not None else TABLE_3_1["mass"])
    for key, val in (("mass", mass), ("stiffness", stiffness), ("damping", damping)):
        if val is not None:
            structure[key] = val
    for key, unit, flag in (("mass", "kg", "--mass-kg"), ("stiffness", "N/m", "--stiffness-n-per-m"),
                            ("damping", "N s/m", "--damping-n-s-per-m")):
        v = structure[key]
        ok = np.isfinite(v) and (v >= 0 if key == "damping" else v > 0)
        if not ok:
            raise ParameterError(flag, v, ">= 0" if key == "damping" else "> 0", unit=unit)
    if not (np.isfinite(bound) and bound > 0):
        raise ParameterError("--bound", bound, "> 0")
    from ._design_inputs import play_option

    play_value = play_option(play, "--play-v")
    with progress_bar("GA", total=generations) as update, _flags(
            population="--population", generations="--generations", crossover="--crossover",
            n="--n", d="--d-m-per-v", offset="--offset-m", mass="--mass-kg",
            stiffness="--stiffness-n-per-m", damping="--damping-n-s-per-m", seed="--seed",
            initial_state="--initial-state"):
        res = identify_bouc_wen(rec, **structure, n=n, d=d, offset=offset,
                                bounds=(-bound, bound), population=population,
                                generations=generations, crossover=crossover, seed=seed,
                                refine=refine, initial_state=initial_state, play=play_value,
                                source=f"identify hysteresis --data {data} --seed {seed} "
                                f"--initial-state {initial_state} --play-v {play}",
                                progress=update)
    model = res.model
    if out is not None:
        save_model(out, model)
    if plot is not None:
        from ..plotting import plot_bouc_wen_identification, save_figure

        save_figure(plot_bouc_wen_identification(res, rec), plot)
    result = {k: v for k, v in model.to_dict().items() if k not in ("kind", "source")}
    result.update({"model": "bouc-wen", "vaf_percent": res.vaf_percent,
                   "objective": res.objective,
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
            f"  d {m.d * 1e6:.5g} um/V, offset {m.offset * 1e6:.4g} um, play {m.play:.4g} V"
            + (" (fitted)" if play_value == "fit" else ""),
            f"  initial state ({m.initial_state}): h = {m.rest_state * 1e6:.4g} um at "
            + ("the first voltage" if m.rest_voltage is None else f"{m.rest_voltage:.4g} V"),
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


def _pi_report(res, data, out, plot, rec, as_json) -> None:
    import numpy as np

    from ..identification import save_model

    model = res.model
    op = model.operator
    if out is not None:
        save_model(out, model)
    if plot is not None:
        from ..plotting import plot_hysteresis_fit, save_figure

        save_figure(plot_hysteresis_fit(rec, res.y_model, title="Prandtl-Ishlinskii"), plot)
    result = {k: v for k, v in model.to_dict().items() if k not in ("kind", "source")}
    result.update({"model": "prandtl-ishlinskii", "modified": op.modified,
                   "turning_voltage": res.turning_voltage, "wall_time": res.wall_time,
                   "out": None if out is None else str(out)})

    def lines():
        kind = (f"modified ({op.deadzone_thresholds.size} dead zones)" if op.modified
                else "classical")
        out_lines = [
            f"Prandtl-Ishlinskii model ({kind}, {op.thresholds.size} play operators) of "
            f"{data}: VAF {res.vaf_percent:.3f} %",
            f"  play thresholds 0 to {op.thresholds[-1]:.4g} V, weights >= 0: "
            f"{int(np.sum(op.weights > 0))} non-zero, sum {np.sum(op.weights) * 1e6:.4g} um/V",
            f"  initial state ({model.initial_state})"
            + (f": came from {res.turning_voltage:.4g} V" if res.turning_voltage is not None
               else "") + f", at rest at {model.rest_voltage:.4g} V",
            f"  least squares in {res.wall_time * 1e3:.0f} ms",
        ]
        if out is not None:
            out_lines.append(f"  written to {out}")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


@identify_app.command("validate")
@with_record_format
def validate_command(
    model: Path = typer.Option(..., "--model", help="Model file (transfer_function, "
                               "bouc_wen or prandtl_ishlinskii JSON)."),
    data: Path = _DATA,
    initial_state: str | None = typer.Option(None, "--initial-state", help="Hysteresis "
                                             "models: the state at the record's first sample, "
                                             "fit, virgin, exercised or stored (default: the "
                                             "model file's initial_state; fit estimates it on "
                                             "this record with the parameters fixed)."),
    plot: Path | None = _PLOT,
    as_json: bool = _JSON,
    record_format: dict | None = None,
) -> None:
    """Simulate a model on a record's input and compare with its output (Fig. 3.7, 3.15)."""
    from ..identification import load_model, validate_model

    mdl = load_model(model)
    rec = _read(data, **record_format)
    with _flags(initial_state="--initial-state", record=f"--data {data}"):
        res = validate_model(mdl, rec, initial_state=initial_state)
    if plot is not None:
        from ..plotting import plot_validation, save_figure

        save_figure(plot_validation(res), plot)
    result = {"model": str(model), "data": str(data), **res.to_dict()}

    def lines():
        out_lines = [f"{model} on {data}: VAF {res.vaf_percent:.3f} %, RMS error "
                     f"{res.rms_error * 1e6:.4g} um, max error {res.max_error * 1e6:.4g} um"]
        if res.initial_state:
            out_lines.append("  initial state: " + ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                for k, v in res.initial_state.items()))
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
    model: Path = typer.Option(..., "--model", help="Hysteresis model file (bouc_wen or "
                               "prandtl_ishlinskii JSON)."),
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
    """Check the inverse hysteresis feedforward open loop on the virtual stage (thesis 3.3).

    Without and with the feedforward, from the model's stored initial state.
    """
    from ..identification import (
        BoucWenModel,
        PrandtlIshlinskiiModel,
        compare_feedforward,
        load_model,
    )
    from ..stage import VirtualStage, load_stage_parameters

    mdl = load_model(model, invertible=True)
    if not isinstance(mdl, BoucWenModel | PrandtlIshlinskiiModel):
        raise ParameterError("--model", str(model), "a bouc_wen or prandtl_ishlinskii model file")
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
    pi = isinstance(mdl, PrandtlIshlinskiiModel)
    kind = "Prandtl-Ishlinskii" if pi else "Bouc-Wen"
    result = {"model": str(model), "kind": kind, "x_min": x_min_um * 1e-6,
              "x_max": x_max_um * 1e-6, "frequency": frequency, "seed": seed,
              "dynamics_inverted": (not static) and not pi,
              "initial_state": mdl.initial_state, **res.to_dict()}

    def lines():
        return [
            f"open-loop tracking of a {frequency:g} Hz sine, {x_min_um:g} to {x_max_um:g} um, "
            f"on the virtual stage (seed {seed}):",
            f"  linear voltage map:     loop width {100 * res.width_linear:.2f} % of range, "
            f"RMS error {res.rms_linear * 1e6:.3g} um",
            f"  {kind + ' feedforward:':23s} loop width {100 * res.width_feedforward:.2f} % of "
            f"range, RMS error {res.rms_feedforward * 1e6:.3g} um "
            f"({res.reduction:.1f}x narrower)",
        ] + ([f"  {res.saturated} feedforward samples at the amplifier's limits"]
             if res.saturated else [])

    emit(result, as_json=as_json, lines=lines)

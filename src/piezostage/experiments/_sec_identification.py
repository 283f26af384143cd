"""Report sections of thesis 3.2-3.4.

The chirp FRF and the 2nd/3rd/4th-order fits (Fig. 3.4, 3.6, Eq. 3.1), the step validation
(Fig. 3.7), and the Bouc-Wen identification by GA on the triangle test with its inverse
feedforward (Table 3.2, Fig. 3.14-3.16).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import control as ct
import numpy as np

from .. import signals
from .._frozen import frozen
from ..data import Record
from ..metrics import vaf
from ..stage import StageParameters
from ._cache import cached, stage_key
from ._reproduce import Context, Section, comparison

if TYPE_CHECKING:
    from ..identification import BoucWenModel, TransferFunctionFit

__all__ = ["HysteresisOutputs", "IdentificationOutputs", "hysteresis_section",
           "identification_section"]


@frozen
class IdentificationOutputs:
    plant_fit: TransferFunctionFit  # the 3rd-order fit the controllers are designed from
    plant_source: str  # how it was identified, in words


@frozen
class HysteresisOutputs:
    bouc_wen: BoucWenModel  # the GA-identified model the feedforward inverts
    bouc_wen_source: str


def _record(stage, sig, seed: int) -> Record:
    r = stage.simulate(sig.values, seed=seed)
    return Record(t=r.t, u=r.u, y=r.y, meta={"signal": sig.name, "seed": seed})


def _modes(model) -> tuple[np.ndarray, np.ndarray]:
    p = model.poles()
    return np.abs(p) / (2 * np.pi), -np.real(p) / np.abs(p)


def identification_section(ctx: Context) -> tuple[Section, IdentificationOutputs]:
    from ..control import identify_plant_on_stage
    from ..identification import select_order, validate_model
    from ..plotting import plot_bode, plot_validation

    # the experiment the default controller design runs (piezostage.control.design_models),
    # its result cached on disk like the design models
    ident = cached("plant-identification", stage_key(ctx),
                   lambda: identify_plant_on_stage(ctx.stage, seed=ctx.seed, quick=ctx.quick))
    duration = ident.record.t[-1] + ident.record.sample_time
    frf, fits = ident.frf, list(ident.fits)
    order = select_order(fits)
    chosen = next(f for f in fits if f.order == order)
    third = ident.fit
    step = _record(ctx.stage, signals.step(amplitude=120.0, step_time=0.1, duration=1.0),
                   ctx.seed + 10)
    val = validate_model(third.plant, step)
    # Eq. (3.1)'s modes (the thesis's identified model) beside ours
    p = StageParameters()
    eq31 = ct.tf(list(p.plant_num), list(p.plant_den))
    f_th, z_th = _modes(eq31)
    f_ours, z_ours = _modes(third.model)
    i_res_th, i_res = int(np.argmin(z_th)), int(np.argmin(z_ours))
    i_real_th, i_real = int(np.argmax(z_th)), int(np.argmax(z_ours))
    # the fits' natural frequencies are |p| in rad/s; the table shows Hz, as the thesis does
    rows = [[f.order, f.fit_percent,
             ", ".join(f"{x / (2 * np.pi):.1f}" for x in f.natural_frequencies),
             ", ".join(f"{x:.3f}" for x in f.damping_ratios)] for f in fits]
    return Section(
        key="identification",
        title="System identification",
        thesis_ref="3.2, Fig. 3.4-3.7, Eq. (3.1)",
        summary=(f"Log chirp 1 to 150 Hz over {duration:g} s on the virtual stage, full-point "
                 "FFT FRF, weighted transfer-function fits of order 2, 3 and 4 (Sanathanan-"
                 "Koerner start, nonlinear least squares on the complex error), and a 120 V "
                 "step to validate the chosen model."),
        values={"fits": [{"order": f.order, "fit_percent": f.fit_percent,
                          "num": np.ravel(f.model.num[0][0]), "den": np.ravel(f.model.den[0][0]),
                          "natural_frequencies": f.natural_frequencies,
                          "damping_ratios": f.damping_ratios} for f in fits],
                "selected_order": order, "chosen_fit_percent": chosen.fit_percent,
                "step_vaf_percent": val.vaf_percent, "step_rms_error": val.rms_error,
                "step_max_error": val.max_error},
        comparisons=(
            comparison("resonance frequency (3rd order)", f_ours[i_res], thesis=f_th[i_res_th],
                       unit="Hz", note="Eq. (3.1); the twin's resonance is Eq. (3.1)'s"),
            comparison("resonance damping ratio", z_ours[i_res], thesis=z_th[i_res_th],
                       note="the hysteresis adds a constant phase lag the fit absorbs"),
            comparison("real pole", f_ours[i_real], thesis=f_th[i_real_th], unit="Hz"),
            comparison("step validation VAF", val.vaf_percent, thesis=None, unit="%",
                       note="the thesis shows Fig. 3.7 without a figure of merit"),
        ),
        tables=({"caption": "Fits of each order (natural frequencies in Hz)",
                 "columns": ["order", "fit [%]", "natural frequencies [Hz]", "damping ratios"],
                 "rows": rows},),
        notes=(f"Selected order: {order} (the thesis chose 3); 2nd-order fit "
               f"{next(f for f in fits if f.order == 2).fit_percent:.1f} % against "
               f"{third.fit_percent:.1f} % for the 3rd order, as in Fig. 3.6.",),
        figures=(("identification_bode", "Chirp FRF and the fitted models (Fig. 3.4, 3.6)",
                  plot_bode(frf, fits=fits)),
                 ("step_validation", "120 V step: stage and 3rd-order model (Fig. 3.7)",
                  plot_validation(val))),
    ), IdentificationOutputs(plant_fit=third, plant_source=ident.source)


def hysteresis_section(ctx: Context) -> tuple[Section, HysteresisOutputs]:
    from ..control import identify_hysteresis_on_stage
    from ..identification import compare_feedforward, simulate_bouc_wen_model
    from ..plotting import plot_bouc_wen_identification, plot_feedforward

    pop, gens = (60, 10) if ctx.quick else (200, 20)
    # the experiment the default controller design runs (piezostage.control.design_models),
    # its result cached on disk like the design models
    hid = cached("hysteresis-identification", stage_key(ctx),
                 lambda: identify_hysteresis_on_stage(ctx.stage, seed=ctx.seed,
                                                      quick=ctx.quick))
    tri, ident = hid.record, hid.identification
    model = ident.model
    held = _record(ctx.stage, signals.triangle(amplitude=50.0, offset=60.0, duration=4.0,
                                               cycles=2), ctx.seed + 21)
    y_held = simulate_bouc_wen_model(model, held.u, sample_time=held.sample_time)
    vaf_held = vaf(held.y, y_held)
    ff = compare_feedforward(model, ctx.stage, seed=ctx.seed + 22)
    return Section(
        key="hysteresis",
        title="Bouc-Wen hysteresis model",
        thesis_ref="3.3, 3.4, Table 3.1, 3.2, Fig. 3.14-3.16",
        summary=(f"pymoo GA (population {pop}, {gens} generations, crossover 0.8, seed "
                 f"{ctx.seed}) minimising 100 - VAF on the 0-150-0 V triangle test; alpha, beta, "
                 "gamma in [-2, 2] (Eq. 3.6) and the voltage coefficient and offset fitted too."),
        values={"model": model.to_dict(), "vaf_percent": ident.vaf_percent,
                "history": ident.history, "held_out_vaf_percent": vaf_held,
                "loop_width_open_loop": ff.width_linear,
                "loop_width_feedforward": ff.width_feedforward,
                "rms_open_loop": ff.rms_linear, "rms_feedforward": ff.rms_feedforward},
        comparisons=(
            comparison("VAF on the triangle test", ident.vaf_percent, "bw_vaf", unit="%"),
            comparison("alpha", model.alpha, "bw_alpha",
                       note="our sign convention (x = d u - h) needs alpha > 0"),
            comparison("beta", model.beta, "bw_beta", unit="1/V"),
            comparison("gamma", model.gamma, "bw_gamma", unit="1/V"),
            comparison("VAF on a held-out triangle (10 to 110 V)", vaf_held, thesis=None,
                       unit="%"),
            comparison("loop width without feedforward", ff.width_linear, thesis=None,
                       display_unit="%", display_scale=100.0),
            comparison("loop width with the inverse Bouc-Wen feedforward", ff.width_feedforward,
                       thesis=None, display_unit="%", display_scale=100.0),
        ),
        notes=(f"The feedforward reduces the open-loop hysteresis width "
               f"{ff.width_linear / ff.width_feedforward:.1f} times.",
               *ident.physical_problems),
        figures=(("bouc_wen_identification", "GA convergence, triangle response and loop "
                  "(Fig. 3.14-3.16)", plot_bouc_wen_identification(ident, tri)),
                 ("feedforward", "Open-loop tracking with and without the inverse Bouc-Wen "
                  "feedforward", plot_feedforward(ff))),
    ), HysteresisOutputs(bouc_wen=model, bouc_wen_source=hid.source)

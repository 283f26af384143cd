"""Report sections of thesis 3.5-3.7.

PI design (Eq. 3.7, Fig. 3.17) and ZPETC (3.6, Fig. 3.20) on the identified model, and
tracking with the four architectures on the staircase and the sine (Tables 3.3, 3.4, Fig.
3.26-3.31), each architecture also after iterative learning control over repeated trials (ILC
rows, iteration curves).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from .._frozen import frozen
from ._cache import cached, digest_of, stage_key
from ._reproduce import Context, Section, comparison, hand_over
from ._thesis import THESIS

if TYPE_CHECKING:
    from ..control import TrackingDesign
    from ..identification import BoucWenModel, TransferFunctionFit

__all__ = ["DesignOutputs", "pi_zpetc_section", "ranking_section", "tracking_section"]


@frozen
class DesignOutputs:
    tracking_design: TrackingDesign  # the default design from the identified models


def _design(ctx: Context, plant_fit, plant_source: str, bouc_wen, bouc_wen_source: str, *,
            literal: bool = False):
    """Return the tracking design from the identified plant and Bouc-Wen model.

    The default one (ZVD shaper on the feedforward architectures' reference, the inverse in
    series with the PI), or the thesis's literal structure (no shaper, the inverse in parallel).
    """
    from ..control import TrackingOptions, design_tracking

    options = (TrackingOptions(shaper="none", feedforward_structure="parallel") if literal
               else TrackingOptions())
    design = design_tracking(
        ctx.stage, options, plant=plant_fit.plant, plant_source=plant_source,
        hysteresis=bouc_wen, hysteresis_source=bouc_wen_source)
    # the models are this report's own identification experiments on the twin (the ones
    # design_models runs for the commands' default), not user files
    return dataclasses.replace(design, design_from="identified")


def pi_zpetc_section(ctx: Context, *, plant_fit: TransferFunctionFit, plant_source: str,
                     bouc_wen: BoucWenModel,
                     bouc_wen_source: str) -> tuple[Section, DesignOutputs]:
    from ..control import spec_pi, thesis_pi, ziegler_nichols_pi
    from ..plotting import plot_zpetc_bode

    plant = plant_fit.model
    zn = ziegler_nichols_pi(plant)
    spec = spec_pi(plant,
                   rise_time=float(THESIS["pi_rise_time_spec"]["value"]),
                   settling_time=float(THESIS["pi_settling_time_spec"]["value"]),
                   overshoot_percent=float(THESIS["pi_overshoot_spec"]["value"]))
    th = thesis_pi()
    design = _design(ctx, plant_fit, plant_source, bouc_wen, bouc_wen_source)
    z = design.zpetc_pi
    f = np.geomspace(0.1, 0.5 / z.sample_time, 400)
    product = z.frequency_response(f) * z.loop_response(f)
    max_phase = float(np.max(np.abs(np.angle(product))))
    max_gain_error = float(np.max(np.abs(product - 1.0)))
    rows = [[name, p.kp, p.ki,
             p.step.rise_time if p.step else None,
             p.step.settling_time if p.step else None,
             p.step.overshoot_percent if p.step else None]
            for name, p in (("Ziegler-Nichols", zn), ("specification", spec), ("thesis Eq. (3.7)", th))]
    return Section(
        key="pi_zpetc",
        title="PI design and ZPETC",
        thesis_ref="3.5, 3.6, Eq. (3.7)-(3.13), Fig. 3.17, 3.20",
        summary=("PI gains for the identified 3rd-order model: Ziegler-Nichols from the tangent "
                 "at the inflection point of the step response, and a search for the thesis's "
                 "requirements (rise 0.04 s, settling 0.08 s, overshoot 20 %); ZPETC (Tomizuka) "
                 "for the discrete closed loop at Ts = 0.1 ms, recomputed rather than taken from "
                 "Eq. (3.12)."),
        values={"ziegler_nichols": {"kp": zn.kp, "ki": zn.ki,
                                    "gain": zn.process.gain if zn.process else None,
                                    "dead_time": zn.process.dead_time if zn.process else None,
                                    "time_constant":
                                        zn.process.time_constant if zn.process else None},
                "spec": {"kp": spec.kp, "ki": spec.ki}, "thesis": {"kp": th.kp, "ki": th.ki},
                "zpetc": {"num": z.num, "den": z.den, "preview_steps": z.preview_steps,
                          "unacceptable_zeros": len(z.unacceptable_zeros),
                          "max_phase": max_phase, "max_gain_error": max_gain_error}},
        comparisons=(
            comparison("kp, specification design", spec.kp, thesis=th.kp, unit="V/m",
                       note="Eq. (3.7)'s 8721 V/mm in SI"),
            comparison("ki, specification design", spec.ki, thesis=th.ki, unit="V/(m s)",
                       note="K_I = 8721 x 2009 (Eq. 3.7's form), not the printed 2009"),
            comparison("max |phase| of G_zpetc G_cl", max_phase, thesis=0.0, unit="rad",
                       note="zero phase to round-off, 0.1 Hz to Nyquist"),
        ),
        tables=({"caption": "PI gains and the closed-loop step figures they achieve on the model",
                 "columns": ["design", "kp [V/m]", "ki [V/(m s)]", "rise [s]", "settling [s]",
                             "overshoot [%]"], "rows": rows},),
        notes=(f"ZPETC: {len(z.unacceptable_zeros)} unacceptable zero(s), preview "
               f"{z.preview_steps} sample(s); |G_zpetc G_cl - 1| <= {max_gain_error:.1e}.",),
        figures=(("zpetc_bode", "ZPETC, closed loop and their product (Fig. 3.20)",
                  plot_zpetc_bode(z)),),
    ), DesignOutputs(tracking_design=design)


def _runs(ctx: Context, design, ref_name: str):
    from ..control import CONTROLLERS, thesis_reference, track

    ref = thesis_reference(ref_name)
    return [track(ref, c, design=design, stage=ctx.stage, seed=ctx.seed + i)
            for i, c in enumerate(CONTROLLERS)]


def _ilc_runs(ctx: Context, design, ref_name: str):
    """Run iterative learning control of each architecture on the reference repeated.

    Fewer trials in quick mode.
    """
    from ..control import CONTROLLERS, design_tracking, learn_ilc, sine_band, thesis_reference

    ref = thesis_reference(ref_name)
    trials = 4 if ctx.quick else 10
    runs = [learn_ilc(ref, c, design=design, stage=ctx.stage, iterations=trials,
                      seed=ctx.seed + 100 + i) for i, c in enumerate(CONTROLLERS)]
    seed = ctx.seed + 100 + len(CONTROLLERS)
    if ref_name == "sine":
        # the smooth periodic reference: learnt with the servo's proportional path off and Q
        # at 20 Hz (docs/control.md, "Iterative learning control")
        runs.append(learn_ilc(ref, "pi+ff+zpetc", design=design, stage=ctx.stage,
                              iterations=trials, seed=seed, feedback="integral",
                              cutoff_frequency=20.0))
        # the same sine centred in the band a full-range 1 Hz sine reaches (off the rails),
        # with the harmonic gain and Q at 60 Hz ("Where a 150 um sine fits")
        band = sine_band(ctx.stage, periods=5, seed=seed)
        runs.append(learn_ilc(thesis_reference("sine", offset=band.centre), "pi+ff+zpetc",
                              design=design, stage=ctx.stage, iterations=trials, seed=seed + 1,
                              feedback="integral", cutoff_frequency=60.0,
                              gain_schedule="harmonic"))
    elif design.hysteresis_kind == "bouc-wen" and design.hysteresis is not None:
        # behind the zero-phase ZV shaper (the same models), Q at 120 Hz ("Input shaping")
        st = design.settings
        zero = design_tracking(
            ctx.stage, plant=design.plant, plant_source=design.plant_source, pi=design.pi,
            method=st.pi.method, anti_windup=st.anti_windup, notches=st.notches,
            hysteresis=design.hysteresis, hysteresis_source=design.hysteresis_source,
            hysteresis_play=design.hysteresis_play,
            hysteresis_rest_state=design.hysteresis_rest_state,
            feedforward_structure=design.feedforward_structure, plant_delay=design.plant_delay,
            shaper="zv", shaper_phase="zero")
        runs.append(learn_ilc(ref, "pi+ff+zpetc", design=zero, stage=ctx.stage,
                              iterations=trials, seed=seed, cutoff_frequency=120.0))
        if not ctx.quick:
            runs.append(_gradient_staircase(ctx, design, ref, seed + 1))
    return runs


def _gradient_staircase(ctx: Context, design, ref, seed: int):
    """Learn the staircase as issue 13's target run does.

    As in docs/control.md, "Staircase with the gradient law": the play fitted in the Bouc-Wen
    model, the P path low-passed at 45 Hz, the zero-phase ZV shaper, c = 1, and the gradient
    law (Q 90 Hz, a 30 ms hold, harmonic gain from trial 10, 30 trials). The plant and PI
    are the report's; the Bouc-Wen model with its play is the commands'
    (``--design-play-v fit``, identified on the twin and cached on disk). Full report only:
    30 trials and the identification take 15-45 s.
    """
    from ..control import TrackingOptions, design_tracking, learn_ilc

    options = TrackingOptions(shaper="zv", shaper_phase="zero",
                              feedforward_gain_from="hysteresis", design_play="fit",
                              p_filter_frequency=45.0, design_seed=ctx.seed)
    fitted = design_tracking(ctx.stage, options, plant=design.plant,
                             plant_source=design.plant_source, pi=design.pi)
    return learn_ilc(ref, "pi+ff+zpetc", design=fitted, stage=ctx.stage, iterations=30,
                     seed=seed, law="gradient", cutoff_frequency=90.0, hold=0.03,
                     gain_schedule="harmonic", harmonic_start=10)


def _ilc_label(x) -> tuple[str, str]:
    """Give the table label and the values key of an ILC run."""
    label = f"{x.controller.upper()}+ILC"
    key = x.controller
    extra = []
    if x.feedback != "design":
        extra.append(f"{x.feedback} feedback")
        key += f"/{x.feedback}"
    if x.design is not None and x.design.shaper is not None and x.design.shaper.phase == "zero":
        extra.append("zero-phase ZV shaper")
        key += "/zero-phase"
    if float(np.min(x.final.r)) > 0.0:
        extra.append(f"sine {np.min(x.final.r) * 1e6:.2f}-{np.max(x.final.r) * 1e6:.2f} um")
        key += "/centred"
    if x.gain_schedule != "constant":
        extra.append(f"{x.gain_schedule} gain")
    if x.law != "inverse":
        extra.append(f"{x.law} law, {x.hold * 1e3:g} ms hold")
        key += f"/{x.law}"
        d = x.design
        if d is not None and d.settings.pi.p_filter is not None:
            extra.append(f"P path low-passed at {d.settings.pi.p_filter.frequency:g} Hz")
        if d is not None and d.hysteresis_play:
            extra.append(f"fitted play {d.hysteresis_play:.2f} V")
    return label + (f" ({', '.join(extra)})" if extra else ""), key


def tracking_section(ctx: Context, *, tracking_design: TrackingDesign,
                     plant_fit: TransferFunctionFit, plant_source: str, bouc_wen: BoucWenModel,
                     bouc_wen_source: str) -> Section:
    from ..control import CONTROLLERS
    from ..plotting import plot_ilc, plot_tracking

    design = tracking_design
    sh = design.shaper
    values, comps, figures, tables = {}, [], [], []
    ilc_notes = []
    # the closed-loop runs are cached on disk, keyed by the design's pickle, the reference, the
    # seed, the twin and the code (experiments._cache)
    run_key = {**stage_key(ctx), "design": digest_of(design)}
    for ref_name, table, zoom in (("staircase", "3.3", (3.9, 5.1)), ("sine", "3.4", None)):
        runs = cached("tracking", {**run_key, "reference": ref_name},
                      lambda ref_name=ref_name: _runs(ctx, design, ref_name))
        hand_over()  # between long computations: a figure process that is done takes more
        values[ref_name] = {r.controller: r.metrics.__dict__ for r in runs}
        ilcs = cached("ilc", {**run_key, "reference": ref_name},
                      lambda ref_name=ref_name: _ilc_runs(ctx, design, ref_name))
        hand_over()
        values[f"{ref_name}_ilc"] = {
            _ilc_label(x)[1]: {**x.final.metrics.__dict__, **x.info(),
                               "iterations": [it.as_dict() for it in x.iterations]}
            for x in ilcs}
        rows = []
        for r in runs:
            m = r.metrics
            key = f"vaf_{ref_name}_{r.controller}"
            comps.append(comparison(f"VAF, {ref_name}, {r.controller.upper()}", m.vaf_percent,
                                    key, unit="%"))
            row = [r.controller.upper(), m.vaf_percent, float(THESIS[key]["value"]),
                   m.rms_error, m.max_error, m.steady_state_error]
            # settling, overshoot and ringing are step figures: the staircase's corners only
            if ref_name == "staircase":
                row += [m.settling_time, m.overshoot_percent, m.ringing_percent]
            rows.append(row)
        for x in ilcs:
            m = x.final.metrics
            label = _ilc_label(x)[0]
            row = [label, m.vaf_percent, None, m.rms_error,
                   m.max_error, m.steady_state_error]
            if ref_name == "staircase":
                row += [m.settling_time, m.overshoot_percent, m.ringing_percent]
            rows.append(row)
        # the best on the thesis's own reference (the centred sine is another reference)
        best_ilc = max((x for x in ilcs if "/centred" not in _ilc_label(x)[1]),
                       key=lambda x: x.final.metrics.vaf_percent)
        bm = best_ilc.final.metrics
        ilc_notes.append(
            f"ILC on the {ref_name} ({len(best_ilc.iterations)} trials of at most "
            f"{4 if ctx.quick else 10}, gain "
            f"{best_ilc.gain:g}, zero-phase Butterworth Q at {best_ilc.cutoff_frequency:g} Hz, "
            f"L = the ZPETC of the identified loop, {best_ilc.feedback} feedback): best "
            f"{best_ilc.controller.upper()}+ILC, "
            f"VAF {bm.vaf_percent:.4f} % (trial {best_ilc.best_trial}; without learning "
            f"{best_ilc.iterations[0].vaf_percent:.4f} %), true RMS error "
            f"{bm.rms_error_true * 1e9:.0f} nm (trial 1: "
            f"{best_ilc.iterations[0].rms_error_true * 1e9:.0f} nm); sensor noise estimated "
            f"{best_ilc.noise_rms * 1e9:.0f} nm, measured in-band noise floor "
            f"{best_ilc.inband_noise_floor * 1e9:.0f} nm (white noise alone "
            f"{best_ilc.white_noise_floor * 1e9:.1f} nm); stopped: {best_ilc.stop_reason}.")
        for x in ilcs:
            label, key = _ilc_label(x)
            if "/centred" in key or "/zero-phase" in key:
                xm = x.final.metrics
                step = (f", overshoot {xm.overshoot_percent:.1f} % (target 1 %)"
                        if ref_name == "staircase" else "")
                ilc_notes.append(
                    f"{label}, Q at {x.cutoff_frequency:g} Hz: VAF {xm.vaf_percent:.4f} % "
                    f"(trial {x.best_trial}; without learning "
                    f"{x.iterations[0].vaf_percent:.4f} %), true RMS error "
                    f"{xm.rms_error_true * 1e9:.1f} nm{step}.")
        figures.append((f"ilc_{ref_name}", f"{ref_name}: iterative learning control, error "
                        "per trial beside the noise floor", plot_ilc(ilcs)))
        columns = ["controller", "VAF [%]", "thesis VAF [%]", "RMS error [um]",
                   "max error [um]", "steady-state error [um]"]
        scales = [1.0, 1.0, 1.0, 1e6, 1e6, 1e6]
        if ref_name == "staircase":
            columns += ["settling time [s]", "overshoot [%]", "ringing [%]"]
            scales += [1.0, 1.0, 1.0]
        tables.append({"caption": f"Table {table}: {ref_name}, reference as the experimental "
                       "signal in the VAF; errors from the measured (noisy) output; +ILC: "
                       "after iterative learning over repeated trials (its best trial)",
                       "columns": columns, "scales": scales, "rows": rows})
        figures.append((f"tracking_{ref_name}", f"{ref_name}: the four architectures and their "
                        "errors (Fig. 3.26-3.31)", plot_tracking(runs)))
        if zoom is not None:
            figures.append((f"tracking_{ref_name}_zoom", f"{ref_name}, {zoom[0]:g} to "
                            f"{zoom[1]:g} s (Fig. 3.27)", plot_tracking(runs, zoom=zoom)))
        hand_over(figures)  # drawn while the next runs compute
    literal = _design(ctx, plant_fit, plant_source, bouc_wen, bouc_wen_source, literal=True)
    literal_runs = cached("tracking", {**stage_key(ctx), "design": digest_of(literal),
                                       "reference": "staircase"},
                          lambda: _runs(ctx, literal, "staircase"))
    hand_over()
    values["staircase_literal"] = {r.controller: r.metrics.__dict__ for r in literal_runs}
    rows = []
    for r in literal_runs:
        m0 = r.metrics
        m = values["staircase"][r.controller]
        rows.append([r.controller.upper(), m0.overshoot_percent, m["overshoot_percent"],
                     m0.ringing_percent, m["ringing_percent"], m0.settling_time,
                     m["settling_time"]])
    tables.append({"caption": "Staircase: the thesis's literal structure (no shaper, the "
                   "inverse's voltage added in parallel) against the default (ZVD shaper, "
                   "inverse in series with the PI)",
                   "columns": ["controller", "overshoot, literal [%]", "overshoot [%]",
                               "ringing, literal [%]", "ringing [%]", "settling, literal [s]",
                               "settling [s]"],
                   "rows": rows})
    figures.append(("tracking_staircase_literal_zoom", "staircase, thesis's literal structure, "
                    "3.9 to 5.1 s", plot_tracking(literal_runs, zoom=(3.9, 5.1))))
    best = {k: max(v, key=lambda c: v[c]["vaf_percent"])
            for k, v in values.items() if k in ("staircase", "sine")}
    stair = values["staircase"]
    lit = values["staircase_literal"]
    others = CONTROLLERS[1:]
    shaper_text = ("no input shaper (the identified model has no pole pair damped below 0.3)"
                   if sh is None else
                   f"a ZVD input shaper ({sh.frequency:.1f} Hz, damping {sh.damping:.3f}, from "
                   f"the identified model's least damped pole pair, with {sh.advance_steps} "
                   "samples of preview)")
    return Section(
        key="tracking",
        title="Tracking: PI, PI+FF, PI+ZPETC, PI+FF+ZPETC",
        thesis_ref="3.7, Tables 3.3, 3.4, Fig. 3.21-3.31",
        summary=("Each architecture runs at 10 kHz on the virtual stage with all its "
                 "imperfections (DAC, amplifier limits, hysteresis, creep, noise, ADC), with the "
                 "PI, ZPETC and inverse Bouc-Wen feedforward designed from the identified models: "
                 "the staircase with sharp corners (0 to 120 um) and the 1 Hz sine (0 to 150 um). "
                 f"PI+FF, PI+ZPETC and PI+FF+ZPETC take the reference through {shaper_text}; "
                 "the Bouc-Wen inverse sits in series with the PI, its model state following "
                 "the commanded voltage."),
        values={"metrics": values, "best": best, "design": design.info(),
                "shaper": None if sh is None else sh.info(),
                "resonance_frequency": design.resonance_frequency},
        comparisons=tuple(comps),
        tables=tuple(tables),
        notes=(f"Design models ({design.design_from}, never the twin's own parameters): plant "
               f"{design.plant_source}; feedforward {design.hysteresis_source}.",
               f"Best VAF: {best['staircase'].upper()} on the staircase, {best['sine'].upper()} "
               "on the sine (thesis: PI+FF+ZPETC on both); for this seed only: the next "
               "section gives the margins and their spread over seeds and twin variations.",
               "Staircase corners (Fig. 3.27): PI alone rings while it converges (ringing "
               f"{stair['pi']['ringing_percent']:.1f} % of the step peak to peak, settling "
               f"{stair['pi']['settling_time'] * 1e3:.0f} ms); "
               + ", ".join(f"{c.upper()} {stair[c]['ringing_percent']:.1f} % "
                           f"({stair[c]['settling_time'] * 1e3:.0f} ms)" for c in others)
               + ". Ringing: peak to peak of the true position near the resonance from 10 ms "
               "after a corner, percent of the step.",
               "The thesis's literal structure commands each sharp corner at once: the "
               "resonance rings and ZPETC's inverse saturates the amplifier (overshoot "
               + ", ".join(f"{c.upper()} {lit[c]['overshoot_percent']:.0f} %" for c in others)
               + "); a sharp corner asks any inverse for an unbounded voltage. See "
               "docs/control.md.",
               *ilc_notes),
        figures=tuple(figures),
    )


def ranking_section(ctx: Context) -> Section:
    """Build the section on the ranking of Tables 3.3/3.4 over seeds and twin variations."""
    from ._ranking import TWIN_VARIATIONS, ranking_spread

    if ctx.quick:
        seeds, variations = (ctx.seed, ctx.seed + 1), ("nominal", "no play")
    else:
        seeds, variations = tuple(ctx.seed + i for i in range(5)), tuple(TWIN_VARIATIONS)
    # 30 designs in the full report: each is identified with the quick experiments (30 s
    # chirp, 60 x 10 GA; about 1 s instead of 10 s), which the spread over seeds and twins
    # needs, not the thesis's full-length tests (the report's own design uses those)
    # the closed-loop runs on the designs identified on each variant: cached on disk, keyed by
    # the seeds, the variants, the twin and the code (experiments._cache)
    res = cached("ranking", {**stage_key(ctx), "seeds": seeds, "variations": variations},
                 lambda: ranking_spread(seeds=seeds, variations=variations,
                                        params=ctx.stage.params, quick=True))
    rows = []
    for s in res.summary:
        row = [s["variation"], s["reference"], f"{s['thesis_order_seeds']}/{s['seeds']}",
               s["thesis_order_margin"], s["ff_vs_ffzpetc_gap_min"], s["ff_vs_ffzpetc_gap_max"],
               ", ".join(sorted(set(s["best"]))).upper(),
               s["rms_ratio_min"]["pi+ff"], s["rms_ratio_min"]["pi+zpetc"],
               s["rms_ratio_min"]["pi+ff+zpetc"]]
        rows.append(row)
    sine = [s for s in res.summary if s["reference"] == "sine"]
    stair = [s for s in res.summary if s["reference"] == "staircase"]
    n_runs = len(seeds) * len(variations)
    order_sine = sum(s["thesis_order_seeds"] for s in sine)
    order_stair = sum(s["thesis_order_seeds"] for s in stair)
    min_ratio = min(min(s["rms_ratio_min"].values()) for s in sine)
    margin_sine = max(abs(s["ff_vs_ffzpetc_gap_max"]) for s in sine)
    ring_rows = [[s["variation"], s["ringing_percent_min"]["pi"], s["ringing_percent_max"]["pi"],
                  s["ringing_percent_max"]["pi+ff"], s["ringing_percent_max"]["pi+zpetc"],
                  s["ringing_percent_max"]["pi+ff+zpetc"], s["settling_time_max"]["pi"],
                  s["settling_time_max"]["pi+ff"], s["settling_time_max"]["pi+zpetc"],
                  s["settling_time_max"]["pi+ff+zpetc"]] for s in stair]
    return Section(
        key="tracking_ranking",
        title="Tracking ranking over seeds and twin variations",
        thesis_ref="3.7, Tables 3.3, 3.4",
        summary=(f"The four architectures on the sine and the staircase for seeds "
                 f"{', '.join(map(str, seeds))} on {len(variations)} variant(s) of the twin "
                 f"({', '.join(variations)}); each design identified on its own twin with its "
                 "seed (chirp -> 3rd-order fit, triangle -> Bouc-Wen GA; the quick experiments: "
                 "30 s chirp, 60 x 10 GA), as a user would. "
                 "The ranking is reported as measured, with its margin."),
        values=res.to_dict(),
        tables=(
            {"caption": "Ranking per twin variation: seeds giving Table 3.4's order PI < "
             "PI+ZPETC < PI+FF < PI+FF+ZPETC, its smallest VAF gap (percentage points; "
             "negative: inverted), VAF(PI+FF+ZPETC) - VAF(PI+FF) (min, max), the best "
             "controller(s), and the smallest RMS error ratio PI / X over the seeds",
             "columns": ["twin", "reference", "thesis order", "margin [%]",
                         "FF+ZPETC - FF min [%]", "FF+ZPETC - FF max [%]", "best",
                         "RMS PI/FF", "RMS PI/ZPETC", "RMS PI/FF+ZPETC"],
             "rows": rows},
            {"caption": "Staircase: ringing (percent of the step, peak to peak) and settling "
             "time (s), largest over the seeds (PI: smallest and largest ringing)",
             "columns": ["twin", "PI ringing min", "PI ringing max", "FF ringing max",
                         "ZPETC ringing max", "FF+ZPETC ringing max", "PI settling",
                         "FF settling", "ZPETC settling", "FF+ZPETC settling"],
             "rows": ring_rows},
        ),
        notes=(f"Sine: Table 3.4's order holds in {order_sine} of {n_runs} runs, but PI+FF+ZPETC "
               f"and PI+FF differ by at most {margin_sine:.4f} percentage points of VAF: a tie "
               "at the sensor-noise floor, not a ranking. What is robust: each of PI+FF, "
               f"PI+ZPETC and PI+FF+ZPETC cuts PI's RMS error at least {min_ratio:.1f} times.",
               f"Staircase: Table 3.3's order holds in {order_stair} of {n_runs} runs; PI+FF "
               "has the best VAF."),
    )

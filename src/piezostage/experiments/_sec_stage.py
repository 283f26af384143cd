"""Report section: the virtual stage itself (thesis 3.2, 3.8): stroke, hysteresis, Eq. (3.1)."""

from __future__ import annotations

import numpy as np

from .. import signals
from .._frozen import frozen
from ..hysteresis import loop_width
from ._reproduce import Context, Section, comparison
from ._thesis import THESIS

__all__ = ["StageOutputs", "stage_section"]


@frozen
class StageOutputs:
    stage_stroke: float  # m, the twin's stroke at 150 V


def stage_section(ctx: Context) -> tuple[Section, StageOutputs]:
    from ..plotting import plot_demo
    from ._demo import DemoResult

    stage = ctx.stage
    p = stage.params
    step = stage.simulate(signals.step(amplitude=p.voltage_max - p.voltage_min,
                                       offset=p.voltage_min, step_time=0.1, duration=1.1).values,
                          seed=ctx.seed)
    tri = stage.simulate(signals.triangle(duration=4.0, cycles=2).values, seed=ctx.seed + 1)
    stroke = float(np.mean(step.y[-1000:]) - np.mean(step.y[:1000]))
    last = tri.t >= 2.0
    width = loop_width(tri.u[last], tri.y[last])
    gain = float(np.real(stage.nominal_model(0)))
    eq31_stroke = float(THESIS["plant_dc_gain"]["value"]) * p.voltage_max
    demo = DemoResult(step=step, triangle=tri, stroke=stroke, loop_width=width,
                      step_voltage=p.voltage_max - p.voltage_min)
    return Section(
        key="virtual_stage",
        title="The virtual stage",
        thesis_ref="3.2, 3.8, Fig. 3.2",
        summary=("A digital twin of the set-up of Fig. 3.2: 16-bit DAC, x50 amplifier, Bouc-Wen "
                 "hysteresis, the dynamics of Eq. (3.1), creep, and the inductive sensor with "
                 "noise and a 16-bit ADC, sampled at 10 kHz."),
        values={"stroke": stroke, "loop_width": width, "nominal_gain": gain,
                "bouc_wen_d": stage.hysteresis.d, "bouc_wen_alpha": stage.hysteresis.alpha,
                "bouc_wen_beta": stage.hysteresis.beta, "bouc_wen_gamma": stage.hysteresis.gamma,
                "noise_rms": p.noise_rms, "eq31_stroke": eq31_stroke},
        comparisons=(
            comparison("stroke at 150 V (measured, 1 s after the step)", stroke, "stroke_150v",
                       unit="m", display_unit="um", display_scale=1e6,
                       note="calibrated: the twin's d is set from this figure"),
            comparison("large-signal gain", gain, "plant_dc_gain", unit="m/V",
                       display_unit="um/V", display_scale=1e6,
                       note=f"Eq. (3.1)'s DC gain would give {eq31_stroke * 1e6:.0f} um at "
                       f"{p.voltage_max:g} V; the twin keeps its poles and zeros and takes the "
                       "gain from the measured stroke"),
            comparison("Bouc-Wen alpha", stage.hysteresis.alpha, "bw_alpha",
                       note="Table 3.2's alpha is unbounded or non-monotonic in any sign "
                       "convention with its beta and gamma; see docs/virtual_stage.md"),
        ),
        notes=(f"Hysteresis loop width on the 0-150-0 V triangle: {100 * width:.1f} % of the "
               "range (typical PZT stacks: 10 to 15 %).",),
        figures=(("virtual_stage", "150 V step and the triangle-test hysteresis loop",
                  plot_demo(demo)),),
    ), StageOutputs(stage_stroke=stroke)

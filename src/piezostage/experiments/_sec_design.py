"""Report sections of thesis chapter 2.

Mechanism choice (Table 2.1), the bridge model on the thesis design with each hinge model and
the load line (Table 2.2, 2.4-2.7, Fig. 2.21), and the GA optimisation (2.6).
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

from .._frozen import frozen
from ._reproduce import Context, Section, comparison

if TYPE_CHECKING:
    from ..design import BridgeAnalysis

__all__ = ["BridgeOutputs", "bridge_section", "mechanism_section", "optimisation_section"]

_UM, _MPA, _NUM = 1e6, 1e-6, 1e-6  # display scales: m -> um, Pa -> MPa, N/m -> N/um


def mechanism_section(ctx: Context) -> Section:
    from ..design import THESIS_DECISION

    m = THESIS_DECISION
    res = m.evaluate()
    rows = [[alt, *row, res.totals[alt]] for alt, row in zip(m.alternatives, m.scores, strict=True)]
    return Section(
        key="mechanism_choice",
        title="Mechanism choice",
        thesis_ref="2.1, Table 2.1",
        summary=("Weighted decision matrix of the five amplifier alternatives (scores 1 = worst "
                 "to 5 = best, equal weights as in the thesis)."),
        values={"totals": res.totals, "best": res.best, "weights": list(m.weights)},
        tables=({"caption": "Table 2.1: scores and weighted totals",
                 "columns": ["alternative", *m.criteria, "total"], "rows": rows},),
        notes=(f"Best: {res.best}, as in the thesis (its caption says three alternatives but the "
               "table scores five).",),
    )


@frozen
class BridgeOutputs:
    bridge: BridgeAnalysis  # the thesis design with the default hinge model


def bridge_section(ctx: Context) -> tuple[Section, BridgeOutputs]:
    from ..design import ROTATION_MODELS, THESIS_DESIGN, analyze_bridge
    from ..plotting import plot_load_line

    results = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # validity messages are kept in each analysis
        for model in ROTATION_MODELS:
            results[model] = analyze_bridge(THESIS_DESIGN, rotation_model=model)
    main = analyze_bridge(THESIS_DESIGN)
    mt = main.match
    rows = [[name, a.amplification_ratio, a.input_stiffness, a.bending_stress, a.axial_stress,
             a.total_stress] for name, a in results.items()]
    return Section(
        key="bridge_model",
        title="Bridge amplifier model on the thesis design",
        thesis_ref="2.3-2.7, Table 2.2, Fig. 2.21",
        summary=(f"Pseudo-rigid-body model of the bridge (R = {THESIS_DESIGN.notch_radius * 1e3:g} "
                 f"mm, t = {THESIS_DESIGN.neck_thickness * 1e3:g} mm, b = "
                 f"{THESIS_DESIGN.width * 1e3:g} mm, l_a = {THESIS_DESIGN.arm_length * 1e3:g} mm), "
                 f"rotation model {main.rotation_model}, axial model {main.axial_model}; "
                 "stresses at the stack's full free stroke as in Eq. (2.26)."),
        values={"default": main.as_dict(), "by_rotation_model": {k: a.as_dict()
                                                                for k, a in results.items()}},
        comparisons=(
            comparison("amplification ratio", main.amplification_ratio,
                       "amplification_ratio_analytic",
                       note="ours: distance change of the output blocks / stack elongation; "
                       "see docs/design.md for the thesis's derivation errors"),
            comparison("input stiffness", main.input_stiffness, "input_stiffness", unit="N/m",
                       display_unit="N/um", display_scale=_NUM,
                       note="Eq. (2.16) is a compliance, and half our value is within 1 % of the "
                       "thesis's: a factor-2 difference in the definition; 2.7 prints 119.6 N/um"),
            comparison("bending stress", main.bending_stress, "bending_stress", unit="Pa",
                       display_unit="MPa", display_scale=_MPA,
                       note="at the load-line working stroke; the thesis's value implies a "
                       "smaller stack stroke than its own Fig. 2.21"),
            comparison("axial stress", main.axial_stress, "axial_stress", unit="Pa",
                       display_unit="MPa", display_scale=_MPA,
                       note="Eq. (2.9) loads one hinge with the whole stack force; two arms "
                       "share it"),
            comparison("total stress", main.total_stress, "total_stress", unit="Pa",
                       display_unit="MPa", display_scale=_MPA),
            comparison("working stroke of the stack", mt.working_stroke, "working_stroke",
                       unit="m", display_unit="um", display_scale=_UM, note="load line, Fig. 2.21"),
            comparison("working force", mt.working_force, "working_force", unit="N"),
            comparison("output force (stack force / ratio)", mt.output_force_lossless,
                       "output_force", unit="N",
                       note="the thesis's lossless-lever formula, at our working force"),
            comparison("payload mass (stack force / ratio / g)", mt.payload_mass_lossless,
                       "payload_mass", unit="kg", display_unit="g", display_scale=1e3),
            comparison("blocked output force", mt.output_force, None, unit="N",
                       note="what the output can hold against the mechanism's own stiffness "
                       "(no thesis value)"),
            comparison("payload mass from the blocked force", mt.payload_mass, None, unit="kg",
                       display_unit="g", display_scale=1e3),
        ),
        tables=({"caption": "Each rotational-stiffness model (axial: "
                 f"{main.axial_model})",
                 "columns": ["rotation model", "ratio", "K_in [N/um]", "bending [MPa]",
                             "axial [MPa]", "total [MPa]"],
                 "scales": [1.0, 1.0, _NUM, _MPA, _MPA, _MPA], "rows": rows},),
        notes=(
            *main.warnings,
            f"Ideal (rigid-hinge) ratio cot(alpha) = {main.ideal_ratio:.2f}; the optimum angle "
            f"for these hinges is {math.degrees(main.optimum_alpha):.2f} deg "
            f"(ratio {main.optimum_ratio:.2f}).",
        ),
        figures=(("load_line", "Load line of the stack against the mechanism's input stiffness "
                  "(Fig. 2.21)", plot_load_line(main)),),
    ), BridgeOutputs(bridge=main)


def optimisation_section(ctx: Context) -> Section:
    from ..design import THESIS_DESIGN as td
    from ..design import optimize_bridge
    from ..plotting import plot_convergence

    pop, gens = (60, 10) if ctx.quick else (200, 20)
    res = optimize_bridge(seed=ctx.seed, population=pop, generations=gens)
    g = res.geometry
    a = res.analysis
    return Section(
        key="optimisation",
        title="GA optimisation of the bridge",
        thesis_ref="2.6, Eq. (2.22)-(2.27), Table 2.2",
        summary=(f"pymoo genetic algorithm, population {pop}, {gens} generations, crossover "
                 f"{res.settings.get('crossover', 0.8)}, seed {ctx.seed}; maximise the ratio "
                 "subject to the stress limit (2.26), K_in < K_pzt (2.27) and the hinge models' "
                 "validity, within the bounds of Eq. (2.22)."),
        values={"result": res.as_dict()},
        comparisons=(
            comparison("optimum amplification ratio", a.amplification_ratio,
                       "amplification_ratio_analytic",
                       note="the thesis's optimum; ours under the same bounds and constraints"),
            comparison("R", g.notch_radius, thesis=td.notch_radius, unit="m", display_unit="mm",
                       display_scale=1e3),
            comparison("t", g.neck_thickness, thesis=td.neck_thickness, unit="m",
                       display_unit="mm", display_scale=1e3),
            comparison("b", g.width, thesis=td.width, unit="m", display_unit="mm",
                       display_scale=1e3),
            comparison("alpha", g.alpha, thesis=td.alpha, unit="rad", display_unit="deg",
                       display_scale=math.degrees(1.0),
                       note="the corrected model favours the smallest angle the bounds allow"),
            comparison("l_a", g.arm_length, thesis=td.arm_length, unit="m", display_unit="mm",
                       display_scale=1e3),
        ),
        tables=({"caption": "Margins on every constraint at the GA optimum (> 0: satisfied)",
                 "columns": ["constraint", "value (SI)", "margin"],
                 "rows": [[k, m["value"], m["margin"]] for k, m in res.margins.items()]},),
        figures=(("ga_convergence", "Best and mean objective per generation",
                  plot_convergence(res)),),
    )

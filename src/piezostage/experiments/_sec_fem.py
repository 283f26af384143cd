"""Report sections: finite-element validation and design verification.

Finite-element validation of the thesis design (2.8: Fig. 2.27-2.31, Eq. 2.31) and the design
verification (3.8, Table 3.5, Fig. 3.32).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._frozen import frozen
from ._cache import cached
from ._reproduce import Context, Section, comparison
from ._thesis import THESIS

if TYPE_CHECKING:
    from ..design import BridgeAnalysis
    from ..fem import StaticResult

__all__ = ["FemOutputs", "fem_section", "verification_section"]


@frozen
class FemOutputs:
    fem_static: StaticResult  # the thesis design at the thesis's voltage


def fem_section(ctx: Context) -> tuple[Section, FemOutputs]:
    from ..design import THESIS_DESIGN, get_material, get_stack
    from ..fem import (
        build_bridge_mesh,
        harmonic_analysis,
        modal_analysis,
        payload_for_frequency,
        static_analysis,
    )
    from ..plotting import plot_fem_frf, plot_fem_modes, plot_fem_static

    geom, mat, stk = THESIS_DESIGN, get_material("al5083"), get_stack("pst150-10x10-20")
    factor = 2.0 if ctx.quick else 1.0
    voltage = float(THESIS["fem_voltage"]["value"])
    identified = ctx.stage.nominal_model
    poles = np.asarray(identified.poles())
    f_id = float(np.abs(poles[np.abs(poles.imag) > 0][0]) / (2 * np.pi))

    def analyses():
        fm = build_bridge_mesh(geom, stk, mesh_size_factor=factor)
        st = static_analysis(geom, mat, stk, voltage=voltage, fmesh=fm)
        mod = modal_analysis(geom, mat, stk, n_modes=6, fmesh=fm)
        bare = harmonic_analysis(geom, mat, stk, modal=mod)
        m_id, mod_id = payload_for_frequency(geom, mat, stk, f_id, fmesh=fm, n_modes=6)
        matched = harmonic_analysis(geom, mat, stk, modal=mod_id)
        return st, mod, bare, m_id, mod_id, matched

    # deterministic analyses of the thesis design: cached on disk (keyed by everything above)
    st, mod, bare, m_id, mod_id, matched = cached(
        "fem", {"geometry": geom, "material": mat, "stack": stk, "mesh_size_factor": factor,
                "voltage": voltage, "identified_frequency": f_id, "n_modes": 6}, analyses)
    return Section(
        key="fem",
        title="Finite-element validation",
        thesis_ref="2.8, Eq. (2.31), Fig. 2.27-2.31",
        summary=(f"gmsh + scikit-fem, quadratic triangles, plane stress with thickness b, quarter "
                 f"model with symmetry ({st.n_nodes} nodes, neck elements t/8 x {factor:g}); the "
                 f"stack as an elastic member with the thermal-strain analogy at {voltage:g} V; "
                 f"modal damping {bare.damping_ratios[0]:.3f} (the resonant poles of Eq. 3.1)."),
        values={"static": st.summary(), "modal_frequencies": mod.frequencies,
                "matched_payload_mass": m_id, "matched_frequencies": mod_id.frequencies,
                "identified_frequency": f_id},
        comparisons=(
            comparison("amplification ratio", st.amplification_ratio, "amplification_ratio_fem",
                       note="same definition (output distance change / stack elongation); "
                       "our block layout is our own (the thesis's figures are missing)"),
            comparison("input block motion", st.input_displacement, "fem_input_displacement",
                       unit="m", display_unit="um", display_scale=1e6,
                       note="the thesis's stack data give a larger stroke"),
            comparison("output distance change", st.output_closing, "fem_output_displacement",
                       unit="m", display_unit="um", display_scale=1e6),
            comparison("peak von Mises stress in a hinge", st.max_von_mises, "max_stress_fem",
                       unit="Pa", display_unit="MPa", display_scale=1e-6),
            comparison("input stiffness", st.input_stiffness, "input_stiffness", unit="N/m",
                       display_unit="N/um", display_scale=1e-6,
                       note="thesis value is the analytic one"),
        ),
        tables=({"caption": "Natural frequencies with the stack (bare mechanism, and with the "
                 "payload that puts the working mode at the identified resonance)",
                 "columns": ["mode", "bare [Hz]", "with payload [Hz]"],
                 "rows": [[i + 1, float(a), float(b)] for i, (a, b) in
                          enumerate(zip(mod.frequencies, mod_id.frequencies, strict=True))]},),
        notes=(f"A payload of {m_id * 1e3:.0f} g on each output block brings the working mode "
               f"from {mod.frequencies[0]:.0f} Hz to the identified {f_id:.1f} Hz: the bare "
               "mechanism is far stiffer than the stage of Eq. (3.1), whose resonance must come "
               "from the moving mass of the set-up.",),
        figures=(("fem_static", f"Deformed shape and von Mises stress at {voltage:g} V "
                  "(Fig. 2.27, 2.29)", plot_fem_static(st)),
                 ("fem_modes", "First mode shapes", plot_fem_modes(mod)),
                 ("fem_frf", "FEM harmonic response beside the identified model (Fig. 2.31, "
                  "3.32)", plot_fem_frf(bare, identified=identified,
                                        extra=[("FEM with matched payload", matched)]))),
    ), FemOutputs(fem_static=st)


def verification_section(ctx: Context, *, bridge: BridgeAnalysis, fem_static: StaticResult,
                         stage_stroke: float) -> Section:
    st = fem_static
    stack_stroke = float(THESIS["stack_stroke_150v"]["value"])
    stage_ratio = stage_stroke / stack_stroke
    th = {k: float(THESIS[f"amplification_ratio_{k}"]["value"])
          for k in ("experiment", "fem", "analytic")}
    th_fem = 100 * (th["fem"] - th["experiment"]) / th["experiment"]
    th_analytic = 100 * (th["analytic"] - th["experiment"]) / th["experiment"]
    def err(r: float, ref: float) -> float:
        return 100 * (r - ref) / ref

    # Table 3.5's columns: ratio and error against the experiment, ours beside the thesis's
    rows = [["virtual stage (calibrated to the experiment)", stage_ratio, 0.0, th["experiment"],
             0.0],
            ["FEM", st.amplification_ratio, err(st.amplification_ratio, stage_ratio),
             th["fem"], th_fem],
            ["analytic (PRBM)", bridge.amplification_ratio,
             err(bridge.amplification_ratio, stage_ratio), th["analytic"], th_analytic]]
    return Section(
        key="design_verification",
        title="Design verification",
        thesis_ref="3.8, Table 3.5",
        summary=("Amplification ratio from the pseudo-rigid-body model, the FEM and the stage's "
                 "stroke at 150 V over the stack's supplier stroke (15.5 um), as in Table 3.5."),
        values={"stage_ratio": stage_ratio, "fem_ratio": st.amplification_ratio,
                "analytic_ratio": bridge.amplification_ratio,
                "fem_error_percent": 100 * (st.amplification_ratio - stage_ratio) / stage_ratio,
                "analytic_error_percent":
                    100 * (bridge.amplification_ratio - stage_ratio) / stage_ratio},
        comparisons=(
            comparison("ratio, stage (stroke / stack stroke)", stage_ratio,
                       "amplification_ratio_experiment",
                       note="the virtual stage is calibrated to the thesis's 153 um, so this "
                       "row reproduces the measurement by construction"),
            comparison("ratio, FEM", st.amplification_ratio, "amplification_ratio_fem"),
            comparison("ratio, analytic", bridge.amplification_ratio,
                       "amplification_ratio_analytic"),
        ),
        tables=({"caption": "Table 3.5: ratio and error against the experiment",
                 "columns": ["source", "ratio", "error [%]", "thesis ratio",
                             "thesis error [%]"], "rows": rows},),
        notes=(f"Against the stage's ratio, the FEM is "
               f"{100 * (st.amplification_ratio - stage_ratio) / stage_ratio:+.1f} % and the "
               f"PRBM {100 * (bridge.amplification_ratio - stage_ratio) / stage_ratio:+.1f} % "
               f"off (thesis: {th_fem:+.1f} % and {th_analytic:+.1f} %). The PRBM treats the blocks as rigid and so "
               "over-predicts; see docs/fem.md for the sweep over 24 designs.",),
    )

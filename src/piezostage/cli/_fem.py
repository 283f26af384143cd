"""``piezostage fem ...``: finite-element validation of the bridge amplifier (thesis 2.8)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from .._errors import ParameterError
from .._validate import check_choice, check_finite, check_integer, check_positive
from ._common import (
    FIGURE,
    JSON_OPTION,
    api_flags,
    emit,
    output_option,
    progress_bar,
    renamed,
    seed_option,
    steps,
)
from ._design import _geometry, _lookup
from ._design_defaults import THESIS_DESIGN_CLI
from ._groups import option_group
from ._main import app

__all__ = ["fem_app"]

fem_app = typer.Typer(
    help="Finite-element validation (thesis 2.8): gmsh mesh, scikit-fem static, modal and "
    "harmonic analyses of the bridge amplifier with its stack; verification, convergence, "
    "FEM vs PRBM.",
    no_args_is_help=True,
)
app.add_typer(fem_app, name="fem")

_JSON = JSON_OPTION
_R = typer.Option(THESIS_DESIGN_CLI["r_mm"], "--r-mm", help="Notch radius R, mm (thesis: 3.97).")
_T = typer.Option(THESIS_DESIGN_CLI["t_mm"], "--t-mm",
                  help="Hinge neck thickness t, mm, 0 < t < 2R (thesis: 0.8).")
_B = typer.Option(THESIS_DESIGN_CLI["b_mm"], "--b-mm", help="Out-of-plane width b, mm (thesis: 6.6).")
_A = typer.Option(THESIS_DESIGN_CLI["alpha_deg"], "--alpha-deg",
                  help="Arm angle to the stack axis, deg, in (0, 90) (thesis: 5.2).")
_LA = typer.Option(THESIS_DESIGN_CLI["la_mm"], "--la-mm",
                   help="Arm length between hinge centres l_a, mm (thesis: 30).")
_MAT = typer.Option("al5083", "--material", help="Mechanism material name (see design analyze).")
_STK = typer.Option("pst150-10x10-20", "--stack", help="Piezo stack name (see design analyze).")
_MATFILE = typer.Option(None, "--materials-file",
                        help="TOML with [material.NAME] / [stack.NAME] tables (SI units).")
_VOLT = typer.Option(120.0, "--voltage-v", help="Stack voltage, V (thesis: 120).")
_MSF = typer.Option(1.0, "--mesh-size-factor",
                    help="Scales every element size, dimensionless (1: t/8 at the necks).")
_PLANE = typer.Option("stress", "--plane", help="2-D idealisation: stress|strain.")
_QUARTER = typer.Option(True, "--quarter/--full",
                        help="Quarter model with symmetry conditions, or the full bridge.")
_MOUNT = typer.Option("symmetric", "--mounting",
                      help="symmetric (rigid-body constraints only) | output-fixed (full model: "
                      "lower output block clamped).")

_OUT_L = typer.Option(5.0, "--output-half-length-mm",
                      help="Half length of each output block, mm (default 5).")
_UP_L = typer.Option(10.0, "--upright-length-mm",
                     help="Length along x of the input block's upright, mm (default 10).")
_TONGUE = typer.Option(None, "--tongue-half-height-mm",
                       help="Half height of the input block's tongue, mm (default: half the "
                       "stack width).")
_LAND = typer.Option(0.5, "--land-mm", help="Full-thickness strip between a notch and a block "
                     "face, mm (default 0.5).")
_MARGIN = typer.Option(1.0, "--margin-mm", help="Block material beyond the strip edges, mm "
                       "(default 1).")
_GAP = typer.Option(0.5, "--gap-mm", help="Smallest clearance between unjoined parts, mm "
                    "(default 0.5).")

_SI_NAMES = {"notch_radius": ("--r-mm", 1e3), "neck_thickness": ("--t-mm", 1e3),
             "width": ("--b-mm", 1e3), "alpha": ("--alpha-deg", 180.0 / math.pi),
             "arm_length": ("--la-mm", 1e3),
             "output_half_length": ("--output-half-length-mm", 1e3),
             "upright_length": ("--upright-length-mm", 1e3),
             "tongue_half_height": ("--tongue-half-height-mm", 1e3),
             "land": ("--land-mm", 1e3), "margin": ("--margin-mm", 1e3), "gap": ("--gap-mm", 1e3)}


def _fem_layout(output_half_length_mm, upright_length_mm, tongue_half_height_mm, land_mm,
                margin_mm, gap_mm):
    from ..fem import FemLayout

    vals = {"--output-half-length-mm": output_half_length_mm,
            "--upright-length-mm": upright_length_mm, "--land-mm": land_mm,
            "--margin-mm": margin_mm, "--gap-mm": gap_mm}
    if tongue_half_height_mm is not None:
        vals["--tongue-half-height-mm"] = tongue_half_height_mm
    for flag, v in vals.items():
        check_positive(flag, v, unit="mm")
    return FemLayout(
        output_half_length=output_half_length_mm * 1e-3, upright_length=upright_length_mm * 1e-3,
        tongue_half_height=(None if tongue_half_height_mm is None
                            else tongue_half_height_mm * 1e-3),
        land=land_mm * 1e-3, margin=margin_mm * 1e-3, gap=gap_mm * 1e-3)


def _setup(r_mm, t_mm, b_mm, alpha_deg, la_mm, material, stack, materials_file, plane,
           mounting, quarter, mesh_size_factor, fem_layout=None):
    from ..fem import bridge_layout

    geom = _geometry(r_mm, t_mm, b_mm, alpha_deg, la_mm)
    mat, stk = _lookup(material, stack, materials_file)
    check_choice("--plane", plane, ("stress", "strain"))
    check_choice("--mounting", mounting, ("symmetric", "output-fixed"))
    if mounting == "output-fixed" and quarter:
        raise ParameterError("--mounting", mounting, "symmetric with --quarter (use --full for "
                             "output-fixed)")
    msf = check_positive("--mesh-size-factor", mesh_size_factor)
    if msf > 8.0:
        raise ParameterError("--mesh-size-factor", msf, "(0, 8]")
    from ..fem import check_mesh_memory

    check_mesh_memory(msf, model="quarter" if quarter else "full", name="--mesh-size-factor")
    try:
        layout = bridge_layout(geom, stk, fem_layout)
    except ParameterError as exc:
        flag, k = _SI_NAMES.get(exc.name, (exc.name, 1.0))
        value = exc.value * k if isinstance(exc.value, float) else exc.value
        raise ParameterError(flag, value, f"{exc.valid} [SI units]") from None
    return geom, mat, stk, layout, ("quarter" if quarter else "full"), msf


_FEM_MODEL_OPTIONS = {
    "r_mm": _R, "t_mm": _T, "b_mm": _B, "alpha_deg": _A, "la_mm": _LA, "material": _MAT,
    "stack": _STK, "materials_file": _MATFILE, "mesh_size_factor": _MSF, "plane": _PLANE,
    "quarter": _QUARTER, "mounting": _MOUNT, "output_half_length_mm": _OUT_L,
    "upright_length_mm": _UP_L, "tongue_half_height_mm": _TONGUE, "land_mm": _LAND,
    "margin_mm": _MARGIN, "gap_mm": _GAP,
}
_FEM_MODEL_TYPES = {
    "r_mm": float, "t_mm": float, "b_mm": float, "alpha_deg": float, "la_mm": float,
    "material": str, "stack": str, "materials_file": Path | None, "mesh_size_factor": float,
    "plane": str, "quarter": bool, "mounting": str, "output_half_length_mm": float,
    "upright_length_mm": float, "tongue_half_height_mm": float | None, "land_mm": float,
    "margin_mm": float, "gap_mm": float,
}
#: the geometry, material, mesh and layout options of ``fem static|modal|harmonic``, as the
#: dict ``fem_model``
with_fem_model = option_group("fem_model", _FEM_MODEL_OPTIONS, _FEM_MODEL_TYPES)


def _model_setup(o: dict):
    """Check the ``fem_model`` options; give (geometry, material, stack, layout, model, msf)."""
    layout = _fem_layout(o["output_half_length_mm"], o["upright_length_mm"],
                         o["tongue_half_height_mm"], o["land_mm"], o["margin_mm"], o["gap_mm"])
    return _setup(o["r_mm"], o["t_mm"], o["b_mm"], o["alpha_deg"], o["la_mm"], o["material"],
                  o["stack"], o["materials_file"], o["plane"], o["mounting"], o["quarter"],
                  o["mesh_size_factor"], layout)


def _plot(fig, path: Path | None) -> None:
    from ..plotting import save_figure

    if path is not None:
        save_figure(fig, path)


def _voltage(v: float, stk) -> float:
    v = check_finite("--voltage-v", v, unit="V")
    if not stk.min_voltage <= v <= stk.max_voltage or v == 0:
        raise ParameterError("--voltage-v", v, f"[{stk.min_voltage:g}, {stk.max_voltage:g}] V, "
                             "non-zero", unit="V")
    return v


@fem_app.command("static")
@with_fem_model
def static(
    voltage_v: float = _VOLT,
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the deformed shape and von "
                                     "Mises stress (Fig. 2.27, 2.29) to this .png/.svg/.pdf."),
    as_json: bool = _JSON,
    fem_model: dict | None = None,
) -> None:
    """Analyse statically at --voltage-v: block motions, amplification ratio, K_in, stresses."""
    from ..fem import build_bridge_mesh, static_analysis

    geom, mat, stk, layout, model, msf = _model_setup(fem_model)
    plane, mounting = fem_model["plane"], fem_model["mounting"]
    v = _voltage(voltage_v, stk)
    with steps("FEM static", ["mesh", "solve"]) as step:
        step("mesh")
        fm = build_bridge_mesh(geom, stk, layout=layout, model=model, mesh_size_factor=msf)
        step("solve")
        res = static_analysis(geom, mat, stk, voltage=v, plane=plane, mounting=mounting, fmesh=fm)
    if plot is not None:
        from ..plotting import plot_fem_static

        _plot(plot_fem_static(res), plot)
    out = res.summary()

    def lines() -> list[str]:
        return [
            f"FEM static, {res.model} model, plane {res.plane}, {res.n_nodes} nodes, "
            f"{res.voltage:g} V",
            f"  amplification ratio   {res.amplification_ratio:.4f}",
            f"  input stiffness       {res.input_stiffness / 1e6:.4f} N/um",
            f"  input displacement    {res.input_displacement * 1e6:.3f} um per block "
            f"(stack elongation {res.stack_elongation * 1e6:.3f} um of "
            f"{res.free_stroke * 1e6:.3f} um free)",
            f"  output displacement   {res.output_displacement * 1e6:.3f} um per block "
            f"(closing {res.output_closing * 1e6:.3f} um)",
            f"  max von Mises         {res.max_von_mises / 1e6:.2f} MPa; per hinge "
            + ", ".join(f"{s / 1e6:.2f}" for s in res.hinge_max_von_mises) + " MPa",
        ]

    emit(out, as_json=as_json, lines=lines)


@fem_app.command("modal")
@with_fem_model
def modal(
    modes: int = typer.Option(6, "--modes", help="Number of modes, 1 to 50."),
    payload_kg: float = typer.Option(0.0, "--payload-kg",
                                     help="Payload mass on each free output block, kg."),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the first mode shapes to this "
                                     ".png/.svg/.pdf."),
    as_json: bool = _JSON,
    fem_model: dict | None = None,
) -> None:
    """Natural frequencies (Hz) and mode shapes of the bridge with its stack."""
    from ..fem import build_bridge_mesh, modal_analysis

    geom, mat, stk, layout, model, msf = _model_setup(fem_model)
    plane, mounting = fem_model["plane"], fem_model["mounting"]
    n = check_integer("--modes", modes, low=1, high=50)
    m = check_positive("--payload-kg", payload_kg, unit="kg", allow_zero=True)
    with steps("FEM modes", ["mesh", "eigenmodes"]) as step:
        step("mesh")
        fm = build_bridge_mesh(geom, stk, layout=layout, model=model, mesh_size_factor=msf)
        step("eigenmodes")
        res = modal_analysis(geom, mat, stk, n_modes=n, plane=plane, mounting=mounting,
                             payload_mass=m, fmesh=fm)
    if plot is not None:
        from ..plotting import plot_fem_modes

        _plot(plot_fem_modes(res), plot)
    out = res.summary()

    def lines() -> list[str]:
        g = out["effective_gain"]
        rows = [f"FEM modes, {res.model} model ({res.mounting}), {res.n_nodes} nodes, payload "
                f"{m:g} kg"]
        rows += [f"  mode {i + 1}: {f:10.2f} Hz   static closing per volt {g[i] * 1e6:+.4f} um/V"
                 for i, f in enumerate(res.frequencies)]
        rows.append(f"  static gain {res.static_gain * 1e6:.4f} um/V")
        return rows

    emit(out, as_json=as_json, lines=lines)


@fem_app.command("harmonic")
@with_fem_model
def harmonic(
    f_max_hz: float = typer.Option(150.0, "--f-max-hz", help="Highest frequency, Hz "
                                   "(thesis Fig. 2.31: 150)."),
    n_frequencies: int = typer.Option(301, "--n-frequencies",
                                      help="Number of frequencies from 0 to --f-max-hz."),
    damping_ratio: float = typer.Option(0.086, "--damping-ratio",
                                        help="Modal damping ratio of every mode, dimensionless "
                                        "(0.086: the resonant poles of Eq. 3.1)."),
    rayleigh_a: float | None = renamed(None, "--rayleigh-a-per-s", "--rayleigh-a",
                                            help="Rayleigh mass coefficient a, 1/s (with "
                                            "--rayleigh-b-s replaces --damping-ratio)."),
    rayleigh_b: float | None = renamed(None, "--rayleigh-b-s", "--rayleigh-b",
                                            help="Rayleigh stiffness coefficient b, s."),
    modes: int = typer.Option(12, "--modes", help="Modes in the superposition, 1 to 50."),
    payload_kg: float = typer.Option(0.0, "--payload-kg",
                                     help="Payload mass on each free output block, kg."),
    match_identified: bool = typer.Option(False, "--match-identified",
                                          help="Also solve with the payload (kg, reported) that "
                                          "puts the working mode at the identified model's "
                                          "resonance (Eq. 3.1, 132 Hz)."),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the FRF beside the identified "
                                     "model (Fig. 3.32) to this .png/.svg/.pdf."),
    as_json: bool = _JSON,
    fem_model: dict | None = None,
) -> None:
    """FRF stack voltage -> closing of the output blocks (m/V), modal superposition."""
    import numpy as np

    from ..fem import build_bridge_mesh, harmonic_analysis, modal_analysis

    geom, mat, stk, layout, model, msf = _model_setup(fem_model)
    plane, mounting = fem_model["plane"], fem_model["mounting"]
    n = check_integer("--modes", modes, low=1, high=50)
    nf = check_integer("--n-frequencies", n_frequencies, low=2, high=100000)
    fmax = check_positive("--f-max-hz", f_max_hz, unit="Hz")
    m = check_positive("--payload-kg", payload_kg, unit="kg", allow_zero=True)
    if (rayleigh_a is None) != (rayleigh_b is None):
        raise ParameterError("--rayleigh-a-per-s/--rayleigh-b-s", (rayleigh_a, rayleigh_b),
                             "both given or neither")
    rayleigh = None
    zeta = None
    if rayleigh_a is not None:
        rayleigh = (check_positive("--rayleigh-a-per-s", rayleigh_a, unit="1/s", allow_zero=True),
                    check_positive("--rayleigh-b-s", rayleigh_b, unit="s", allow_zero=True))
    else:
        zeta = check_positive("--damping-ratio", damping_ratio, allow_zero=True)
        if zeta >= 1.0:
            raise ParameterError("--damping-ratio", zeta, "[0, 1)")
    with steps("FEM harmonic", ["mesh", "eigenmodes", "FRF"]) as step:
        step("mesh")
        fm = build_bridge_mesh(geom, stk, layout=layout, model=model, mesh_size_factor=msf)
        step("eigenmodes")
        mod = modal_analysis(geom, mat, stk, n_modes=n, plane=plane, mounting=mounting,
                             payload_mass=m, fmesh=fm)
        step("FRF")
        res = harmonic_analysis(geom, mat, stk, f_max=fmax, n_frequencies=nf,
                                damping_ratio=zeta, rayleigh=rayleigh, modal=mod)
    out = res.summary()
    matched = None
    identified = None
    if match_identified or plot is not None:
        from ..stage import VirtualStage

        identified = VirtualStage().nominal_model
    if match_identified:
        from ..fem import payload_for_frequency

        poles = np.asarray(identified.poles())
        pair = poles[np.abs(poles.imag) > 0]
        f_id = float(np.abs(pair[0]) / (2 * math.pi))
        with steps("FEM harmonic", ["matching payload"]) as step:
            step("matching payload")
            m_id, mod_id = payload_for_frequency(geom, mat, stk, f_id, fmesh=fm,
                                                 mounting=mounting, plane=plane, n_modes=n)
            matched = harmonic_analysis(geom, mat, stk, f_max=fmax, n_frequencies=nf,
                                        damping_ratio=zeta, rayleigh=rayleigh, modal=mod_id)
        out["identified_frequency"] = f_id
        out["matched_payload_mass"] = m_id
        out["matched_magnitude"] = matched.magnitude
        out["matched_phase"] = matched.phase
        out["matched_natural_frequencies"] = mod_id.frequencies
        w = 2 * math.pi * np.maximum(res.frequency, 1e-6)
        out["identified_magnitude"] = np.abs([complex(identified(1j * wi)) for wi in w])
    if plot is not None:
        from ..plotting import plot_fem_frf

        extra = ([(f"FEM + {out['matched_payload_mass'] * 1e3:.0f} g per output block "
                   f"(working mode at {out['identified_frequency']:.1f} Hz)", matched)]
                 if matched is not None else None)
        _plot(plot_fem_frf(res, identified=identified, extra=extra), plot)

    def lines() -> list[str]:
        i_pk = int(np.argmax(res.magnitude))
        return [
            f"FEM FRF, {mod.model} model ({mod.mounting}), {mod.n_nodes} nodes; {res.damping}",
            "  natural frequencies  " + ", ".join(f"{f:.1f}" for f in mod.frequencies) + " Hz",
            f"  0 Hz gain            {res.magnitude[0] * 1e6:.4f} um/V",
            f"  largest |H| in range {res.magnitude[i_pk] * 1e6:.4f} um/V at "
            f"{res.frequency[i_pk]:.1f} Hz",
            f"  at {res.frequency[-1]:g} Hz          {res.magnitude[-1] * 1e6:.4f} um/V, "
            f"{math.degrees(res.phase[-1]):.2f} deg",
        ] + ([f"  payload for the identified {out['identified_frequency']:.2f} Hz: "
              f"{out['matched_payload_mass'] * 1e3:.1f} g per output block; then 0 Hz "
              f"{matched.magnitude[0] * 1e6:.4f} um/V, peak "
              f"{matched.magnitude.max() * 1e6:.4f} um/V at "
              f"{matched.frequency[int(np.argmax(matched.magnitude))]:.1f} Hz"]
             if matched is not None else [])

    emit(out, as_json=as_json, lines=lines)


@fem_app.command("convergence")
def convergence(
    r_mm: float = _R, t_mm: float = _T, b_mm: float = _B, alpha_deg: float = _A,
    la_mm: float = _LA, material: str = _MAT, stack: str = _STK,
    materials_file: Path | None = _MATFILE, voltage_v: float = _VOLT,
    plane: str = _PLANE, quarter: bool = _QUARTER,
    output_half_length_mm: float = _OUT_L, upright_length_mm: float = _UP_L,
    tongue_half_height_mm: float | None = _TONGUE, land_mm: float = _LAND,
    margin_mm: float = _MARGIN, gap_mm: float = _GAP,
    size_factors: str = typer.Option("2,1.41,1,0.71,0.5,0.35", "--size-factors",
                                     help="Comma-separated mesh size factors, dimensionless "
                                     "(1 = default mesh)."),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write ratio and peak stress against "
                                     "element size to this .png/.svg/.pdf."),
    as_json: bool = _JSON,
) -> None:
    """Mesh refinement study: amplification ratio and peak hinge stress vs element size."""
    from ..fem import convergence_study

    geom, mat, stk, lay, model, _ = _setup(r_mm, t_mm, b_mm, alpha_deg, la_mm, material,
                                           stack, materials_file, plane, "symmetric",
                                           quarter, 1.0, _fem_layout(
                                               output_half_length_mm, upright_length_mm,
                                               tongue_half_height_mm, land_mm, margin_mm,
                                               gap_mm))
    v = _voltage(voltage_v, stk)
    try:
        levels = [float(s) for s in size_factors.split(",") if s.strip()]
    except ValueError:
        raise ParameterError("--size-factors", size_factors, "comma-separated numbers") from None
    if len(levels) < 3 or any(not (0 < s <= 8) or not math.isfinite(s) for s in levels):
        raise ParameterError("--size-factors", size_factors, "at least 3 values in (0, 8]")
    with progress_bar("mesh levels", total=len(levels)) as update, \
            api_flags(size_factors="--size-factors"):
        res = convergence_study(geom, mat, stk, size_factors=levels, voltage=v, model=model,
                                plane=plane, layout=lay.layout, progress=update)
    if plot is not None:
        from ..plotting import plot_fem_convergence

        _plot(plot_fem_convergence(res), plot)
    out = res.summary()

    def lines() -> list[str]:
        rows = [f"mesh convergence ({model} model), ratio and peak hinge von Mises stress:",
                "  factor  neck size [mm]  nodes    ratio     error [%]  stress [MPa]"]
        for f, h, nn, r, s in zip(res.size_factors, res.neck_sizes, res.n_nodes, res.ratios,
                                  res.peak_stresses, strict=True):
            rows.append(f"  {f:6.3g}  {h * 1e3:14.4f}  {nn:6d}  {r:8.5f}  "
                        f"{(r / res.converged_ratio - 1) * 100:9.3f}  {s / 1e6:11.3f}")
        rows.append(f"  extrapolated ratio {res.converged_ratio:.5f} (order "
                    f"{res.observed_order:.2f}), stress {res.converged_stress / 1e6:.3f} MPa; "
                    f"default mesh error {res.default_error * 100:.3f} %")
        return rows

    emit(out, as_json=as_json, lines=lines)


@fem_app.command("verify")
def verify(
    t_over_r: str = typer.Option("0.05,0.1,0.2,0.3,0.5,0.65", "--t-over-r",
                                 help="Comma-separated t/R of the notch hinges, dimensionless."),
    r_mm: float = typer.Option(4.0, "--r-mm", help="Notch radius of the hinge cases, mm."),
    as_json: bool = _JSON,
) -> None:
    """Verification: cantilever vs Euler-Bernoulli/Timoshenko; notch hinges vs beam integral."""
    from ..fem import cantilever, notch_hinge_compliance

    R = check_positive("--r-mm", r_mm, unit="mm") * 1e-3
    try:
        ratios = [float(s) for s in t_over_r.split(",") if s.strip()]
    except ValueError:
        raise ParameterError("--t-over-r", t_over_r, "comma-separated numbers") from None
    if not ratios or any(not (0 < q < 2) for q in ratios):
        raise ParameterError("--t-over-r", t_over_r, "values in (0, 2)")
    cant = cantilever()
    hinges = [notch_hinge_compliance(R, q * R) for q in ratios]
    out = {
        "cantilever": {"fem": cant.fem, "euler_bernoulli": cant.euler_bernoulli,
                       "timoshenko": cant.timoshenko,
                       "error_vs_timoshenko": cant.fem / cant.timoshenko - 1.0,
                       "error_vs_euler_bernoulli": cant.fem / cant.euler_bernoulli - 1.0,
                       "n_nodes": cant.n_nodes},
        "hinges": [{"t_over_r": h.t_over_r, "fem": h.fem, "beam_integral": h.beam_integral,
                    "excess": h.excess, "n_nodes": h.n_nodes} for h in hinges],
    }

    def lines() -> list[str]:
        rows = ["cantilever 100 x 10 x 5 mm, E = 70 GPa, 100 N end shear (tip deflection):",
                f"  FEM {cant.fem * 1e6:.4f} um, Timoshenko {cant.timoshenko * 1e6:.4f} um "
                f"({(cant.fem / cant.timoshenko - 1) * 100:+.3f} %), Euler-Bernoulli "
                f"{cant.euler_bernoulli * 1e6:.4f} um "
                f"({(cant.fem / cant.euler_bernoulli - 1) * 100:+.3f} %)",
                f"notch hinges, R = {R * 1e3:g} mm, rotational compliance FEM vs beam integral:",
                "  t/R    FEM [rad/Nm]   beam integral   FEM more compliant by"]
        rows += [f"  {h.t_over_r:5.3f}  {h.fem:12.5g}  {h.beam_integral:14.5g}  "
                 f"{h.excess * 100:8.2f} %" for h in hinges]
        return rows

    emit(out, as_json=as_json, lines=lines)


@fem_app.command("compare")
def compare(
    designs: int = typer.Option(24, "--designs", help="Number of designs over the GA bounds "
                                "(Eq. 2.22), at least 1."),
    material: str = _MAT, stack: str = _STK, materials_file: Path | None = _MATFILE,
    voltage_v: float = _VOLT, mesh_size_factor: float = _MSF,
    seed: int = seed_option(0),
    plot: Path | None = output_option(FIGURE, None, "--plot", help="Write the PRBM error plots to this "
                                     ".png/.svg/.pdf."),
    as_json: bool = _JSON,
) -> None:
    """FEM vs PRBM (exact, Paros-Weisbord, Schotborgh hinges) over designs in the GA bounds."""
    import numpy as np

    from ..fem import prbm_comparison, sample_designs

    n = check_integer("--designs", designs, low=1, high=500)
    mat, stk = _lookup(material, stack, materials_file)
    v = _voltage(voltage_v, stk)
    msf = check_positive("--mesh-size-factor", mesh_size_factor)
    from ..fem import check_mesh_memory

    check_mesh_memory(msf, name="--mesh-size-factor")
    geoms, refused = sample_designs(n, seed=seed, stack=stk)
    with progress_bar("FEM designs", total=n) as update:
        res = prbm_comparison(geoms, mat, stk, voltage=v, mesh_size_factor=msf, refused=refused,
                              progress=update)
    if plot is not None:
        from ..plotting import plot_fem_comparison

        _plot(plot_fem_comparison(res), plot)
    out = res.summary()

    def lines() -> list[str]:
        head = "  ".join(f"{m[:14]:>14s}" for m in res.models)
        rows = [f"FEM vs PRBM over {n} designs (seed {seed}); PRBM ratio / FEM ratio - 1 [%]:",
                f"   R[mm]  t[mm]  b[mm] a[deg] la[mm]   t/R   FEM ratio  {head}"]
        for i, g in enumerate(res.geometries):
            errs = "  ".join(f"{e * 100:14.2f}" for e in res.ratio_error[i])
            rows.append(f"  {g.notch_radius * 1e3:6.2f} {g.neck_thickness * 1e3:6.3f} "
                        f"{g.width * 1e3:6.2f} {math.degrees(g.alpha):6.2f} "
                        f"{g.arm_length * 1e3:6.2f} {g.t_over_r:6.3f} {res.fem_ratio[i]:10.4f}  "
                        f"{errs}")
        err = np.abs(res.ratio_error)
        rows.append("  mean |error| [%]" + " " * 40 + "  ".join(
            f"{e * 100:14.2f}" for e in err.mean(axis=0)))
        rows.append("  max  |error| [%]" + " " * 40 + "  ".join(
            f"{e * 100:14.2f}" for e in err.max(axis=0)))
        rows.append(f"  {len(res.refused)} candidate designs refused by the layout checks")
        return rows

    emit(out, as_json=as_json, lines=lines)

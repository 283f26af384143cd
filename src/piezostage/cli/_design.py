"""``piezostage design ...``: analyse, optimise and compare bridge amplifier designs (chapter 2)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import typer

from .._errors import ParameterError
from .._validate import check_choice, check_finite, check_positive
from ._common import FIGURE, JSON_OPTION, emit, output_option, progress_bar, seed_option
from ._design_defaults import (
    AXIAL_MODELS,
    DEFAULT_AXIAL_MODEL,
    DEFAULT_ROTATION_MODEL,
    DEFAULT_SAFETY_FACTOR,
    MATERIAL_NAMES,
    ROTATION_MODELS,
    STACK_NAMES,
    THESIS_DESIGN_CLI,
)
from ._main import app

__all__ = ["design_app"]

design_app = typer.Typer(
    help="Mechanism design (thesis chapter 2): analyse a bridge-type amplifier with the "
    "pseudo-rigid-body model, optimise it with a GA, compare alternatives.",
    no_args_is_help=True,
)
app.add_typer(design_app, name="design")

_JSON = JSON_OPTION
_MATERIAL = typer.Option("al5083", "--material",
                         help="Mechanism material: " + ", ".join(MATERIAL_NAMES) + " (or one from "
                         "--materials-file).")
_STACK = typer.Option("pst150-10x10-20", "--stack",
                      help="Piezo stack: " + ", ".join(STACK_NAMES) + " (or one from --materials-file).")
_MATFILE = typer.Option(None, "--materials-file",
                        help="TOML with [material.NAME] / [stack.NAME] tables (SI units).")
_ROT = typer.Option(DEFAULT_ROTATION_MODEL, "--rotation-model",
                    help="Hinge rotational-compliance model: " + "|".join(ROTATION_MODELS) + ".")
_AX = typer.Option(DEFAULT_AXIAL_MODEL, "--axial-model",
                   help="Hinge axial-compliance model: " + "|".join(AXIAL_MODELS) + ".")
_SF = typer.Option(DEFAULT_SAFETY_FACTOR, "--safety-factor",
                   help="Safety factor on the yield strength (Eq. 2.26), dimensionless.")


def _lookup(material: str, stack: str, materials_file: Path | None):
    from ..design import MATERIALS, STACKS, load_materials_toml

    mats, stacks = dict(MATERIALS), dict(STACKS)
    if materials_file is not None:
        if not Path(materials_file).is_file():
            raise ParameterError("--materials-file", str(materials_file), "an existing TOML file")
        m2, s2 = load_materials_toml(materials_file)
        mats.update(m2)
        stacks.update(s2)
    check_choice("--material", material, mats)
    check_choice("--stack", stack, stacks)
    return mats[material], stacks[stack]


def _geometry(r_mm: float, t_mm: float, b_mm: float, alpha_deg: float, la_mm: float):
    from ..design import BridgeGeometry

    check_positive("--r-mm", r_mm, unit="mm")
    check_positive("--t-mm", t_mm, unit="mm")
    check_positive("--b-mm", b_mm, unit="mm")
    check_positive("--la-mm", la_mm, unit="mm")
    a = check_finite("--alpha-deg", alpha_deg, unit="deg")
    if not 0.0 < a < 90.0:
        raise ParameterError("--alpha-deg", alpha_deg, "(0, 90) deg", unit="deg")
    if t_mm >= 2.0 * r_mm:
        raise ParameterError("--t-mm", t_mm, f"(0, 2 x --r-mm) = (0, {2 * r_mm:g}) mm "
                             "(t >= 2R leaves no notch)", unit="mm")
    if la_mm <= 2.0 * r_mm:
        raise ParameterError("--la-mm", la_mm, f"> 2 x --r-mm = {2 * r_mm:g} mm (the two "
                             "notches of an arm would overlap)", unit="mm")
    return BridgeGeometry(notch_radius=r_mm * 1e-3, neck_thickness=t_mm * 1e-3,
                          width=b_mm * 1e-3, alpha=math.radians(a), arm_length=la_mm * 1e-3)


def _warn(msgs) -> None:
    for m in msgs:
        typer.echo(f"warning: {m}", err=True)


@design_app.command("analyze")
def analyze(
    r_mm: float = typer.Option(THESIS_DESIGN_CLI["r_mm"], "--r-mm",
                               help="Notch radius R, mm (thesis: 3.97)."),
    t_mm: float = typer.Option(THESIS_DESIGN_CLI["t_mm"], "--t-mm",
                               help="Hinge neck thickness t, mm, 0 < t < 2R (thesis: 0.8)."),
    b_mm: float = typer.Option(THESIS_DESIGN_CLI["b_mm"], "--b-mm",
                               help="Out-of-plane width b, mm (thesis: 6.6)."),
    alpha_deg: float = typer.Option(THESIS_DESIGN_CLI["alpha_deg"], "--alpha-deg",
                                    help="Arm angle to the stack axis, deg, in (0, 90) "
                                    "(thesis: 5.2)."),
    la_mm: float = typer.Option(THESIS_DESIGN_CLI["la_mm"], "--la-mm",
                                help="Arm length between hinge centres l_a, mm (thesis: 30)."),
    material: str = _MATERIAL,
    stack: str = _STACK,
    materials_file: Path | None = _MATFILE,
    rotation_model: str = _ROT,
    axial_model: str = _AX,
    stroke_um: float | None = typer.Option(None, "--stroke-um",
                                           help="Stack elongation for rotation and stresses, um "
                                           "(default: the working stroke at full voltage)."),
    safety_factor: float = _SF,
    strict: bool = typer.Option(False, "--strict",
                                help="Refuse t/R outside a hinge model's validity range "
                                "(default: warn)."),
    plot: Path | None = output_option(FIGURE, None, "--plot",
                                     help="Write the load-line figure (Fig. 2.21) to this "
                                     ".png/.svg/.pdf."),
    as_json: bool = _JSON,
) -> None:
    """PRBM analysis of a bridge design: ratio, input stiffness, stresses, load line."""
    from ..design import HingeValidityWarning, analyze_bridge

    geom = _geometry(r_mm, t_mm, b_mm, alpha_deg, la_mm)
    check_choice("--rotation-model", rotation_model, ROTATION_MODELS)
    check_choice("--axial-model", axial_model, AXIAL_MODELS)
    check_positive("--safety-factor", safety_factor)
    stroke = None
    if stroke_um is not None:
        stroke = check_positive("--stroke-um", stroke_um, unit="um", allow_zero=True) * 1e-6
    mat, stk = _lookup(material, stack, materials_file)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HingeValidityWarning)
        res = analyze_bridge(geom, mat, stk, rotation_model=rotation_model,
                             axial_model=axial_model, stroke=stroke, safety_factor=safety_factor,
                             strict=strict)
    out = res.as_dict()
    if plot is not None:
        from ..plotting import plot_load_line, save_figure

        save_figure(plot_load_line(res), plot)
        out["plot"] = str(plot)
    if not as_json:
        _warn(res.warnings)

    def lines() -> list[str]:
        m = res.match
        return [
            f"bridge R={r_mm:g} mm t={t_mm:g} mm b={b_mm:g} mm alpha={alpha_deg:g} deg "
            f"l_a={la_mm:g} mm, {mat.name} (E={mat.youngs_modulus / 1e9:g} GPa), {stk.name}",
            f"  hinge models: rotation {rotation_model}, axial {axial_model}; "
            f"K_r = {res.hinge_rotational_stiffness:.4g} N m/rad, "
            f"K_a = {res.hinge_axial_stiffness / 1e6:.4g} N/um",
            f"  amplification ratio {res.amplification_ratio:.4f} (ideal cot(alpha) "
            f"{res.ideal_ratio:.4f}; best angle {math.degrees(res.optimum_alpha):.3f} deg "
            f"-> {res.optimum_ratio:.3f})",
            f"  input stiffness {res.input_stiffness / 1e6:.4g} N/um "
            f"(stack {m.stack_stiffness / 1e6:.4g} N/um: K_in < K_pzt "
            f"{'yes' if m.stiffness_ok else 'NO'})",
            f"  at stack stroke {res.stroke * 1e6:.3g} um: hinge rotation "
            f"{abs(res.hinge_rotation) * 1e3:.4g} mrad, stresses bending "
            f"{res.bending_stress / 1e6:.4g} + axial {res.axial_stress / 1e6:.4g} = "
            f"{res.total_stress / 1e6:.4g} MPa (allowable {res.allowable_stress / 1e6:.4g} MPa)",
            f"  load line: working stroke {m.working_stroke * 1e6:.4g} um at "
            f"{m.working_force:.4g} N; output stroke {m.output_stroke * 1e6:.4g} um",
            f"  output blocked force {m.output_force:.4g} N (payload {m.payload_mass:.4g} kg); "
            f"thesis-style F/R_amp {m.output_force_lossless:.4g} N "
            f"({m.payload_mass_lossless * 1e3:.4g} g)",
        ] + ([f"  figure -> {plot}"] if plot is not None else [])

    emit(out, as_json=as_json, lines=lines)


@design_app.command("optimize")
def optimize(
    seed: int = seed_option(),
    population: int = typer.Option(200, "--population", help="GA population size (thesis: 200)."),
    generations: int = typer.Option(20, "--generations",
                                    help="GA generations (thesis: 20)."),
    crossover: float = typer.Option(0.8, "--crossover",
                                    help="Crossover probability in [0, 1] (thesis: 0.8)."),
    min_stroke_um: float = typer.Option(0.0, "--min-stroke-um",
                                        help="Required output stroke at full voltage, um; 0 = "
                                        "no range constraint (thesis requirement: 200)."),
    material: str = _MATERIAL,
    stack: str = _STACK,
    materials_file: Path | None = _MATFILE,
    rotation_model: str = _ROT,
    axial_model: str = _AX,
    safety_factor: float = _SF,
    no_polish: bool = typer.Option(False, "--no-polish",
                                   help="Skip the SLSQP polish from the GA's best."),
    plot: Path | None = output_option(FIGURE, None, "--plot",
                                     help="Write the convergence figure to this .png/.svg/.pdf."),
    as_json: bool = _JSON,
) -> None:
    """GA maximisation of the amplification ratio under Eq. (2.22)-(2.27) (thesis 2.6)."""
    from ..design import max_output_stroke, optimize_bridge

    check_choice("--rotation-model", rotation_model, ROTATION_MODELS)
    check_choice("--axial-model", axial_model, AXIAL_MODELS)
    if population < 4:
        raise ParameterError("--population", population, "an integer >= 4")
    if generations < 1:
        raise ParameterError("--generations", generations, "an integer >= 1")
    if not 0.0 <= check_finite("--crossover", crossover) <= 1.0:
        raise ParameterError("--crossover", crossover, "[0, 1]")
    check_positive("--min-stroke-um", min_stroke_um, unit="um", allow_zero=True)
    check_positive("--safety-factor", safety_factor)
    mat, stk = _lookup(material, stack, materials_file)
    reach = max_output_stroke(stk)
    if min_stroke_um * 1e-6 > reach:
        raise ParameterError("--min-stroke-um", min_stroke_um, f"[0, {reach * 1e6:.4g}] um (the "
                             f"stack's free stroke {stk.free_stroke * 1e6:.4g} um x cot of the "
                             "smallest arm angle: no design in the bounds reaches more)", unit="um")
    with progress_bar("GA", total=generations) as update:
        res = optimize_bridge(mat, stk, seed=seed, population=population,
                              generations=generations, crossover=crossover,
                              rotation_model=rotation_model, axial_model=axial_model,
                              safety_factor=safety_factor, min_output_stroke=min_stroke_um * 1e-6,
                              polish=not no_polish, progress=update)
    out = res.as_dict()
    if plot is not None:
        from ..plotting import plot_convergence, save_figure

        save_figure(plot_convergence(res), plot)
        out["plot"] = str(plot)

    def lines() -> list[str]:
        g = res.geometry
        a = res.analysis
        h = res.history
        ls = [
            f"GA (seed {seed}, population {population}, {generations} generations, crossover "
            f"{crossover:g}), models {rotation_model}/{axial_model}, {mat.name}, {stk.name}",
            f"  best: R={g.notch_radius * 1e3:.4g} mm t={g.neck_thickness * 1e3:.4g} mm "
            f"b={g.width * 1e3:.4g} mm alpha={math.degrees(g.alpha):.4g} deg "
            f"l_a={g.arm_length * 1e3:.4g} mm",
            f"  amplification ratio {a.amplification_ratio:.4f}, K_in "
            f"{a.input_stiffness / 1e6:.4g} N/um, stress {a.total_stress / 1e6:.4g} MPa, "
            f"output stroke {a.match.output_stroke * 1e6:.4g} um",
            "  margins (>= 0 satisfied): " + ", ".join(
                f"{k} {v['margin']:.3g}" for k, v in res.margins.items()
                if not k.startswith("bound_")),
            "  history best ratio: " + " ".join(f"{v:.3f}" for v in h["best_ratio"]),
        ]
        if res.polish:
            p = res.polish
            ls.append(f"  SLSQP polish: ratio {p['ratio']:.4f} (gain {p['improvement']:.2e}); "
                      f"GA optimum {'is' if p['ga_local_optimum'] else 'is NOT'} a local optimum "
                      f"(tolerance 1e-3)")
        if plot is not None:
            ls.append(f"  figure -> {plot}")
        return ls

    emit(out, as_json=as_json, lines=lines)


@design_app.command("compare")
def compare(
    config: Path | None = typer.Option(None, "--config",
                                       help="Decision-matrix TOML (criteria, weights, [scores]); "
                                       "default: thesis Table 2.1."),
    as_json: bool = _JSON,
) -> None:
    """Weighted decision matrix of amplifier alternatives (thesis 2.1, Table 2.1)."""
    from ..design import THESIS_DECISION, load_decision_toml

    dm = THESIS_DECISION if config is None else load_decision_toml(config)
    res = dm.evaluate()
    out = {"criteria": list(dm.criteria), "weights": list(dm.weights),
           "scores": {a: list(r) for a, r in zip(dm.alternatives, dm.scores, strict=True)},
           "totals": res.totals, "normalised": res.normalised, "ranking": list(res.ranking),
           "best": res.best}

    def lines() -> list[str]:
        w = max(len(a) for a in dm.alternatives)
        ls = ["criteria (weight): " + ", ".join(
            f"{c} ({wt:g})" for c, wt in zip(dm.criteria, dm.weights, strict=True))]
        for a in res.ranking:
            ls.append(f"  {a:<{w}}  total {res.totals[a]:g}  ({100 * res.normalised[a]:.0f} %)")
        ls.append(f"best: {res.best}")
        return ls

    emit(out, as_json=as_json, lines=lines)

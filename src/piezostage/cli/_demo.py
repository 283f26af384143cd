"""``piezostage demo``: a quick tour of the virtual stage (step and hysteresis loop)."""

from __future__ import annotations

from pathlib import Path

from ._common import FOLDER, JSON_OPTION, STAGE_CONFIG_OPTION, emit, output_option, seed_option
from ._main import app


@app.command("demo")
def demo(
    out: Path = output_option(FOLDER, Path("demo-out"), "--out", help="Folder for the figure."),
    seed: int = seed_option(),
    config: Path | None = STAGE_CONFIG_OPTION,
    as_json: bool = JSON_OPTION,
) -> None:
    """Step to the stack's maximum voltage and the triangle test on the virtual stage."""
    from ..experiments import run_demo
    from ..plotting import plot_demo, save_figure
    from ..stage import VirtualStage, load_stage_parameters

    res = run_demo(VirtualStage(load_stage_parameters(config)), seed=seed)
    fig_path = save_figure(plot_demo(res), out / "demo.png")
    result = {"stroke": res.stroke, "step_voltage": res.step_voltage,
              "loop_width_percent": 100 * res.loop_width, "figure": str(fig_path)}
    emit(result, as_json=as_json, lines=lambda: [
        "piezostage demo on the virtual stage (a simulation of the thesis's set-up)",
        f"  stroke at {res.step_voltage:g} V: {res.stroke * 1e6:.1f} um (thesis 3.8: 153 um)",
        f"  hysteresis loop width: {100 * res.loop_width:.1f} % of range",
        f"  figure: {fig_path}",
    ])

"""``piezostage export``: write a tracking design as a C controller directory.

The piezoctl runtime, the design as C, its coefficients as JSON, test vectors
(docs/runtime.md).
"""

from __future__ import annotations

from pathlib import Path

import typer

from .._errors import ParameterError
from ._common import FOLDER, JSON_OPTION, STAGE_CONFIG_OPTION, emit, output_option, seed_option
from ._design_inputs import _CONTROLLER_HELP, tracking_design, with_design_options
from ._main import app

__all__ = ["export_command"]


@app.command("export")
@with_design_options
def export_command(
    controller: str = typer.Option("pi+ff+zpetc", "--controller", help=_CONTROLLER_HELP),
    out: Path = output_option(FOLDER, ..., "--out", help="Directory to write piezoctl.h, piezoctl.c, "
                             "piezoctl_params.c, controller.json, vectors.csv and README.txt "
                             "into (created if missing)."),
    seed: int = seed_option(),
    learned_in: Path | None = typer.Option(None, "--learned-in", help="Add a learned "
                                           "feedforward (a track --learned-out file) as a "
                                           "stored table: the runtime adds sample k mod its "
                                           "length to the loop reference."),
    config: Path | None = STAGE_CONFIG_OPTION,
    as_json: bool = JSON_OPTION,
    design_options: dict | None = None,
) -> None:
    """Export a tracking design as a C99 controller for a real-time loop.

    Every design option of `track`; with test vectors from a closed-loop run on the virtual
    stage.
    """
    from ..control import CONTROLLERS
    from ..runtime import export_controller
    from ..stage import VirtualStage, load_stage_parameters

    if controller not in CONTROLLERS:
        raise ParameterError("--controller", controller, "one of: " + ", ".join(CONTROLLERS))
    if out.exists() and not out.is_dir():
        raise ParameterError("--out", str(out), "a directory (or a path to create one)")
    stage = VirtualStage(load_stage_parameters(config))
    learned = None
    if learned_in is not None:
        from ..control import read_learned

        learned = read_learned(learned_in, sample_time=stage.params.sample_time).learned
    design = tracking_design(stage, **design_options)
    res = export_controller(design, controller, out, stage=stage, seed=seed, learned=learned)
    result = {"controller": controller, "out": str(out), "files": [p.name for p in res.files],
              "preview_steps": res.preview_steps, "vector_samples": res.samples,
              "saturated_samples": res.saturated_samples,
              "sample_time": stage.params.sample_time,
              "learned_in": None if learned_in is None else str(learned_in),
              "learned_samples": 0 if learned is None else int(learned.size), **design.info()}

    def lines() -> list[str]:
        return [f"{controller} exported to {out}/: " + ", ".join(p.name for p in res.files),
                f"  preview {res.preview_steps} samples; vectors.csv: {res.samples} samples of "
                f"a closed-loop run on the virtual stage ({res.saturated_samples} saturated)",
                f"  build: cc -std=c99 -O2 -o myloop main.c {out}/piezoctl.c "
                f"{out}/piezoctl_params.c -I{out} -lm   (see {out}/README.txt)"]

    emit(result, as_json=as_json, lines=lines)

"""``piezostage reproduce``: the whole thesis on the virtual stage, as an HTML report."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from ..experiments import reproduce
from ..stage import VirtualStage, load_stage_parameters
from ._common import FOLDER, STAGE_CONFIG_OPTION, emit, output_option, seed_option
from ._main import app


@app.command("reproduce")
def reproduce_cmd(
    out: Path = output_option(FOLDER, Path("report"), "--out", help="Folder for report.html, "
                             "results.json and figures/ (PNG and SVG)."),
    seed: int = seed_option(),
    quick: bool = typer.Option(False, "--quick", help="Shorter records, coarser mesh, smaller "
                               "GAs: under a minute."),
    config: Path | None = STAGE_CONFIG_OPTION,
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (paths and "
                                 "timing) instead of text."),
) -> None:
    """Run the thesis pipeline end to end (design, FEM, identification, hysteresis, control,
    tracking) and write a self-contained report."""
    stage = VirtualStage(load_stage_parameters(config))
    if sys.stderr.isatty() and not as_json:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description:<40}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                      console=Console(stderr=True)) as prog:
            task = prog.add_task("reproducing", total=1)

            def update(done: int, total: int, title: str) -> None:
                prog.update(task, completed=done, total=total, description=title)

            res = reproduce(out, seed=seed, quick=quick, stage=stage, progress=update)
    else:
        res = reproduce(out, seed=seed, quick=quick, stage=stage)
    result = {"report": str(res.report), "results": str(res.results_file),
              "figures": str(res.figure_dir), "sections": len(res.sections),
              "elapsed": res.elapsed, "seed": seed, "quick": quick}
    emit(result, as_json=as_json, lines=lambda: [
        f"reproduced {len(res.sections)} sections in {res.elapsed:.1f} s "
        f"({'quick' if quick else 'full'} run, seed {seed}; virtual stage, not hardware)",
        f"report:  {res.report.resolve()}",
        f"results: {res.results_file.resolve()}",
    ])

"""``piezostage reproduce``: the whole thesis on the virtual stage, as an HTML report."""

from __future__ import annotations

from pathlib import Path

import typer

from .._gc import older_objects_frozen
from ._common import FOLDER, STAGE_CONFIG_OPTION, emit, output_option, progress_bar, seed_option
from ._main import app


@app.command("reproduce")
def reproduce_cmd(
    out: Path = output_option(FOLDER, Path("report"), "--out", help="Folder for report.html, "
                             "results.json and figures/ (PNG; and SVG without --quick)."),
    seed: int = seed_option(),
    quick: bool = typer.Option(False, "--quick", help="Shorter records, coarser mesh, smaller "
                               "GAs: under a minute."),
    config: Path | None = STAGE_CONFIG_OPTION,
    reuse: bool = typer.Option(False, "--reuse", help="Read back the results and figures of "
                               "an earlier --reuse run with the same code, libraries, seed, "
                               "twin and settings instead of computing them again (kept in "
                               "$PIEZOSTAGE_CACHE_DIR/reproduce; default: compute everything)."),
    jobs: int | None = typer.Option(None, "--jobs", min=1, help="Processes computing the "
                                    "steps (2: the design, FEM, hysteresis and ranking "
                                    "sections in a second process; default: 2 on Linux with "
                                    "two cores or more, else 1)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (paths and "
                                 "timing) instead of text."),
) -> None:
    """Run the thesis pipeline end to end and write a self-contained report.

    Design, FEM, identification, hysteresis, control and tracking.
    """
    from ..plotting import FigurePool

    # the figure worker starts first: it imports matplotlib while this process imports the
    # computation (scipy, control, numba; about 1.5 s)
    pool = FigurePool(FigurePool.suggested_workers(), ("png",) if quick else ("png", "svg"))
    try:
        from ..experiments import reproduce
        from ..stage import VirtualStage, load_stage_parameters

        stage = VirtualStage(load_stage_parameters(config))
    except BaseException:
        pool.close()
        raise
    if jobs is None:  # a second process computing beside this one (forked: Linux)
        jobs = 2 if pool.fork else 1
    # what the imports made out of the cycle collector's passes while the pipeline runs (the
    # few full collections of the run walked it all: 0.1 s each)
    with older_objects_frozen(), progress_bar("reproducing", total=1) as update:
        res = reproduce(out, seed=seed, quick=quick, stage=stage, progress=update,
                        workers=pool, reuse=reuse, jobs=jobs)
    result = {"report": str(res.report), "results": str(res.results_file),
              "figures": str(res.figure_dir), "sections": len(res.sections),
              "elapsed": res.elapsed, "seed": seed, "quick": quick}
    emit(result, as_json=as_json, lines=lambda: [
        f"reproduced {len(res.sections)} sections in {res.elapsed:.1f} s "
        f"({'quick' if quick else 'full'} run, seed {seed}; virtual stage, not hardware)",
        f"report:  {res.report.resolve()}",
        f"results: {res.results_file.resolve()}",
    ])

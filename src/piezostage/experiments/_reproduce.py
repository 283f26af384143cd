"""The whole thesis pipeline, end to end, as the sections of one report (``piezostage reproduce``).

Each step is a function ``step(ctx) -> Section`` that runs one part of the thesis on the virtual
stage (and the design and FEM models), and returns its numbers, its comparisons with the thesis's
values (from :data:`~piezostage.experiments._thesis.THESIS`), tables, notes and figures. Steps
share results through ``ctx.store`` (the identified model feeds the controller design, the PRBM
and FEM feed the design verification). :func:`reproduce` runs them, writes every figure as PNG and
SVG, ``results.json`` (every number, SI) and ``report.html`` rendered from ``results.json`` alone.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import math
import multiprocessing
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from .._atomic import atomic_write_bytes, atomic_write_text
from .._json import jsonable
from ..stage import VirtualStage
from ._thesis import THESIS

__all__ = ["STEPS", "Context", "Reproduction", "Section", "Step", "comparison", "reproduce"]

PROVENANCE = (
    "Every measured result in this report comes from piezostage's virtual stage: a simulation "
    "(digital twin) of the thesis's set-up built from the thesis's identified models and "
    "datasheet values, not from hardware. Design and finite-element results come from "
    "piezostage's own models of the thesis's mechanism."
)


@dataclass(frozen=True)
class Section:
    """One section of the report (numbers in SI units).

    Attributes
    ----------
    key : str
        Identifier (the key in ``results.json``).
    title : str
        Heading.
    thesis_ref : str
        Sections, tables and figures of the thesis it reproduces.
    summary : str
        One paragraph.
    values : dict
        Name -> number (SI) or nested dict/list of them.
    comparisons : tuple of dict
        Rows from :func:`comparison`.
    tables : tuple of dict
        Tables (``title``, ``columns``, ``rows``).
    notes : tuple of str
        Remarks (departures from the thesis and why).
    figures : tuple of (str, str, Figure)
        (file name, caption, matplotlib figure).
    """

    key: str
    title: str
    thesis_ref: str
    summary: str = ""
    values: dict[str, Any] = field(default_factory=dict)
    comparisons: tuple[dict[str, Any], ...] = ()
    tables: tuple[dict[str, Any], ...] = ()
    notes: tuple[str, ...] = ()
    figures: tuple[tuple[str, str, Any], ...] = ()  # (name, caption, matplotlib Figure)

    def to_json(self) -> dict[str, Any]:
        """Return the section as it is stored in ``results.json``.

        Returns
        -------
        dict
            The fields; figures by name and caption only.
        """
        return {
            "key": self.key,
            "title": self.title,
            "thesis_ref": self.thesis_ref,
            "summary": self.summary,
            "values": self.values,
            "comparisons": list(self.comparisons),
            "tables": list(self.tables),
            "notes": list(self.notes),
            "figures": [{"name": n, "caption": c} for n, c, _ in self.figures],
        }


def comparison(
    quantity: str,
    ours: float | None,
    thesis_key: str | None = None,
    *,
    thesis: float | None = None,
    unit: str = "",
    display_unit: str | None = None,
    display_scale: float = 1.0,
    note: str = "",
) -> dict[str, Any]:
    """Build a row ours-vs-thesis; the thesis value from :data:`THESIS` by key (or given).

    Parameters
    ----------
    quantity : str
        What is compared.
    ours : float or None
        Our value, SI (in ``unit``).
    thesis_key : str, optional
        Key of :data:`THESIS` holding the thesis's value.
    thesis : float, optional
        The thesis's value, SI, when not taken from :data:`THESIS`.
    unit : str
        SI unit of both values.
    display_unit : str, optional
        Unit shown in the report (default ``unit``).
    display_scale : float
        Factor from ``unit`` to ``display_unit``.
    note : str
        Remark shown beside the row.

    Returns
    -------
    dict
        The row, with ``difference_percent = 100 (ours - thesis) / |thesis|`` (None without
        both values or with a thesis value of 0).

    Examples
    --------
    >>> from piezostage.experiments import comparison
    >>> row = comparison("stroke", 150e-6, thesis=153e-6, unit="m", display_unit="um",
    ...                  display_scale=1e6)
    >>> round(row["difference_percent"], 3)
    -1.961
    """
    if thesis_key is not None:
        thesis = float(THESIS[thesis_key]["value"])
    diff = None
    if ours is not None and thesis not in (None, 0) and math.isfinite(float(ours)):
        diff = 100.0 * (float(ours) - float(thesis)) / abs(float(thesis))
    return {"quantity": quantity, "ours": None if ours is None else float(ours),
            "thesis": None if thesis is None else float(thesis), "unit": unit,
            "display_unit": display_unit if display_unit is not None else unit,
            "display_scale": display_scale, "difference_percent": diff, "note": note}


@dataclass
class Context:
    """What the steps share: settings, the virtual stage, and a store of intermediate results.

    Attributes
    ----------
    seed : int
        Seed of every stochastic step.
    quick : bool
        Quick run (shorter records, smaller GAs).
    stage : VirtualStage
        The twin the steps measure on.
    store : dict
        Intermediate results by name (SI), filled by earlier steps.
    """

    seed: int
    quick: bool
    stage: VirtualStage
    store: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Step:
    """One step of the pipeline.

    Attributes
    ----------
    key : str
        Identifier (the section's key).
    title : str
        Shown in the progress.
    run : callable
        ``run(ctx) -> Section``.
    """

    key: str
    title: str
    run: Callable[[Context], Section]


@dataclass(frozen=True)
class Reproduction:
    """Result of :func:`reproduce`: the results document, the sections, and the files.

    Attributes
    ----------
    results : dict
        The content of ``results.json`` (SI).
    sections : tuple of Section
        In the order run.
    report : Path
        ``report.html``.
    results_file : Path
        ``results.json``.
    figure_dir : Path
        The folder of the figures.
    elapsed : float
        Wall time, s (informative).
    """

    results: dict[str, Any]
    sections: tuple[Section, ...]
    report: Path
    results_file: Path
    figure_dir: Path
    elapsed: float


STEPS: list[Step] = []


@contextlib.contextmanager
def _figure_pool(workers: int, formats: tuple[str, ...]):
    """Yield ``submit(fig) -> result()``: the figure's bytes per format.

    Rendered by ``plotting.render_figure`` in ``workers`` spawned processes (0: here, at once).
    """
    from ..plotting import render_figure

    n = int(workers)
    if n <= 0:
        def here(fig):
            data = render_figure(fig, formats)
            return lambda: data

        yield here
        return
    with concurrent.futures.ProcessPoolExecutor(
            max_workers=n, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield lambda fig: pool.submit(render_figure, fig, formats).result


def reproduce(
    out_dir: str | Path,
    *,
    seed: int = 0,
    quick: bool = False,
    stage: VirtualStage | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    steps: list[Step] | None = None,
    workers: int = 0,
) -> Reproduction:
    """Run the thesis pipeline and write the report.

    Parameters
    ----------
    out_dir : path
        Folder for ``report.html``, ``results.json`` and ``figures/`` (PNG; and SVG in a full
        run).
    seed : int
        Seed of every stochastic step: same seed, same ``results.json``.
    quick : bool
        Shorter records, coarser meshes, smaller GAs (under a minute).
    stage : VirtualStage, optional
        The twin (default ``VirtualStage()``).
    progress : callable, optional
        ``progress(done, total, title)`` before each step and at the end.
    steps : list of Step, optional
        The steps to run (default :data:`STEPS`, the whole thesis in order).
    workers : int
        Processes rendering the figures while the steps compute (``piezostage reproduce``: one
        when a core is idle); 0 (default) renders in this process after each step. The figures
        are pickled to the workers (0.4 s for a quick run's 90 MB). Workers are spawned, so a
        script that passes ``workers > 0`` needs the ``if __name__ == "__main__":`` guard.

    Returns
    -------
    Reproduction
        The results and the files written.
    """
    from ..report import render_html

    t0 = time.perf_counter()
    out = Path(out_dir)
    fig_dir = out / "figures"
    ctx = Context(seed=int(seed), quick=bool(quick), stage=stage or VirtualStage())
    todo = steps if steps is not None else STEPS
    sections = []
    pngs: dict[str, bytes] = {}
    # figures are laid out once and rendered to PNG and SVG from the same figure, in worker
    # processes while the next steps compute (matplotlib rendering is most of a quick run)
    # a quick run renders PNG only (embedded in the page); a full run adds the SVG files
    formats = ("png",) if ctx.quick else ("png", "svg")
    with _figure_pool(workers, formats) as pool:
        pending = []
        for i, step in enumerate(todo):
            if progress is not None:
                progress(i, len(todo), step.title)
            sec = step.run(ctx)
            sections.append(sec)
            for name, _caption, fig in sec.figures:
                pending.append((name, pool(fig)))
        if progress is not None:
            progress(len(todo), len(todo), "rendering figures")
        for name, result in pending:
            data = result()
            for fmt, raw in data.items():
                atomic_write_bytes(fig_dir / f"{name}.{fmt}", raw)
            pngs[name] = data["png"]
    if progress is not None:
        progress(len(todo), len(todo), "done")
    results = jsonable({
        "meta": {"title": "piezostage: reproduction of the thesis on the virtual stage",
                 "version": __version__, "seed": ctx.seed, "quick": ctx.quick,
                 "figure_formats": list(formats),
                 "provenance": PROVENANCE},
        "thesis": THESIS,
        "sections": [s.to_json() for s in sections],
    })
    text = json.dumps(results, indent=1, sort_keys=False)
    results_file = out / "results.json"
    atomic_write_text(results_file, text + "\n")
    # the page is rendered from the file's content, not from the objects
    page = render_html(json.loads(text), pngs)
    report = out / "report.html"
    atomic_write_bytes(report, page.encode("utf-8"))
    return Reproduction(results=results, sections=tuple(sections), report=report,
                        results_file=results_file, figure_dir=fig_dir,
                        elapsed=time.perf_counter() - t0)

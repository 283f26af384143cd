"""The whole thesis pipeline, end to end, as the sections of one report (``piezostage reproduce``).

Each :class:`Step` wraps a function ``step(ctx, *, needed...) -> Section | (Section, outputs)``
that runs one part of the thesis on the virtual stage (and the design and FEM models), and returns
its numbers, its comparisons with the thesis's values (from
:data:`~piezostage.experiments._thesis.THESIS`), tables, notes and figures. What a step passes on
is a frozen dataclass (its ``outputs`` type, one typed field per result); what a step needs are its
keyword parameters, named after those fields (the identified model feeds the controller design,
the PRBM and FEM feed the design verification). :class:`Pipeline` checks, when it is built, that
every input is produced by an earlier step, once, with the same type annotation.
:func:`reproduce` runs the steps, writes every figure as PNG and SVG, ``results.json`` (every
number, SI) and ``report.html`` rendered from ``results.json`` alone.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import inspect
import json
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import field
from pathlib import Path
from typing import Any

import threadpoolctl

from .. import __version__
from .._atomic import atomic_write_bytes, atomic_write_text
from .._errors import ParameterError
from .._frozen import frozen
from .._json import jsonable
from ..plotting import FigurePool
from ..stage import VirtualStage
from ._thesis import THESIS

__all__ = ["Context", "Pipeline", "PipelineError", "Reproduction", "Section", "Step", "comparison",
           "hand_over", "reproduce"]

PROVENANCE = (
    "Every measured result in this report comes from piezostage's virtual stage: a simulation "
    "(digital twin) of the thesis's set-up built from the thesis's identified models and "
    "datasheet values, not from hardware. Design and finite-element results come from "
    "piezostage's own models of the thesis's mechanism."
)


@frozen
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


_HAND_OVER: contextvars.ContextVar[Callable[[list[tuple[str, Any]]], None] | None] = \
    contextvars.ContextVar("piezostage_hand_over", default=None)


def hand_over(figures: Sequence[tuple[str, str, Any]] = ()) -> None:
    """Give :func:`reproduce`'s renderer the figures a step has finished, before it returns.

    A long step calls it with its figures so far, between its computations: they are drawn
    while it computes the rest (the figures still go in its :class:`Section`; each is drawn
    once), and a figure process that has finished takes the figures waiting. Outside
    :func:`reproduce` it does nothing.

    Parameters
    ----------
    figures : sequence of (str, str, Figure)
        ``(name, caption, figure)``, as in :attr:`Section.figures` (none: only the latter).
    """
    sink = _HAND_OVER.get()
    if sink is not None:
        sink([(name, fig) for name, _caption, fig in figures])


@contextlib.contextmanager
def _handing_over_to(pool: FigurePool) -> Iterator[Callable[[str, Any], None]]:
    """Make :func:`hand_over` submit to ``pool`` within.

    Yields ``submit(name, fig)``, which skips a figure handed over before.
    """
    handed: set[int] = set()

    def submit(name: str, fig: Any) -> None:
        if id(fig) not in handed:
            handed.add(id(fig))
            pool.submit(name, fig)

    def sink(figures: list[tuple[str, Any]]) -> None:
        for name, fig in figures:
            submit(name, fig)
        pool.poll()

    token = _HAND_OVER.set(sink)
    try:
        yield submit
    finally:
        _HAND_OVER.reset(token)


@frozen
class Context:
    """The settings every step sees (results between steps pass as their declared outputs).

    Attributes
    ----------
    seed : int
        Seed of every stochastic step.
    quick : bool
        Quick run (shorter records, smaller GAs).
    stage : VirtualStage
        The twin the steps measure on.
    """

    seed: int
    quick: bool
    stage: VirtualStage


class PipelineError(ValueError):
    """The steps of a :class:`Pipeline` do not fit together.

    An input no earlier step produces, an output produced twice, or a type annotation that
    differs between producer and consumer.
    """


@frozen
class Step:
    """One section of the report and the results it passes on.

    Parameters
    ----------
    key, title : str
        The section's key in ``results.json`` and the progress title.
    run : callable
        ``run(ctx, **inputs)``: the first parameter is the :class:`Context`; every further
        parameter (keyword-only) is an input, named after a field of an earlier step's outputs.
        Returns the :class:`Section`, or ``(Section, outputs)`` when ``outputs`` is given.
    outputs : type, optional
        A frozen dataclass: the results this step passes on, one typed field each.
    """

    key: str
    title: str
    run: Callable[..., Any]
    outputs: type | None = None

    def __post_init__(self) -> None:
        if self.outputs is not None and not dataclasses.is_dataclass(self.outputs):
            raise PipelineError(f"step {self.key!r}: outputs must be a dataclass type, "
                                f"got {self.outputs!r}")

    @property
    def inputs(self) -> dict[str, Any]:
        """The inputs, ``name -> annotation`` (the run function's parameters after ``ctx``)."""
        params = list(inspect.signature(self.run).parameters.values())[1:]
        bad = [p.name for p in params if p.kind is not inspect.Parameter.KEYWORD_ONLY]
        if bad:
            raise PipelineError(f"step {self.key!r}: inputs must be keyword-only parameters "
                                f"after ctx: {', '.join(bad)}")
        return {p.name: p.annotation for p in params}

    @property
    def provides(self) -> dict[str, Any]:
        """The outputs, ``name -> annotation`` (the fields of ``outputs``)."""
        if self.outputs is None:
            return {}
        return {f.name: f.type for f in dataclasses.fields(self.outputs)}

    def execute(self, ctx: Context, available: Mapping[str, Any]) -> tuple[Section, Any]:
        """Run the step on the outputs of the earlier ones.

        Parameters
        ----------
        ctx : Context
            Seed, quick mode and the virtual stage.
        available : mapping
            The earlier steps' outputs, field name -> value; the step takes those it names.

        Returns
        -------
        section : Section
        outputs : dataclass or None
            An instance of :attr:`outputs` (None when the step declares none).
        """
        result = self.run(ctx, **{name: available[name] for name in self.inputs})
        if self.outputs is None:
            section, outputs = result, None
        else:
            section, outputs = result
            if not isinstance(outputs, self.outputs):
                raise PipelineError(f"step {self.key!r} returned {type(outputs).__name__}, "
                                    f"not its declared outputs {self.outputs.__name__}")
        if not isinstance(section, Section):
            raise PipelineError(f"step {self.key!r} returned {type(section).__name__}, "
                                "not a Section")
        return section, outputs


def _annotation(a: Any) -> str:
    return a if isinstance(a, str) else getattr(a, "__name__", repr(a))


@frozen
class Pipeline:
    """Steps in run order, checked when built.

    Parameters
    ----------
    steps : sequence of Step
        In run order.

    Raises
    ------
    PipelineError
        A step needs an input that no earlier step provides, two steps provide the same name,
        an input's type annotation differs from the field that provides it, or two steps share
        a key.
    """

    steps: tuple[Step, ...]

    def __init__(self, steps: Sequence[Step]) -> None:
        object.__setattr__(self, "steps", tuple(steps))
        producer: dict[str, tuple[str, Any]] = {}
        keys: set[str] = set()
        for step in self.steps:
            if step.key in keys:
                raise PipelineError(f"two steps have the key {step.key!r}")
            keys.add(step.key)
            for name, ann in step.inputs.items():
                if name not in producer:
                    later = [s.key for s in self.steps if name in s.provides]
                    where = (f"it is produced by the later step {later[0]!r}" if later
                             else "no step produces it")
                    raise PipelineError(f"step {step.key!r} needs {name!r}, which no earlier "
                                        f"step produces ({where})")
                src, src_ann = producer[name]
                if _annotation(ann) != _annotation(src_ann):
                    raise PipelineError(f"step {step.key!r} takes {name!r} as "
                                        f"{_annotation(ann)}, but step {src!r} produces "
                                        f"{_annotation(src_ann)}")
            for name, ann in step.provides.items():
                if name in producer:
                    raise PipelineError(f"steps {producer[name][0]!r} and {step.key!r} both "
                                        f"produce {name!r}")
                producer[name] = (step.key, ann)

    def __iter__(self) -> Iterator[Step]:
        return iter(self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    @property
    def keys(self) -> tuple[str, ...]:
        """The steps' keys, in run order."""
        return tuple(s.key for s in self.steps)

    def sections(self, ctx: Context) -> Iterator[tuple[Step, Section]]:
        """Run the steps in order, each on the outputs of the earlier ones.

        Parameters
        ----------
        ctx : Context
            Seed, quick mode and the virtual stage.

        Yields
        ------
        step : Step
        section : Section
            After each step has run.
        """
        available: dict[str, Any] = {}
        for step in self.steps:
            section, outputs = step.execute(ctx, available)
            if outputs is not None:
                available.update({f.name: getattr(outputs, f.name)
                                  for f in dataclasses.fields(outputs)})
            yield step, section


@frozen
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


def reproduce(
    out_dir: str | Path,
    *,
    seed: int = 0,
    quick: bool = False,
    stage: VirtualStage | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    steps: Sequence[Step] | None = None,
    workers: int | FigurePool = 0,
    reuse: bool = False,
    jobs: int = 1,
) -> Reproduction:
    """Run the thesis pipeline and write the report.

    With ``reuse``, the report's identifications, FEM analyses, closed-loop runs and rendered
    figures of an earlier run with ``reuse`` are read back from the disk cache, keyed by a
    digest of the package's files, the library versions, the seed and the twin
    (``$PIEZOSTAGE_CACHE_DIR``; ``off`` disables it): the same results as computing them
    again, without computing them. By default everything is computed (the identified design
    models that every command shares are cached either way).

    Parameters
    ----------
    out_dir : path
        Folder for ``report.html``, ``results.json`` and ``figures/`` (PNG; and SVG in a full
        run).
    seed : int
        Seed of every stochastic step: same seed, same ``results.json``.
    steps : sequence of Step, optional
        The steps to run, in order (default: :data:`~piezostage.experiments.STEPS`, the whole
        thesis); checked as a :class:`Pipeline` before anything runs.
    quick : bool
        Shorter records, coarser meshes, smaller GAs (under a minute).
    stage : VirtualStage, optional
        The twin (default ``VirtualStage()``).
    progress : callable, optional
        ``progress(done, total, title)`` before each step and at the end.
    steps : list of Step, optional
        The steps to run (default :data:`STEPS`, the whole thesis in order).
    workers : int or FigurePool
        Processes rendering the figures while the steps compute (``piezostage reproduce``:
        :meth:`~piezostage.plotting.FigurePool.suggested_workers`); 0 (default) renders in
        this process after each step. When the steps are done, this process renders the figures no worker has started. On Linux the
        worker is a forked child; elsewhere it is spawned, so a script that passes
        ``workers > 0`` needs the ``if __name__ == "__main__":`` guard. Or an open
        :class:`~piezostage.plotting.FigurePool` (its workers started earlier, e.g. before
        the imports; its formats those of the run: PNG, and SVG in a full run), closed here.
        With ``reuse`` the figures are cached with the report's experiments (see
        :meth:`~piezostage.plotting.FigurePool.use_cache`): a figure identical to one of an
        earlier run, with the same code, is read back instead of drawn.
    reuse : bool
        Read back the results and figures of an identical earlier run (same code, libraries,
        seed, twin and settings) instead of computing them (``piezostage reproduce --reuse``).
    jobs : int
        Processes computing the steps: 1 (default) computes them here in order; 2 (or
        more) forks, after this process's first step, a child that computes the steps of
        :data:`~piezostage.experiments._steps.BESIDE` (those that take nothing from the
        others) and sends back their sections, outputs and figures as each is done, while
        this process computes the rest; every figure is drawn through ``workers``. The same
        ``results.json`` and figures, byte for byte. Computed in one process where a child
        cannot be forked: not on Linux, or after numba's GNU OpenMP loops ran in this
        process (a second run in one process: see ``_beside.can_fork``).

    Returns
    -------
    Reproduction
        The results and the files written.
    """
    from ..report import render_html
    from ._beside import can_fork as beside_steps_ok
    from ._cache import cache_folder, reusing, source_digest
    from ._steps import STEPS

    t0 = time.perf_counter()
    out = Path(out_dir)
    fig_dir = out / "figures"
    ctx = Context(seed=int(seed), quick=bool(quick), stage=stage or VirtualStage())
    todo = steps if isinstance(steps, Pipeline) else Pipeline(STEPS if steps is None else steps)
    sections = []
    pngs: dict[str, bytes] = {}
    # figures are laid out once and rendered to PNG and SVG from the same figure, in worker
    # processes while the next steps compute (matplotlib rendering is most of a quick run)
    # a quick run renders PNG only (embedded in the page); a full run adds the SVG files
    formats = ("png",) if ctx.quick else ("png", "svg")
    # one BLAS thread: the pipeline's linear algebra is on small matrices (4x4 expm in every
    # PI-design cost evaluation, tall skinny SVDs in the fits), where OpenBLAS's extra threads
    # only spin between calls and take the core the steps or the figure worker need
    # (benchmarks/reproduce_speed.py measures both)
    if isinstance(workers, FigurePool):
        pool = workers
        if pool.formats != formats:
            pool.close()
            raise ParameterError("workers", f"FigurePool(formats={pool.formats})",
                                 f"a FigurePool rendering {formats} (this run's formats)")
    else:
        pool = FigurePool(workers, formats)
    # with reuse, an unchanged figure (same data and code) is read back, not drawn again
    folder = cache_folder() if reuse else None
    if folder is not None:
        pool.use_cache(folder / "figures", salt=source_digest())
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        pool.close()
        raise ParameterError("jobs", jobs, "an integer >= 1")
    with (threadpoolctl.threadpool_limits(limits=1, user_api="blas"), pool, reusing(reuse),
          _handing_over_to(pool) as submit):
        if jobs > 1 and beside_steps_ok():
            sections, rendered = _run_beside(todo, ctx, submit, progress,
                                             lambda: dict(pool.results()))
        else:
            run = todo.sections(ctx)
            for i, step in enumerate(todo):
                if progress is not None:
                    progress(i, len(todo), step.title)
                _, sec = next(run)
                sections.append(sec)
                for name, _caption, fig in sec.figures:
                    submit(name, fig)
                pool.poll()  # a step without figures: the figure process may want more
            if progress is not None:
                progress(len(todo), len(todo), "rendering figures")
            rendered = dict(pool.results())
        for name, data in rendered.items():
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


def _run_beside(todo: Pipeline, ctx: Context, submit: Callable[[str, Any], None],
                progress: Callable[[int, int, str], None] | None,
                render_mine: Callable[[], dict[str, dict[str, bytes]]],
                ) -> tuple[list[Section], dict[str, dict[str, bytes]]]:
    """Run ``todo`` in two processes: the steps of ``BESIDE`` in a forked child, the others here.

    Every figure (this process's and, as they arrive, the child's) goes to ``submit``;
    ``render_mine()``, called when every step is done, renders those left. Returns the
    sections in pipeline order and the bytes of every figure.
    """
    import numba

    from ._beside import BesideProcess, beside_steps, can_fork, one_numba_thread
    from ._steps import BESIDE

    apart = beside_steps(todo.steps, BESIDE)
    keys = {s.key for s in apart}
    titles = {s.key: s.title for s in todo}
    done = [0]

    def report(names: Sequence[str]) -> None:
        for title in names:
            if progress is not None:
                progress(done[0], len(todo), title)
            done[0] += 1

    def figures_from_child(figures: list[tuple[str, Any]]) -> None:
        for name, fig in figures:
            submit(name, fig)

    mine: dict[str, Section] = {}
    available: dict[str, Any] = {}
    waiting: list[tuple[str, Any]] = []  # figures made before the fork

    def run_here(step: Step) -> None:
        report([step.title])
        sec, outputs = step.execute(ctx, available)
        if outputs is not None:
            available.update({f.name: getattr(outputs, f.name)
                              for f in dataclasses.fields(outputs)})
        mine[step.key] = sec
        waiting.extend((name, fig) for name, _, fig in sec.figures)

    # the first step here, when it takes nothing, runs before the fork: the twin's compiled
    # kernels and lazily computed states it loads then serve both processes
    main = [s for s in todo if s.key not in keys]
    head = main[:1] if main and not main[0].inputs else []
    for step in head:
        run_here(step)
    def in_one_process():
        for step in todo:
            if step.key not in mine:
                run_here(step)
        for name, fig in waiting:
            submit(name, fig)
        return [mine[s.key] for s in todo], render_mine()

    # nothing to compute apart, or the first step started numba's OpenMP threads: one process
    if not apart or not can_fork():
        return in_one_process()
    try:
        beside = BesideProcess(apart, ctx, figures_from_child)
    except OSError:  # no process to be had (memory, limits): all of it here
        return in_one_process()
    with beside as child:
        base = _HAND_OVER.get()

        def poll_then_hand_over(figures: list[tuple[str, Any]]) -> None:
            report([titles[k] for k in child.poll()])
            if base is not None:
                base(figures)

        token = _HAND_OVER.set(poll_then_hand_over)  # a long step takes the child's figures
        threads = one_numba_thread()  # after the fork (see one_numba_thread)
        try:
            for step in main[len(head):]:
                report([titles[k] for k in
                        child.wait_for([n for n in step.inputs if n not in available])])
                available.update(child.outputs)
                for name, fig in waiting:
                    submit(name, fig)
                waiting.clear()
                run_here(step)
                for name, fig in waiting:
                    submit(name, fig)
                waiting.clear()
                hand_over()  # the child's figures so far, and a figure process done takes more
        finally:
            _HAND_OVER.reset(token)
            numba.set_num_threads(threads)
        for name, fig in waiting:
            submit(name, fig)
        report([titles[k] for k in child.finish()])
        if progress is not None:
            progress(len(todo), len(todo), "rendering figures")
        rendered = render_mine()
    sections = [mine[s.key] if s.key in mine else child.sections[s.key] for s in todo]
    return sections, rendered

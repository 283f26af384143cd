"""Shared pieces of the command-line interface: JSON output, progress bars, output files.

Output files: every option that names a file a command writes is declared with
:func:`output_option` and a kind (:data:`FIGURE`, :data:`RECORD`, :data:`MODEL`, :data:`TABLE`,
:data:`FOLDER`, or a new :class:`OutputKind`). :func:`guard_outputs` (applied by ``main`` to every
command) checks them all before the command runs -- the folder exists and is writable, the suffix
is one the kind knows, the path is not a folder, not under a file, not one of the command's input
files, not another output -- and runs the command in :func:`piezostage._atomic.staged`, so every
file is written to a temporary and renamed only when the whole command has succeeded.
Before that it also refuses, for every command alike, a NaN, an infinity or an absurdly large
number in any numeric option (:func:`check_numbers`) and a missing or empty input file
(:func:`check_inputs`), naming the option.

This module is imported by ``piezostage --help``: keep heavy libraries out of it.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import sys
import tempfile
import types
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import typer

from .._atomic import staged
from .._errors import ParameterError
from .._frozen import frozen
from .._json import jsonable

__all__ = [
    "FIGURE",
    "FOLDER",
    "JSON_OPTION",
    "MODEL",
    "NUMBER_LIMIT",
    "OUTPUT_KINDS",
    "RECORD",
    "SEED_MAX",
    "STAGE_CONFIG_OPTION",
    "TABLE",
    "OutputKind",
    "aliases_of",
    "api_flags",
    "check_inputs",
    "check_numbers",
    "check_outputs",
    "check_record",
    "emit",
    "guard_outputs",
    "hide_aliases",
    "jsonable",
    "output_option",
    "progress_bar",
    "renamed",
    "seed_option",
    "steps",
    "to_json",
    "unit_of",
    "warn",
]

JSON_OPTION = typer.Option(False, "--json", help="Print one JSON object (SI units) instead of text.")
STAGE_CONFIG_OPTION = typer.Option(None, "--config", help="TOML file whose [stage] table overrides "
                                   "the virtual stage's parameters (SI units).")


def to_json(obj: Any) -> str:
    """One-line JSON of ``obj`` (SI units, NaN/inf as null)."""
    return json.dumps(jsonable(obj), sort_keys=False)


# warnings of the running command (set by guard_outputs): printed at once, kept for --json
_WARNINGS: contextvars.ContextVar[list[str] | None] = contextvars.ContextVar(
    "piezostage_warnings", default=None)


def warn(message: str) -> str:
    """Print a plausibility warning and keep it for the command's ``--json`` object.

    One line ``warning: ...`` on stderr now, and in the command's ``--json`` object under
    ``"warnings"`` (added by :func:`emit`). Say what was seen and what to check. Returns the
    line printed.
    """
    line = f"warning: {message}"
    typer.echo(line, err=True)
    collected = _WARNINGS.get()
    if collected is not None:
        collected.append(message)
    return line


def check_record(rec, *, flag: str = "--data", path: Any = None) -> list[str]:
    """Warn about a record that is valid but likely in the wrong units.

    y in um rather than m, t in ms rather than s, u in mV rather than V. Returns the warnings.
    """
    import numpy as np

    where = f"{flag} {path}" if path is not None else flag
    out = []
    y_max = float(np.max(np.abs(rec.y))) if len(rec.y) else 0.0
    if y_max > 1e-2:
        out.append(f"{where}: |y| reaches {y_max:.4g} m, more than a nanopositioner's 1 cm: is "
                   "y in um or mm rather than m? (a column map such as --columns y=3:um "
                   "converts it)")
    dt = float(rec.sample_time)
    if dt > 5e-2:
        out.append(f"{where}: the sample time is {dt:.4g} s ({1 / dt:.3g} Hz sampling), far too "
                   "slow for a piezo stage: is t in ms rather than s? (--columns t=1:ms)")
    u_max = float(np.max(np.abs(rec.u))) if len(rec.u) else 0.0
    if u_max > 1e3:
        out.append(f"{where}: |u| reaches {u_max:.4g} V, beyond the +-1 kV of any piezo "
                   "amplifier: is u in mV rather than V? (--columns u=2:mV)")
    for w in out:
        warn(w)
    return out


def emit(result: dict[str, Any], *, as_json: bool, lines: Callable[[], list[str]]) -> None:
    """Print ``result`` as one JSON object (``--json``) or as the human-readable ``lines()``.

    The warnings of :func:`warn` go into the JSON object under ``"warnings"``.
    """
    collected = _WARNINGS.get()
    if collected:
        have = result.setdefault("warnings", [])
        result["warnings"] = [*have, *(w for w in collected if w not in have)]
    if as_json:
        typer.echo(to_json(result))
    else:
        for line in lines():
            typer.echo(line)


# ---------------------------------------------------------------------------------------------
# progress

# False under --quiet or --json (set by guard_outputs for the running command)
_PROGRESS: contextvars.ContextVar[bool] = contextvars.ContextVar("piezostage_progress",
                                                                 default=True)


@contextlib.contextmanager
def progress_bar(description: str, *, total: float) -> Iterator[Callable[..., None]]:
    """Show a rich progress bar on stderr when it is a terminal.

    Nothing is shown when piped, under ``--json`` or with ``piezostage --quiet``.

    Yields a callback ``update(done, total, description=None)`` (``description`` renames the
    bar, e.g. to the step being run).
    """
    if not (_PROGRESS.get() and sys.stderr.isatty()):
        yield lambda done, total, description=None: None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(TextColumn("{task.description:<28}"), BarColumn(),
                  TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
                  TimeRemainingColumn(), console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task(description, total=total)

        def update(done: float, tot: float, description: str | None = None) -> None:
            if description is None:
                prog.update(task, completed=done, total=tot)
            else:
                prog.update(task, completed=done, total=tot, description=description)

        yield update


@contextlib.contextmanager
def steps(description: str, names: list[str]) -> Iterator[Callable[[str], None]]:
    """Progress over a few named steps: yields ``step(name)``, called as each one starts."""
    with progress_bar(description, total=len(names)) as update:
        yield lambda name: update(names.index(name), len(names), f"{description}: {name}")
        update(len(names), len(names))


@contextlib.contextmanager
def api_flags(**names: str | tuple[str, float, str]) -> Iterator[None]:
    """Report a ParameterError of the API under the CLI flag the user wrote, in the flag's unit.

    ``names`` maps an API parameter to its flag, or to ``(flag, scale, unit)`` for a flag in
    another unit than SI (``x_min=("--x-min-um", 1e6, "um")``: the value and, when the error
    carries an interval, the valid range are restated in um).
    """
    try:
        yield
    except ParameterError as exc:
        if exc.name not in names:
            raise
        spec = names[exc.name]
        if isinstance(spec, str):
            raise ParameterError(spec, exc.value, exc.valid, unit=exc.unit,
                                 bounds=exc.bounds) from None
        from .._validate import interval

        flag, scale, unit = spec
        value = exc.value * scale if isinstance(exc.value, int | float) else exc.value
        valid = exc.valid
        bounds = None
        if exc.bounds is not None:
            lo, hi, lo_open, hi_open = exc.bounds
            bounds = (lo * scale, hi * scale, lo_open, hi_open)
            valid = interval(*bounds, unit=unit)
        raise ParameterError(flag, value, valid, unit=unit, bounds=bounds) from None


# ---------------------------------------------------------------------------------------------
# renamed options (one naming scheme, docs/cli.md): the old name is a hidden alias

# (new, old) pairs registered by renamed(); hide_aliases() hides each old name of an option that
# also has the new one
_RENAMED: set[tuple[str, str]] = set()


def renamed(default: Any, new: str, *old: str, **kwargs: Any) -> Any:
    """Make a typer option named ``new`` that still accepts the ``old`` names, hidden.

    The old names are kept for one release.


    ``renamed(None, "--sample-time-s", "--ts", help="Sample time, s.")`` is
    ``typer.Option(None, "--sample-time-s", "--ts", help=...)`` whose ``--ts`` parses exactly
    as ``--sample-time-s`` but is shown nowhere: not in ``--help``, not in error messages.
    Using an old name prints nothing extra (no deprecation line: scripts that parse stderr or
    ``--json`` keep working unchanged). Every error message -- click's own and every
    ParameterError raised through :func:`api_flags` -- names the option by its NEW name, also
    when the user typed the alias. Other keywords go to ``typer.Option``.

    The hiding is applied to the click command tree by :func:`hide_aliases` (``main`` does it).
    """
    if not new.startswith("--") or not old or any(not o.startswith("-") for o in old):
        raise ValueError(f"renamed({new!r}, {old!r}): give the new long name, then the old names")
    for o in old:
        _RENAMED.add((new, o))
    return typer.Option(default, new, *old, **kwargs)


def aliases_of(param) -> list[str]:
    """List the hidden old names of a click parameter (``renamed``), in declaration order."""
    opts = list(getattr(param, "opts", ()))
    return [o for o in opts if any((n, o) in _RENAMED for n in opts if n != o)]


def _help_record_without_aliases(param, ctx):
    """``param.get_help_record`` with its hidden old names left out of the help line."""
    hidden = param._piezostage_aliases
    opts, secondary = param.opts, param.secondary_opts
    param.opts = [o for o in opts if o not in hidden]
    param.secondary_opts = [o for o in secondary if o not in hidden]
    try:
        return type(param).get_help_record(param, ctx)
    finally:
        param.opts, param.secondary_opts = opts, secondary


def _error_hint_without_aliases(param, ctx=None) -> str:
    """Give click's ``'--a' / '--b'`` hint in usage errors, without the hidden old names."""
    return " / ".join(f"'{o}'" for o in param.opts if o not in param._piezostage_aliases)


def hide_aliases(command) -> None:
    """Hide the old names registered by :func:`renamed` in every option of the click tree.

    Help lines and click's error hints of ``command`` and its subcommands; parsing is
    unchanged.
    """
    subs = getattr(command, "commands", None)
    if subs is not None:
        for sub in subs.values():
            hide_aliases(sub)
        return
    for param in command.params:
        hidden = aliases_of(param)
        if hidden:
            param._piezostage_aliases = tuple(hidden)
            param.get_help_record = types.MethodType(_help_record_without_aliases, param)
            param.get_error_hint = types.MethodType(_error_hint_without_aliases, param)


SEED_MAX = 2**32 - 1  # seeds are 32-bit (what every generator and the C runtime take)


def seed_option(default: int = 0):
    """Make the ``--seed`` option every stochastic command takes."""
    return typer.Option(default, "--seed", help="Seed of every random generator (noise, GA, phases): "
                        "same seed, same numbers.", min=0, max=SEED_MAX)


# ---------------------------------------------------------------------------------------------
# output files


@frozen
class OutputKind:
    """A kind of file a command writes: its metavar in ``--help`` and the suffixes it takes.

    ``folder``: a directory that is created if missing, its parent must exist.
    """

    metavar: str
    suffixes: tuple[str, ...] = ()
    folder: bool = False

    def describe(self) -> str:
        if self.folder:
            return "a folder (created if missing, inside an existing writable folder)"
        if len(self.suffixes) == 1:
            return f"a file name ending in {self.suffixes[0]}"
        return ("a file name ending in " + ", ".join(self.suffixes[:-1]) + " or "
                + self.suffixes[-1])


FIGURE = OutputKind("FIGURE", (".png", ".svg", ".pdf"))
RECORD = OutputKind("RECORD", (".csv", ".mat"))
MODEL = OutputKind("MODEL", (".json",))
TABLE = OutputKind("TABLE", (".csv",))
FOLDER = OutputKind("FOLDER", folder=True)

OUTPUT_KINDS: dict[str, OutputKind] = {k.metavar: k for k in (FIGURE, RECORD, MODEL, TABLE,
                                                              FOLDER)}


def output_option(kind: OutputKind, default: Any, *flags: str, help: str) -> Any:
    """Make a typer option naming a file (or folder) the command writes.

    It is checked by :func:`guard_outputs` before the command runs (``--help`` shows the kind
    as its metavar).
    """
    if OUTPUT_KINDS.setdefault(kind.metavar, kind) != kind:
        raise ValueError(f"output kind {kind.metavar} defined twice")
    return typer.Option(default, *flags, help=help, metavar=kind.metavar)


def _flag(param) -> str:
    longs = [o for o in param.opts if o.startswith("--")]
    return longs[0] if longs else param.opts[0]


def _check_folder(flag: str, shown: str, folder: Path) -> None:
    """``folder`` must exist (not be a file, nor under one) and accept new files."""
    probe = folder
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ParameterError(flag, shown, f"a path in a folder ({str(probe)!r} is a file)")
    if probe != folder:
        raise ParameterError(flag, shown, f"a path in an existing folder ({str(folder)!r} does "
                             "not exist)")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ParameterError(flag, shown, f"a path in a writable folder ({str(folder)!r}: "
                             f"{exc.strerror or exc})") from None


def check_outputs(outputs: list[tuple[str, Any, OutputKind]], inputs: list[tuple[str, Any]]) -> None:
    """Check every output ``(flag, path, kind)`` of one command before it runs.

    ``inputs`` are the command's other ``(flag, value)`` pairs: an output that is the same file
    as one of them (an input record, model or config) is refused. Raises ParameterError naming
    the flag.
    """
    seen: list[tuple[str, Path]] = []
    for flag, value, kind in outputs:
        if value is None:
            continue
        shown = str(value)
        path = Path(value)
        if shown.strip() == "":
            raise ParameterError(flag, shown, kind.describe())
        if kind.folder:
            if path.exists() and not path.is_dir():
                raise ParameterError(flag, shown, f"{kind.describe()}; {shown!r} is a file")
            _check_folder(flag, shown, path if path.exists() else (path.parent or Path(".")))
        else:
            if path.is_dir() or shown.endswith(("/", os.sep)):
                raise ParameterError(flag, shown, f"{kind.describe()}, not a folder")
            if path.suffix.lower() not in kind.suffixes:
                got = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
                raise ParameterError(flag, shown, f"{kind.describe()} ({got})")
            _check_folder(flag, shown, path.parent)
        for other_flag, other in inputs:
            for v in (other if isinstance(other, list | tuple) else [other]):
                if isinstance(v, str | os.PathLike) and str(v) and Path(v).exists() \
                        and path.exists() and os.path.samefile(v, path):
                    raise ParameterError(flag, shown, f"a file other than the input "
                                         f"{other_flag} (it would be overwritten)")
        for other_flag, other_path in seen:
            if other_path.resolve() == path.resolve():
                raise ParameterError(flag, shown, f"a path other than {other_flag}'s")
        seen.append((flag, path))


# no option of any command takes a number beyond this magnitude in its own unit (m, V, Hz, kg,
# N/m, mm, um, s, counts): a larger one is a typo or an overflow waiting to happen
NUMBER_LIMIT = 1e15


def _numbers(value) -> list:
    if isinstance(value, list | tuple):
        return [v for v in value if isinstance(v, int | float) and not isinstance(v, bool)]
    if isinstance(value, int | float) and not isinstance(value, bool):
        return [value]
    return []


# the unit a flag's name ends in (naming scheme: --x-min-um, --f-max-hz, --slew-v-per-s)
_UNITS = {"s": "s", "ms": "ms", "m": "m", "mm": "mm", "um": "um", "nm": "nm", "hz": "Hz",
          "v": "V", "kg": "kg", "deg": "deg", "pa": "Pa", "percent": "%", "n": "N"}


def unit_of(flag: str) -> str:
    """Read the unit named by the end of ``flag``.

    ``--x-min-um``: "um", ``--slew-v-per-s``: "V/s", "" for a dimensionless option.
    """
    parts = flag.lstrip("-").split("-")
    if "per" in parts[1:]:
        i = len(parts) - 1 - parts[::-1].index("per")
        num = []
        for p in reversed(parts[:i]):
            if p not in _UNITS:
                break
            num.insert(0, _UNITS[p])
        den = [_UNITS.get(p, p) for p in parts[i + 1:]]
        return (" ".join(num) or "1") + "/" + " ".join(den)
    return _UNITS.get(parts[-1], "") if len(parts) > 1 else ""


def check_numbers(params: list[tuple[str, Any, Any]]) -> None:
    """Refuse a NaN, an infinity or a number beyond :data:`NUMBER_LIMIT` in a numeric option.

    Each option is ``(flag, value, default)``, checked before a command runs (unless its
    default is itself infinite), naming the flag: every command, every option, one rule.
    """
    for flag, value, default in params:
        infinite_default = any(isinstance(d, float) and not math.isfinite(d)
                               for d in _numbers(default))
        unit = unit_of(flag)
        for v in _numbers(value):
            if isinstance(v, float) and math.isinf(v) and infinite_default:
                continue
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(flag, v, "a finite real number", unit=unit)
            if not abs(v) < NUMBER_LIMIT:
                raise ParameterError(flag, v, f"a real number of magnitude < {NUMBER_LIMIT:g}",
                                     unit=unit)


def check_inputs(inputs: list[tuple[str, Any]]) -> None:
    """Refuse, before a command runs, an input file option naming a missing or empty file.

    Each option is ``(flag, path)``; a folder is left to the command (some inputs are
    folders).
    """
    for flag, value in inputs:
        for v in (value if isinstance(value, list | tuple) else [value]):
            if not isinstance(v, Path):
                continue
            if not v.exists():
                raise ParameterError(flag, str(v), "an existing file (this one does not exist)")
            if v.is_file() and v.stat().st_size == 0:
                raise ParameterError(flag, str(v), "a non-empty file (this one is empty)")


def _one_blas_thread():
    """Limit the BLAS library to one thread while a command runs.

    The commands' dense linear algebra is on small matrices (expm of 4x4 in a PI design, SVDs
    of a few columns in the fits), too small for BLAS threads to share; OpenBLAS's extra
    threads then only spin between calls and take a core from the command's own helper thread
    or figure worker (reproduce --quick's steps: 20.9 s with the default threads, 9.8 s with
    one, fresh processes on a loaded 2-core machine, benchmarks/reproduce_speed.py). 2 ms per
    command.
    """
    import threadpoolctl

    return threadpoolctl.threadpool_limits(limits=1, user_api="blas")


def guard_outputs(command) -> None:
    """Wrap every command of the click tree ``command`` to guard its outputs.

    Its output options are checked before it runs and its files are written only if it
    succeeds (see the module docstring).
    """
    subs = getattr(command, "commands", None)
    if subs is not None:
        for sub in subs.values():
            guard_outputs(sub)
        return
    if getattr(command, "_piezostage_guarded", False):
        return
    invoke = command.invoke

    def guarded_invoke(ctx):
        outputs, inputs, numbers, quiet = [], [], [], False
        for param in ctx.command.params:
            value = ctx.params.get(param.name)
            flag = _flag(param)
            numbers.append((flag, value, getattr(param, "default", None)))
            kind = OUTPUT_KINDS.get(getattr(param, "metavar", None) or "")
            if kind is not None:
                outputs.append((flag, value, kind))
            else:
                inputs.append((flag, value))
            if flag == "--json" and value is True:
                quiet = True
        root = ctx.find_root()
        if root.params.get("quiet"):
            quiet = True
        check_numbers(numbers)
        check_outputs(outputs, inputs)
        check_inputs(inputs)
        token = _PROGRESS.set(not quiet)
        warnings_token = _WARNINGS.set([])
        deliberate = None
        try:
            with staged(), _one_blas_thread():
                try:
                    return invoke(ctx)
                except typer.Exit as exc:
                    # a command that ends with a status of its own (rt run after a safety
                    # stop) has written what it meant to: its files are kept
                    deliberate = exc
        finally:
            _PROGRESS.reset(token)
            _WARNINGS.reset(warnings_token)
        raise deliberate

    command.invoke = guarded_invoke
    command._piezostage_guarded = True

"""The ``piezostage`` command: one typer app with a sub-command (or group) per concept.

Every error a user can cause is printed as one line ``error: ...`` on stderr with exit status 2,
without a traceback; usage errors from the parser are shortened to one line the same way.
"""

from __future__ import annotations

import functools
import gc
import importlib
import sys

import typer

from .. import __version__
from .._errors import PiezostageError
from ._common import guard_outputs, hide_aliases

__all__ = ["app", "leaf_commands", "main"]

# typer vendors click from 0.2x on; reach its exception classes through a public name
_UsageError = typer.BadParameter.__mro__[1]
_ClickException = _UsageError.__mro__[1]

# the cycle collector's first threshold for a command's process (Python's default: 700). A
# command imports about a million objects (scipy, python-control, matplotlib, numba) that live
# as long as the process, and every collection of the oldest generation walks them all: at the
# default thresholds `reproduce --quick` spent 1.1 s of its 7.5 s main-process CPU in 720
# collections, `track` 13 % of a short run. After 100,000 net new container objects, a
# collection is about one per second of Python work: cycles still go, and the memory waiting
# for them stays small (benchmarks/reproduce_speed.py)
_GC_THRESHOLD = (100_000, 10, 10)

app = typer.Typer(
    name="piezostage",
    help="Design, model, identify and control single-axis piezo-driven compliant nanopositioning "
    "stages. SI units everywhere unless a flag's name says otherwise (--alpha-deg).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"piezostage {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bars (they are also off "
                               "under --json and when stderr is not a terminal)."),
) -> None:
    """Piezostage command line."""


# one module per command group; importing it adds its commands to ``app``
_GROUPS = (
    "_control",
    "_export",
    "_design",
    "_fem",
    "_identify",
    "_simulate",
    "_demo",
    "_reproduce",
    "_rt",
)


def _register() -> None:
    for name in _GROUPS:
        importlib.import_module(f"{__package__}.{name}")


_register()


@functools.cache
def _command():
    """Build the click command tree, once per process.

    Every command is guarded (output files checked before it runs, written only if it
    succeeds: see ``_common.guard_outputs``) and the old names of renamed options are hidden
    (``_common.renamed``).
    """
    command = typer.main.get_command(app)
    hide_aliases(command)
    guard_outputs(command)
    _help_flags_default_false(command)
    return command


def _help_flags_default_false(command, names=("-h", "--help")) -> None:
    """Give every command's ``--help`` flag the default False instead of None.

    typer coerces an option's value through a pydantic adapter unless it is already a bool; the
    help flag's default is None, so parsing any sub-command (``piezostage simulate chirp
    --help``) built an adapter for the parent's help flag and imported pydantic (0.1 s of the
    start-up) for nothing. With a bool default the coercion is skipped; the flag's meaning is
    unchanged (False = not given).
    """
    ctx = typer.Context(command, help_option_names=list(names))
    option = command.get_help_option(ctx)
    if option is not None and option.default is None:
        option.default = False
    for sub in getattr(command, "commands", {}).values():
        _help_flags_default_false(sub, names)


def leaf_commands(command=None):
    """Yield ``(path, command)`` for every leaf command of the tree.

    ``path`` is the words that name it, e.g. ``("identify", "tf")``; the tree defaults to the
    guarded one of :func:`_command`. The tests that drive every command's options walk it.

    Parameters
    ----------
    command : click.Command, optional
        The root of the tree.

    Yields
    ------
    (tuple of str, click.Command)
        Each leaf command and its path, depth first.
    """
    command = _command() if command is None else command
    stack = [((), command)]
    while stack:
        path, cmd = stack.pop(0)
        subs = getattr(cmd, "commands", None)
        if subs is None:
            yield path, cmd
        else:
            stack[0:0] = [((*path, name), sub) for name, sub in subs.items()]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    gc.set_threshold(*_GC_THRESHOLD)
    command = _command()
    try:
        rc = command.main(args=argv if argv is not None else sys.argv[1:],
                          prog_name="piezostage", standalone_mode=False)
    except PiezostageError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except _UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":
            # a group called alone (`piezostage`, `piezostage simulate`): its help, as --help
            typer.echo(exc.format_message())
            return 0
        ctx = getattr(exc, "ctx", None)
        where = f" (in '{ctx.command_path}'; see --help)" if ctx is not None else ""
        typer.echo(f"error: {exc.format_message()}{where}", err=True)
        return 2
    except _ClickException as exc:
        typer.echo(f"error: {exc.format_message()}", err=True)
        return 2
    except (typer.Exit, typer.Abort) as exc:
        code = getattr(exc, "exit_code", 1)
        return int(code) if code is not None else 0
    except KeyboardInterrupt:
        typer.echo("error: interrupted", err=True)
        return 130
    return int(rc) if isinstance(rc, int) else 0

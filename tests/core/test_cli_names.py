"""One naming scheme for CLI options (issue 14 point 9): the renamed() helper keeps an old name
as a hidden alias -- it parses exactly as the new name, and is shown in no --help and no error."""

import contextlib
import io

import typer

from piezostage.cli._common import aliases_of, hide_aliases, renamed


def _toy():
    app = typer.Typer(add_completion=False, rich_markup_mode=None)

    @app.command()
    def run(sample_time: float = renamed(1e-4, "--sample-time-s", "--ts", "--dt",
                                         help="Sample time, s.", min=0.0),
            other: int = typer.Option(3, "--other", help="Unrenamed.")) -> None:
        typer.echo(f"{sample_time!r} {other}")

    command = typer.main.get_command(app)
    hide_aliases(command)
    return command


def _run(command, args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            command.main(args=args, prog_name="toy", standalone_mode=False)
        except Exception as exc:  # click's usage errors: their message is what we check
            return out.getvalue(), exc.format_message()
    return out.getvalue(), err.getvalue()


def test_renamed_alias_parses_as_new_name_and_is_hidden():
    command = _toy()
    param = next(p for p in command.params if p.name == "sample_time")
    assert aliases_of(param) == ["--ts", "--dt"]
    assert aliases_of(next(p for p in command.params if p.name == "other")) == []
    assert _run(command, ["--sample-time-s", "0.25"])[0] == "0.25 3\n"
    assert _run(command, ["--ts", "0.25"])[0] == "0.25 3\n"
    assert _run(command, ["--dt", "0.25"])[0] == "0.25 3\n"
    helptext = _run(command, ["--help"])[0]
    assert "--sample-time-s" in helptext and "--other" in helptext
    assert "--ts" not in helptext and "--dt" not in helptext
    # click's own error names the new flag only, whichever name was typed
    for flag in ("--sample-time-s", "--ts"):
        msg = _run(command, [flag, "abc"])[1]
        assert "'--sample-time-s'" in msg and "--ts" not in msg, msg
    # a second pass changes nothing (main may build the tree once, tests again)
    hide_aliases(command)
    assert _run(command, ["--ts", "0.5"])[0] == "0.5 3\n"

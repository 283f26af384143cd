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


# ---------------------------------------------------------------------------------------------
# the whole command tree (as main builds it)

import re  # noqa: E402
import typing  # noqa: E402

import pytest  # noqa: E402

from piezostage.cli._main import leaf_commands, main  # noqa: E402

_TREE = list(leaf_commands())
_ALIASED = [(" ".join(path), cmd, p) for path, cmd in _TREE for p in cmd.params if aliases_of(p)]


def _annotation(cmd, param):
    ann = typing.get_type_hints(cmd.callback).get(param.name)
    args = typing.get_args(ann)
    if typing.get_origin(ann) is list:
        return args[0]
    return next((a for a in args if a is not type(None)), ann) if args else ann


def _sample_value(cmd, param) -> str:
    ann = _annotation(cmd, param)
    return {float: "0.125", int: "3"}.get(ann, "x.csv")


def test_some_options_are_renamed():
    # the simulate/identify/fem renames of naming.md; a tree without any would make the tests
    # below vacuous
    names = {o for _, _, p in _ALIASED for o in aliases_of(p)}
    assert {"--f0", "--f1", "--duration", "--amplitude", "--offset", "--rayleigh-a"} <= names


@pytest.mark.parametrize(("where", "cmd", "param"), _ALIASED,
                         ids=[f"{w} {p.opts[0]}" for w, _, p in _ALIASED])
def test_alias_parses_as_new_name(where, cmd, param):
    value = _sample_value(cmd, param)
    new = param.opts[0]
    parsed = {}
    for flag in [new, *aliases_of(param)]:
        ctx = cmd.make_context(where, [flag, value], resilient_parsing=True)
        parsed[flag] = ctx.params[param.name]
    assert parsed[new] is not None
    assert all(v == parsed[new] for v in parsed.values()), parsed


def test_no_alias_in_any_help(capsys):
    checked = 0
    for path, cmd in _TREE:
        # an old name is hidden in the command that renamed it (another command may still
        # have an option of that name of its own)
        aliases = {o for p in cmd.params for o in aliases_of(p)}
        assert main([*path, "--help"]) == 0
        text = capsys.readouterr().out
        shown = set(re.findall(r"(?<![\w-])--[a-z0-9][a-z0-9-]*", text))
        assert not shown & aliases, (path, shown & aliases)
        assert {p.opts[0] for p in cmd.params if aliases_of(p)} <= shown
        checked += len(aliases)
    assert checked


# Options whose value has a unit end in it (naming.md rule 1). Float options that are really
# dimensionless, each with why:
DIMENSIONLESS = {
    "--crossover": "GA crossover probability",
    "--safety-factor": "ratio of stresses",
    "--mesh-size-factor": "ratio of element size to the default",
    "--damping-ratio": "modal damping ratio zeta",
    "--ilc-gain": "learning gain",
    "--ilc-stop-factor": "ratio of errors",
    "--notch-damping": "notch damping ratio",
    "--notch-depth": "notch depth, a gain ratio",
    "--zero-radius": "radius in the z plane",
    "--n": "Bouc-Wen exponent",
    "--bound": "GA search box of alpha (dimensionless) and beta, gamma (1/V): no one unit",
    "--amplifier-gain": "V/V",
    "--minus-one-margin": "distance in the z plane",
}

_UNIT = r"(s|ms|us|m|mm|um|nm|hz|khz|v|kv|kg|g|n|deg|rad|pa|kpa|mpa|gpa|percent|db|samples)"
_SUFFIX = re.compile(rf"-{_UNIT}(-{_UNIT})*(-per-{_UNIT}(-{_UNIT})*)?$|-per-{_UNIT}$")


def test_unit_bearing_options_end_in_their_unit():
    bad = set()
    for path, cmd in _TREE:
        for p in cmd.params:
            if _annotation(cmd, p) is not float:
                continue
            name = p.opts[0]
            if name in DIMENSIONLESS or _SUFFIX.search(name):
                continue
            bad.add((" ".join(path), name))
    assert not bad, f"float options without a unit suffix (or add to DIMENSIONLESS): {sorted(bad)}"


def test_suffix_rule_itself():
    assert _SUFFIX.search("--stiffness-n-per-m") and _SUFFIX.search("--rayleigh-a-per-s")
    assert _SUFFIX.search("--slew-v-per-s") and _SUFFIX.search("--f-min-hz")
    assert not _SUFFIX.search("--amplitude") and not _SUFFIX.search("--duration")

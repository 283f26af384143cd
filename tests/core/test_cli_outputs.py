"""Every file a command writes goes through one mechanism (cli/_common.py output_option and
guard_outputs): checked before any work, written only when the whole command succeeds.

The bad-output cases are generated from the CLI's own command tree: every option declared as an
output (its metavar is an output kind) of every command, so a new command is covered as soon as
it declares its outputs -- and a Path option named like an output but not declared fails
test_every_output_like_option_is_declared."""

import os
import re
import typing
from pathlib import Path

import pytest
import typer

from piezostage._atomic import atomic_write_text, staged
from piezostage.cli._common import OUTPUT_KINDS
from piezostage.cli._main import app, leaf_commands, main

# a Path option named like one of these writes a file: it must be declared with output_option
_OUTPUT_NAME = re.compile(r"^--(out|output|plot|log|save|report|figure|write|export|dump)(-|$)|-out$")


_TREE = list(leaf_commands(typer.main.get_command(app)))


def _flag(param) -> str:
    return next(o for o in param.opts if o.startswith("--"))


def _annotation(cmd, param):
    hints = typing.get_type_hints(cmd.callback)
    return hints.get(param.name)


def _takes_path(cmd, param) -> bool:
    ann = _annotation(cmd, param)
    return ann is not None and Path in (typing.get_args(ann) or (ann,))


def _outputs():
    for path, cmd in _TREE:
        for p in cmd.params:
            kind = OUTPUT_KINDS.get(p.metavar or "")
            if kind is not None:
                yield " ".join(path), path, cmd, p, kind


_OUTPUTS = list(_outputs())


def _unwritable_folder(tmp_path: Path) -> Path:
    d = tmp_path / "readonly"
    d.mkdir()
    d.chmod(0o555)
    try:
        (d / "probe").touch()
    except OSError:
        return d
    (d / "probe").unlink()  # root ignores the mode bits: use a kernel folder that refuses files
    for cand in (Path("/sys"), Path("/proc")):
        try:
            (cand / "piezostage-probe").touch()
        except OSError:
            return cand
    pytest.skip("no unwritable folder available on this machine")


def _base_args(cmd, tested, tmp_path: Path) -> list[str]:
    """Placeholders for the command's other required options (the check runs before them)."""
    args = []
    dummy = tmp_path / "in.csv"
    dummy.write_text("t,u,y\n0,0,0\n")
    for p in cmd.params:
        if p is tested or not p.required:
            continue
        kind = OUTPUT_KINDS.get(p.metavar or "")
        if kind is not None:
            value = str(tmp_path / ("ok-folder" if kind.folder else f"ok{kind.suffixes[0]}"))
        elif _takes_path(cmd, p) or _annotation(cmd, p) is str:
            value = str(dummy)
        else:
            value = "1"
        args += [_flag(p), value]
    return args


def _snapshot(folder: Path) -> dict[str, tuple[int, bytes]]:
    return {str(f.relative_to(folder)): (f.stat().st_mtime_ns, f.read_bytes())
            for f in folder.rglob("*") if f.is_file()}


def _bad_values(kind, tmp_path: Path) -> list[tuple[str, str]]:
    keep = tmp_path / "keep.csv"
    keep.write_text("precious\n")
    ro = _unwritable_folder(tmp_path)
    if kind.folder:
        return [("an existing file", str(keep)),
                ("under an existing file", str(keep / "report")),
                ("in a missing folder", str(tmp_path / "missing" / "deeper" / "report")),
                ("unwritable", str(ro / "report"))]
    suffix = kind.suffixes[0]
    return [("unknown suffix", str(tmp_path / "bad.jpg2")),
            ("no suffix", str(tmp_path / "x")),
            ("a folder", str(tmp_path)),
            ("under an existing file", str(keep / f"x{suffix}")),
            ("in a missing folder", str(tmp_path / "missing" / f"x{suffix}")),
            ("unwritable folder", str(ro / f"x{suffix}"))]


def test_commands_declare_outputs():
    assert len(_OUTPUTS) >= 18  # every --out/--plot of simulate, design, fem, identify, control...
    assert {k.metavar for *_, k in _OUTPUTS} >= {"FIGURE", "RECORD", "MODEL", "TABLE", "FOLDER"}


def test_every_output_like_option_is_declared():
    missing = [f"{' '.join(path)} {_flag(p)}" for path, cmd in _TREE for p in cmd.params
               if any(_OUTPUT_NAME.search(o) for o in p.opts) and _takes_path(cmd, p)
               and (p.metavar or "") not in OUTPUT_KINDS]
    assert missing == []


@pytest.mark.parametrize(("name", "path", "cmd", "param", "kind"), _OUTPUTS,
                         ids=[f"{o[0]} {_flag(o[3])}" for o in _OUTPUTS])
def test_bad_output_exit_2_one_line_nothing_touched(capsys, tmp_path, name, path, cmd, param,
                                                    kind):
    flag = _flag(param)
    for what, value in _bad_values(kind, tmp_path):
        args = [*path, *_base_args(cmd, param, tmp_path), flag, value]
        before = _snapshot(tmp_path)
        rc = main(args)
        out, err = capsys.readouterr()
        assert rc == 2, (what, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: {flag} = "), (what, err)
        assert "Traceback" not in err
        assert _snapshot(tmp_path) == before, what


def test_output_equal_to_an_input_is_refused(capsys, tmp_path):
    """Generated too: each file output against each Path input option of the same command."""
    cases = 0
    for _, path, cmd, param, kind in _OUTPUTS:
        if kind.folder:
            continue
        for other in cmd.params:
            if other is param or other.metavar in OUTPUT_KINDS or not _takes_path(cmd, other):
                continue
            f = tmp_path / f"input{kind.suffixes[0]}"
            f.write_text("precious\n")
            args = [*path, *_base_args(cmd, param, tmp_path)]
            if _flag(other) in args:
                i = args.index(_flag(other))
                del args[i:i + 2]
            rc = main([*args, _flag(other), str(f), _flag(param), str(f)])
            err = capsys.readouterr().err
            assert rc == 2 and f"{_flag(param)} = " in err and "other than the input" in err, err
            assert f.read_text() == "precious\n"
            cases += 1
    assert cases >= 10


def test_frf_onto_its_own_record_is_refused(capsys, tmp_path):
    rec = tmp_path / "c1.csv"
    assert main(["simulate", "chirp", "--duration-s", "2", "--f-min-hz", "5", "--f-max-hz", "50",
                 "--out", str(rec)]) == 0
    before = rec.read_bytes()
    capsys.readouterr()
    assert main(["identify", "frf", "--data", str(rec), "--out", str(rec)]) == 2
    err = capsys.readouterr().err
    assert err == (f"error: --out = '{rec}' is invalid: valid range is a file other than the "
                   "input --data (it would be overwritten)\n")
    assert rec.read_bytes() == before


def test_track_bad_plot_leaves_record_untouched(capsys, tmp_path):
    keep = tmp_path / "keep.csv"
    keep.write_text("precious\n")
    os.utime(keep, ns=(1, 1))
    rc = main(["track", "--out", str(keep), "--plot", str(tmp_path / "bad.jpg2")])
    assert rc == 2
    assert capsys.readouterr().err.startswith("error: --plot = ")
    assert keep.read_text() == "precious\n" and keep.stat().st_mtime_ns == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv"]


def test_staged_writes_all_or_nothing(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    with pytest.raises(RuntimeError), staged():
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
        assert a.read_text() == "old a" and not b.exists()  # held back until the end
        raise RuntimeError("the figure failed")
    assert a.read_text() == "old a" and not b.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]  # no temporaries left
    with staged():
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
    assert a.read_text() == "new a" and b.read_text() == "new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


def test_command_failing_after_its_first_write_replaces_nothing(capsys, tmp_path):
    """simulate writes its record, then fails while printing (a broken stdout): the earlier
    record must stay as it was."""
    rec = tmp_path / "s.csv"
    rec.write_text("precious\n")

    class Broken:
        def write(self, s):
            raise OSError("stdout closed")

        def flush(self):
            pass

    import sys

    old = sys.stdout
    sys.stdout = Broken()
    try:
        with pytest.raises(OSError):
            main(["simulate", "step", "--duration-s", "0.2", "--out", str(rec)])
    finally:
        sys.stdout = old
    assert rec.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]


def test_reproduce_writes_under_staging(tmp_path):
    """reproduce keeps the figure bytes it embeds (it reads no file back), so it works when
    its writes are held back until the command succeeds, as `piezostage reproduce` runs it."""
    from piezostage.experiments import STEPS, reproduce

    steps = [s for s in STEPS if s.key in ("mechanism_choice", "bridge_model")]
    out = tmp_path / "report"
    with staged():
        res = reproduce(out, quick=True, steps=steps)
        assert not res.report.exists()  # held back
    assert res.report.read_text().count("data:image/png;base64,") >= 1
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["load_line.png"]

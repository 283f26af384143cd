"""Every bad input of every command (issue 14 point 2): exit 2, at most two lines on stderr,
no traceback, the option named as the user typed it, nothing touched.

The cases are generated from the CLI's own command tree (the tree ``main`` runs), so a new
option is covered as soon as it exists: every numeric option gets NaN, inf, -inf, a wrong type
and a huge value; every free-text option an unknown word; every input file a missing file, an
empty file and a folder. The commands are run in-process (``piezostage.cli._main.main``); the
bad value is refused before any work starts, which keeps this fast.

Negative and zero values are valid for some options (an offset, a seed), so they are checked by
test_negative_and_zero: refused cleanly, or accepted -- and then the work is cut short by a
one-byte memory budget (every run is refused by check_memory before it allocates).
"""

import json
import re
import typing
from pathlib import Path

import pytest

from piezostage.cli._common import OUTPUT_KINDS
from piezostage.cli._main import leaf_commands, main

_TREE = list(leaf_commands())


def _annotation(cmd, param):
    ann = typing.get_type_hints(cmd.callback).get(param.name)
    if typing.get_origin(ann) is list:
        return typing.get_args(ann)[0]
    args = [a for a in typing.get_args(ann) if a is not type(None)]
    return args[0] if args else ann


def _flag(param) -> str:
    return param.opts[0]


# ---------------------------------------------------------------------------------------------
# valid inputs (so that the only thing wrong with a call is the value under test)

_TF = {"kind": "transfer_function", "num": [1.2e-6 * (2 * 3.14159 * 700) ** 2],
       "den": [1.0, 2 * 0.05 * 2 * 3.14159 * 700, (2 * 3.14159 * 700) ** 2], "order": 2,
       "fit_percent": 95.0, "source": "by hand"}
_BW = {"kind": "bouc_wen", "mass": 0.1, "stiffness": 76.7e3, "damping": 470.0, "d": 1.1e-6,
       "alpha": 0.3, "beta": 0.012, "gamma": 0.004, "n": 1.0, "offset": 0.0,
       "vaf_percent": 99.0, "source": "by hand"}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    assert main(["simulate", "chirp", "--duration-s", "2", "--f-min-hz", "5", "--f-max-hz", "50",
                 "--out", str(d / "chirp.csv")]) == 0
    assert main(["simulate", "triangle", "--duration-s", "1", "--cycles", "1",
                 "--out", str(d / "tri.csv")]) == 0
    (d / "tf.json").write_text(json.dumps(_TF))
    (d / "bw.json").write_text(json.dumps(_BW))
    return d


def _base_args(path, cmd, tested, inputs: Path, out: Path) -> list[str]:
    """The command's required inputs, valid; outputs into ``out``."""
    name = " ".join(path)
    given = {}
    for p in cmd.params:
        kind = OUTPUT_KINDS.get(p.metavar or "")
        if p.required and kind is not None:
            given[_flag(p)] = str(out / ("folder" if kind.folder else f"o{kind.suffixes[0]}"))
    if name.startswith("identify") and "--data" in {_flag(p) for p in cmd.params}:
        given["--data"] = str(inputs / ("tri.csv" if name == "identify hysteresis" else
                                        "chirp.csv"))
    if name == "identify validate":
        given["--model"] = str(inputs / "tf.json")
    if name == "identify feedforward":
        given["--model"] = str(inputs / "bw.json")
    if name == "rt run":
        given["--design"] = str(inputs)
    if name == "identify hysteresis":  # a value that is accepted runs a GA: a tiny one
        given.update({"--population": "6", "--generations": "1", "--no-refine": None})
    if name == "identify tf":
        given["--orders"] = "2"
    given.pop(_flag(tested), None)
    return [x for kv in given.items() for x in kv if x is not None]


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(f): (f.stat().st_mtime_ns, f.stat().st_size) for f in folder.rglob("*")
            if f.is_file()}


_REPR = re.compile(r"\b[A-Z][A-Za-z]+\([a-z_]+=")  # a dataclass repr: BoucWenParameters(d=...


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    # a command whose bad value is accepted writes its default outputs (demo-out/) here
    monkeypatch.chdir(tmp_path)


_BUDGET = "above the budget of 1 B"


@pytest.fixture
def no_work(monkeypatch):
    """A one-byte memory budget: a call whose options are all valid is refused by check_memory
    before it allocates (the message then names the duration/mesh/population, not our flag)."""
    monkeypatch.setenv("PIEZOSTAGE_MEMORY_BUDGET", "1")


def _check(capsys, args, flag, inputs, out, *, accepted_ok=False, also=None):
    """Run ``args``; return a problem string, or None when the call behaved (exit 2 with one
    clean line naming ``flag`` -- or ``also``, a file name -- or, with ``accepted_ok``, exit 0
    or any clean refusal)."""
    before = _snapshot(inputs), _snapshot(out)
    try:
        rc = main(args)
    except BaseException as exc:  # a crash of any kind is what this looks for
        capsys.readouterr()
        return f"raised {type(exc).__name__}: {exc}"[:300]
    err = capsys.readouterr().err
    if _snapshot(inputs) != before[0]:
        return f"input files touched (rc {rc})"
    if rc == 0 and accepted_ok:  # an accepted value: the command ran and wrote its outputs
        return None
    if _snapshot(out) != before[1]:
        return f"output files touched (rc {rc})"
    if rc != 2:
        return f"exit {rc}: {err.strip()[:200]}"
    lines = err.strip().splitlines()
    if "Traceback" in err or not 1 <= len(lines) <= 2 or not lines[0].startswith("error: "):
        return f"stderr: {err.strip()[:300]}"
    if _REPR.search(err):
        return f"object repr: {err.strip()[:300]}"
    if accepted_ok:
        return None
    if flag not in err and _BUDGET in err:
        return "accepted (stopped only by the memory budget)"
    if flag not in err and (also is None or also not in err):
        return f"does not name {flag}: {err.strip()[:300]}"
    return None


def _numeric_cases():
    for path, cmd in _TREE:
        for p in cmd.params:
            ann = _annotation(cmd, p)
            if ann in (float, int) and not getattr(p, "is_flag", False):
                yield path, cmd, p, ann


def _text_cases():
    for path, cmd in _TREE:
        for p in cmd.params:
            if _annotation(cmd, p) is str and not getattr(p, "is_flag", False):
                yield path, cmd, p


def _file_cases():
    for path, cmd in _TREE:
        for p in cmd.params:
            if _annotation(cmd, p) is Path and (p.metavar or "") not in OUTPUT_KINDS:
                yield path, cmd, p


_NUMERIC = list(_numeric_cases())
_TEXT = list(_text_cases())
_FILES = list(_file_cases())


def _ids(cases):
    return [f"{' '.join(c[0])} {_flag(c[2])}" for c in cases]


def test_cases_cover_the_tree():
    # every command group is reached; the counts only grow as options are added
    assert {c[0][0] for c in _NUMERIC} >= {"simulate", "identify", "fem", "design", "control",
                                           "track", "rt"}
    assert len(_NUMERIC) > 100 and len(_TEXT) > 20 and len(_FILES) > 15


_ALWAYS_BAD = {float: ["nan", "inf", "-inf", "abc", "1e300"],
               int: ["nan", "inf", "abc", "1.5", "1" + "0" * 30]}


@pytest.mark.parametrize(("path", "cmd", "param", "ann"), _NUMERIC, ids=_ids(_NUMERIC))
def test_bad_number(capsys, tmp_path, inputs, path, cmd, param, ann):
    flag = _flag(param)
    out = tmp_path / "out"
    out.mkdir()
    problems = {}
    for value in _ALWAYS_BAD[ann]:
        args = [*path, *_base_args(path, cmd, param, inputs, out), flag, value]
        bad = _check(capsys, args, flag, inputs, out)
        if bad:
            problems[value] = bad
    assert not problems, problems


# commands whose required input is too slow to make here (rt run needs an exported design,
# ~14 s): their text options are only checked for a clean refusal, which may name --design
_NO_VALID_INPUT = {("rt", "run")}


@pytest.mark.parametrize(("path", "cmd", "param"), _TEXT, ids=_ids(_TEXT))
def test_unknown_word(capsys, tmp_path, inputs, path, cmd, param):
    # every free-text option is a choice, a list of numbers, a file or 'auto': none takes this
    flag = _flag(param)
    out = tmp_path / "out"
    out.mkdir()
    args = [*path, *_base_args(path, cmd, param, inputs, out), flag, "no-such-word"]
    assert _check(capsys, args, flag, inputs, out, accepted_ok=path in _NO_VALID_INPUT) is None


def _suffix(flag: str) -> str:
    if "config" in flag or "materials" in flag:
        return ".toml"
    if flag in ("--data", "--frf"):
        return ".csv"
    return ".json"


@pytest.mark.parametrize(("path", "cmd", "param"), _FILES, ids=_ids(_FILES))
def test_bad_input_file(capsys, tmp_path, inputs, path, cmd, param):
    flag = _flag(param)
    out = tmp_path / "out"
    out.mkdir()
    empty = tmp_path / f"empty{_suffix(flag)}"
    empty.write_text("")
    folder = tmp_path / f"folder{_suffix(flag)}"
    folder.mkdir()
    problems = {}
    for what, value in (("missing", tmp_path / f"missing{_suffix(flag)}"), ("empty", empty),
                        ("a folder", folder)):
        args = [*path, *_base_args(path, cmd, param, inputs, out), flag, str(value)]
        bad = _check(capsys, args, flag, inputs, out, also=str(value))
        if bad:
            problems[what] = bad
    assert not problems, problems


@pytest.mark.parametrize(("path", "cmd", "param", "ann"), _NUMERIC, ids=_ids(_NUMERIC))
def test_negative_and_zero(capsys, tmp_path, inputs, no_work, path, cmd, param, ann):
    # valid for some options (an offset, a seed): refused cleanly or accepted (and then
    # stopped before any work by the one-byte memory budget, or quick)
    flag = _flag(param)
    out = tmp_path / "out"
    out.mkdir()
    problems = {}
    for value in ("-1", "0"):
        args = [*path, *_base_args(path, cmd, param, inputs, out), flag, value]
        bad = _check(capsys, args, flag, inputs, out, accepted_ok=True)
        if bad:
            problems[value] = bad
    assert not problems, problems

"""`piezostage --help` and every command's --help import no heavy library (numpy, python-control,
scipy, numba, matplotlib, scikit-fem, gmsh, pymoo, pydantic, polars, nor piezostage.design):
imported where a command uses them. Not a timing test (benchmarks/cli_startup.py measures the times); it checks sys.modules."""

import json
import subprocess
import sys

import pytest

from piezostage.cli._main import main

# pydantic: typer imports it to coerce option values; parsing --help must not (0.1 s: the help
# flag's None default was coerced, see cli._main._help_flags_default_false)
# numpy: 0.13 s of import, half of a --help (the design defaults --help shows are written out in
# cli/_design_defaults.py, checked below)
HEAVY = ("numpy", "control", "scipy", "numba", "matplotlib", "skfem", "gmsh", "pymoo", "pydantic",
         "polars")

_PROBE = """
import contextlib, io, json, sys
import typer
from piezostage.cli._main import main
from piezostage.cli._main import app

def walk(cmd, path):
    yield path
    for name, sub in getattr(cmd, "commands", {}).items():
        yield from walk(sub, path + [name])

paths = list(walk(typer.main.get_command(app), []))
codes = []
for path in paths:
    with contextlib.redirect_stdout(io.StringIO()):
        codes.append(main(path + ["--help"]))
heavy = sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(sys.argv[1])))
heavy += [m for m in ("piezostage.design",) if m in sys.modules]
print(json.dumps({"commands": [" ".join(p) for p in paths], "codes": codes, "heavy": heavy}))
"""


def test_every_help_imports_no_heavy_library():
    res = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(HEAVY)], capture_output=True,
                         text=True, timeout=120, check=True)
    out = json.loads(res.stdout)
    assert len(out["commands"]) > 20  # the whole tree was walked, groups and leaves
    assert set(out["codes"]) == {0}
    assert out["heavy"] == []


def test_design_defaults_shown_by_help_are_the_librarys():
    import math

    from piezostage import design
    from piezostage.cli import _design_defaults as d

    g = design.THESIS_DESIGN
    assert d.THESIS_DESIGN_CLI == pytest.approx({
        "r_mm": g.notch_radius * 1e3, "t_mm": g.neck_thickness * 1e3, "b_mm": g.width * 1e3,
        "alpha_deg": math.degrees(g.alpha), "la_mm": g.arm_length * 1e3}, rel=1e-12)
    assert d.MATERIAL_NAMES == tuple(design.MATERIALS)
    assert d.STACK_NAMES == tuple(design.STACKS)
    assert d.ROTATION_MODELS == tuple(design.ROTATION_MODELS)
    assert d.AXIAL_MODELS == tuple(design.AXIAL_MODELS)
    assert (d.DEFAULT_ROTATION_MODEL, d.DEFAULT_AXIAL_MODEL, d.DEFAULT_SAFETY_FACTOR) == (
        design.DEFAULT_ROTATION_MODEL, design.DEFAULT_AXIAL_MODEL, design.DEFAULT_SAFETY_FACTOR)


def test_controller_help_lists_every_architecture(capsys):
    from piezostage.control import CONTROLLERS

    assert main(["track", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "Architecture: " + ", ".join(CONTROLLERS) + " (Fig." in text


def test_quiet_is_a_root_option(capsys, tmp_path):
    rc = main(["--quiet", "simulate", "step", "--duration-s", "0.2", "--out",
               str(tmp_path / "s.csv"), "--json"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["samples"] == 2000


@pytest.mark.parametrize(("flags", "bar"), [([], True), (["--json"], False), (["--quiet"], False)])
def test_progress_bar_on_a_terminal_only_without_json_or_quiet(monkeypatch, capsys, tmp_path,
                                                                flags, bar):
    """stderr made to look like a terminal: the bar shows, except under --json or --quiet."""
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    root = ["--quiet"] if flags == ["--quiet"] else []
    tail = ["--json"] if flags == ["--json"] else []
    rc = main([*root, "simulate", "step", "--duration-s", "0.2", "--out", str(tmp_path / "s.csv"),
               *tail])
    assert rc == 0
    assert ("simulating step" in capsys.readouterr().err) == bar


def test_a_command_runs_with_one_blas_thread(monkeypatch, tmp_path):
    """Every command runs with the BLAS library limited to one thread (small matrices: more
    threads only spin); the limit ends with the command."""
    import threadpoolctl

    from piezostage.stage import VirtualStage

    def blas_threads():
        return {i["num_threads"] for i in threadpoolctl.threadpool_info()
                if i["user_api"] == "blas"}

    seen = []
    simulate = VirtualStage.simulate

    def spy(self, *args, **kwargs):
        seen.append(blas_threads())
        return simulate(self, *args, **kwargs)

    monkeypatch.setattr(VirtualStage, "simulate", spy)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        outside = blas_threads()
        assert main(["--quiet", "simulate", "step", "--duration-s", "0.2", "--out",
                     str(tmp_path / "s.csv")]) == 0
        assert blas_threads() == outside
    assert seen == [{1}]


@pytest.mark.parametrize("group", [[], ["simulate"], ["identify"], ["rt"]])
def test_a_group_alone_prints_its_help(capsys, group):
    """`piezostage` or a command group with no command: the help, as with --help, exit 0."""
    assert main(group) == 0
    out = capsys.readouterr()
    assert out.out.startswith("Usage: piezostage") and "Commands:" in out.out
    assert "error" not in out.err
    assert main([*group, "--help"]) == 0
    assert capsys.readouterr().out == out.out

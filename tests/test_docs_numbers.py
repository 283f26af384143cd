"""The figures quoted in README.md and docs/*.md come from the commands: each is marked in the
text as ``<!-- fig:NAME -->VALUE`` and compared here with a fresh run of the command (through the
CLI, in-process, with ``--json``), so a change in the code that moves a quoted figure fails this
test instead of leaving the docs stale.

Tolerance: the quoted value must be the fresh one rounded to the digits the docs show (within
half a unit of the last digit shown, plus 1e-9 of it for the float round-off of the scaling):
every run is seeded, so the commands give the same numbers on every machine up to round-off.
Cheap figures (a few seconds in all, the runs shared through session fixtures) are in the default
suite; the identification and control figures need the full 300 s chirp and the four
architectures, and are marked slow.
"""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path

import pytest
from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
MARK = re.compile(r"<!-- fig:(?P<name>[a-z0-9_]+) -->(?P<value>[-+]?\d+(?: \d{3})*(?:\.\d+)?)")


def _marks() -> list[tuple[str, str, str]]:
    """(file, name, value as written) for every marked figure."""
    out = []
    for path in DOCS:
        for m in MARK.finditer(path.read_text(encoding="utf-8")):
            out.append((path.name, m["name"], m["value"]))
    return out


@cache
def _cli(*args: str) -> dict:
    from piezostage.cli._main import app

    res = CliRunner().invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@cache
def _out_dir() -> Path:
    import tempfile

    return Path(tempfile.mkdtemp(prefix="docs_numbers_"))


def _simulate(signal: str, *extra: str) -> dict:
    return _cli("simulate", signal, *extra, "--out", str(_out_dir() / f"{signal}.csv"))


@cache
def _plant():
    # the chirp experiment and fits of the default design (docs/identification.md, 3.2)
    from piezostage.control import identify_plant_on_stage
    from piezostage.stage import VirtualStage

    return identify_plant_on_stage(VirtualStage(), seed=0)


def _fit3(phase_offset: bool):
    from piezostage.identification import fit_orders

    ident = _plant()
    if phase_offset:
        return ident.fit
    return fit_orders(ident.frf, (3,), fit_phase_offset=False)[0]


def _real_pole(fit) -> float:
    import numpy as np

    p = np.asarray(fit.model.poles())
    return float(p[np.abs(p.imag) == 0][0].real)


@cache
def _step_validation():
    from piezostage.data import read_record
    from piezostage.identification import validate_model

    _simulate("step", "--amplitude", "120")
    return validate_model(_plant().fit.model, read_record(_out_dir() / "step.csv"))


def _vaf(reference: str, controller: str) -> float:
    runs = _cli("compare", "--reference", reference)
    return next(r for r in runs["rows"] if r["controller"] == controller)["vaf_percent"]


# name -> (value in the docs' unit, slow)
FIGURES = {
    "triangle_loop_width_percent": (lambda: _simulate("triangle")["loop_width_percent"], False),
    "step_150v_final_um": (lambda: 1e6 * _simulate("step", "--amplitude", "150")
                           ["final_displacement"], False),
    "design_ratio": (lambda: _cli("design", "analyze")["amplification_ratio"], False),
    "design_input_stiffness_n_per_um": (lambda: 1e-6 * _cli("design", "analyze")
                                        ["input_stiffness"], False),
    "design_rotational_stiffness": (lambda: _cli("design", "analyze")
                                    ["hinge_rotational_stiffness"], False),
    "fem_ratio": (lambda: _cli("fem", "static")["amplification_ratio"], False),
    "fem_input_stiffness_n_per_um": (lambda: 1e-6 * _cli("fem", "static")["input_stiffness"],
                                     False),
    "fem_nodes_quarter": (lambda: _cli("fem", "static")["n_nodes"], False),
    "fem_nodes_full": (lambda: _cli("fem", "static", "--full")["n_nodes"], True),
    "tf3_fit_percent": (lambda: _fit3(True).fit_percent, True),
    "tf3_fit_percent_no_offset": (lambda: _fit3(False).fit_percent, True),
    "tf3_real_pole": (lambda: _real_pole(_fit3(True)), True),
    "tf3_real_pole_no_offset": (lambda: _real_pole(_fit3(False)), True),
    "step_validation_vaf_percent": (lambda: _step_validation().vaf_percent, True),
    "step_validation_rms_um": (lambda: 1e6 * _step_validation().rms_error, True),
    "step_validation_peak_model_um": (lambda: 1e6 * _step_validation().model_step.peak, True),
    "step_validation_peak_measured_um": (lambda: 1e6 * _step_validation().measured_step.peak,
                                         True),
    "step_validation_overshoot_model_percent": (
        lambda: _step_validation().model_step.overshoot_percent, True),
    "step_validation_overshoot_measured_percent": (
        lambda: _step_validation().measured_step.overshoot_percent, True),
    "step_validation_final_low_percent": (
        lambda: 100 * (1 - _step_validation().model_step.final_value
                       / _step_validation().measured_step.final_value), True),
    "step_validation_settling_model_ms": (
        lambda: 1e3 * _step_validation().model_step.settling_time, True),
    "step_validation_settling_measured_ms": (
        lambda: 1e3 * _step_validation().measured_step.settling_time, True),
    **{f"vaf_{ref}_{c.replace('+', '_')}": ((lambda r=ref, c=c: _vaf(r, c)), True)
       for ref in ("sine", "staircase") for c in ("pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc")},
}


def _params():
    for file, name, value in _marks():
        slow = FIGURES[name][1] if name in FIGURES else False
        yield pytest.param(file, name, value, id=f"{file}:{name}",
                           marks=[pytest.mark.slow] if slow else [])


def test_every_mark_is_known_and_every_figure_is_quoted():
    names = {name for _, name, _ in _marks()}
    assert names, "no marked figures found"
    assert not names - set(FIGURES), f"marks without a computation: {sorted(names - set(FIGURES))}"
    assert not set(FIGURES) - names, f"figures quoted nowhere: {sorted(set(FIGURES) - names)}"


def test_the_mark_pattern():
    text = "a <!-- fig:x -->5 057 nodes, <!-- fig:y -->-492.9 rad/s, <!-- fig:z -->13.6 %"
    assert [(m["name"], m["value"]) for m in MARK.finditer(text)] == [
        ("x", "5 057"), ("y", "-492.9"), ("z", "13.6")]


@pytest.mark.parametrize(("file", "name", "value"), list(_params()))
def test_quoted_figure_is_the_commands(file, name, value):
    fresh = float(FIGURES[name][0]())
    shown = value.replace(" ", "")
    decimals = len(shown.split(".")[1]) if "." in shown else 0
    half_unit = 0.5 * 10.0 ** -decimals
    assert abs(float(shown) - fresh) <= half_unit * (1 + 1e-9), (
        f"{file} quotes {name} = {value}; the command gives {fresh:.{decimals + 2}f}")

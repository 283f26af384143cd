"""Load line (Fig. 2.21), the decision matrix (Table 2.1), materials from TOML."""

from __future__ import annotations

import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage.design import (
    THESIS_DECISION,
    THESIS_DESIGN,
    DecisionMatrix,
    analyze_bridge,
    get_stack,
    load_decision_toml,
    load_materials_toml,
    match_actuator,
)
from piezostage.design._decision import THESIS_PRINTED_TOTALS


def _matrix(k_in, ratio, k22=1e5):
    k12 = -ratio * k22
    return np.array([[k_in + k12**2 / k22, k12], [k12, k22]])


def test_load_line_reproduces_fig_2_21_with_thesis_stiffness():
    stack = get_stack("pst150-10x10-20")
    m = match_actuator(stack, _matrix(1.196e6, 9.21))
    # Fig. 2.21 is read by eye ("about 27 um and 32 N"): 2 % covers the reading
    assert m.working_stroke == pytest.approx(27e-6, rel=0.02)
    assert m.working_force == pytest.approx(32.0, rel=0.02)
    # the thesis's payload: 32 N / 9.21 / 9.81 = 354 g (with its rounded 32 N)
    assert m.payload_mass_lossless == pytest.approx(0.354, rel=0.02)
    assert m.stiffness_ok


def test_working_point_on_both_lines():
    stack = get_stack("pst150-10x10-20")
    m = match_actuator(stack, _matrix(3e6, 8.0))
    # the crossing: on the stack line and on the mechanism line, to rounding
    assert m.working_force == pytest.approx(stack.stiffness * (stack.free_stroke - m.working_stroke),
                                            rel=1e-12)
    assert m.working_force == pytest.approx(3e6 * m.working_stroke, rel=1e-12)


def test_blocked_output_force_is_thevenin():
    res = analyze_bridge(THESIS_DESIGN)
    m = res.match
    # linear two-port with a source: blocked force = output stiffness x free output stroke
    assert m.output_force == pytest.approx(m.output_stiffness * m.output_stroke, rel=1e-10)


def test_voltage_scales_stroke_and_stiffness_check():
    stack = get_stack("pst150-10x10-20")
    full = match_actuator(stack, _matrix(2e6, 10.0))
    half = match_actuator(stack, _matrix(2e6, 10.0), voltage=75.0)
    assert half.output_stroke == pytest.approx(full.output_stroke / 2, rel=1e-12)
    stiff = match_actuator(stack, _matrix(30e6, 10.0))
    assert not stiff.stiffness_ok and stiff.stiffness_margin < 0
    with pytest.raises(ParameterError, match="voltage"):
        match_actuator(stack, _matrix(2e6, 10.0), voltage=200.0)


def test_thesis_decision_matrix():
    res = THESIS_DECISION.evaluate()
    assert res.best == "Bridge Type"
    assert res.totals["Bridge Type"] == 19
    # every printed total but Scott-Russel's equals the sum of its printed scores
    for alt, printed in THESIS_PRINTED_TOTALS.items():
        if alt != "Scott Russel":
            assert res.totals[alt] == printed
    assert res.totals["Scott Russel"] == 18 != THESIS_PRINTED_TOTALS["Scott Russel"]


def test_weights_change_ranking():
    dm = DecisionMatrix(criteria=("range", "precision"), weights=(1.0, 0.0),
                        alternatives=("a", "b"), scores=((5, 1), (4, 5)))
    assert dm.evaluate().best == "a"
    dm2 = DecisionMatrix(criteria=("range", "precision"), weights=(1.0, 1.0),
                         alternatives=("a", "b"), scores=((5, 1), (4, 5)))
    assert dm2.evaluate().ranking == ("b", "a")
    assert dm2.evaluate().normalised["b"] == pytest.approx(0.9)


def test_decision_toml(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text('criteria = ["range", "cost"]\nweights = [2, 1]\n[scores]\n'
                 '"Bridge" = [4, 5]\n"Moonie" = [5, 2]\n')
    dm = load_decision_toml(p)
    assert dm.evaluate().totals == {"Bridge": 13.0, "Moonie": 12.0}
    p.write_text('criteria = ["range"]\n[scores]\n"Bridge" = [4, 5]\n')
    with pytest.raises(ParameterError, match="Bridge"):
        load_decision_toml(p)
    p.write_text('criteria = ["range"]\n[scores]\n"Bridge" = [7]\n')
    with pytest.raises(ParameterError, match=r"\[0, 5\]"):
        load_decision_toml(p)


def test_materials_toml(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text("[material.ti64]\nyoungs_modulus = 113.8e9\npoisson_ratio = 0.342\n"
                 "density = 4430.0\nyield_strength = 880e6\nsource = 'ASM'\n")
    mats, _ = load_materials_toml(p)
    res = analyze_bridge(THESIS_DESIGN, mats["ti64"])
    assert res.youngs_modulus == 113.8e9
    # the ratio depends on E only through K_r / K_a, which does not: same as aluminium
    assert res.amplification_ratio == pytest.approx(analyze_bridge(THESIS_DESIGN).amplification_ratio,
                                                    rel=1e-12)
    p.write_text("[material.bad]\nyoungs_modulus = -1.0\npoisson_ratio = 0.3\n"
                 "density = 1.0\nyield_strength = 1.0\n")
    with pytest.raises(ParameterError, match="youngs_modulus"):
        load_materials_toml(p)

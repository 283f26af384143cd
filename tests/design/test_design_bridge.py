"""The bridge PRBM against limits, an energy balance and an independent linkage model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from piezostage._errors import ParameterError
from piezostage.design import (
    THESIS_DESIGN,
    BridgeGeometry,
    analyze_bridge,
    bridge_from_hinges,
    optimum_angle,
)

K_R = 9.0      # N m/rad, about the thesis's hinges
K_A = 9.4e7    # N/m
LA = 30e-3
ALPHA = math.radians(5.2)


def _linkage_stiffness(K_r, K_a, alpha, la, *, gap=5e-3, offset=4e-3, K_t_factor=1e5):
    """Independent model: 4 input/output blocks and 4 arms as rigid bodies (3 DOF each), a
    hinge at each arm end = rotational spring K_r + axial spring K_a along the arm + a stiff
    transverse spring (pivot). Returns the 2x2 stiffness in (stack elongation, decrease of
    the distance between the output blocks) from two load cases."""
    c, s = math.cos(alpha), math.sin(alpha)
    xa = la * c + gap
    K_t = K_t_factor * K_a
    # bodies: 0 left input, 1 right input, 2 top output, 3 bottom output, 4..7 arms
    centres = {0: (-xa, 0.0), 1: (xa, 0.0), 2: (0.0, offset + la * s),
               3: (0.0, -offset - la * s)}
    hinges = []  # (block, arm, point, unit vector along the arm)
    arm = 4
    for sx in (1, -1):
        for sy in (1, -1):
            A = np.array([sx * xa, sy * offset])
            Bp = np.array([sx * (xa - la * c), sy * (offset + la * s)])
            e = (Bp - A) / la
            centres[arm] = tuple((A + Bp) / 2)
            hinges.append((1 if sx > 0 else 0, arm, A, e))
            hinges.append((2 if sy > 0 else 3, arm, Bp, e))
            arm += 1
    K = np.zeros((24, 24))
    for blk, a, P, e in hinges:
        n = np.array([-e[1], e[0]])
        # rows: relative displacement of P (x, y) and relative rotation, arm minus block
        Bm = np.zeros((3, 24))
        for body, sign in ((a, 1.0), (blk, -1.0)):
            cx, cy = centres[body]
            Bm[0, 3 * body:3 * body + 3] += sign * np.array([1.0, 0.0, -(P[1] - cy)])
            Bm[1, 3 * body:3 * body + 3] += sign * np.array([0.0, 1.0, P[0] - cx])
            Bm[2, 3 * body + 2] += sign
        T = np.vstack([e @ Bm[:2], n @ Bm[:2], Bm[2]])
        K += T.T @ np.diag([K_a, K_t, K_r]) @ T
    # load 1: unit stack force pair on the input blocks; load 2: unit pair pushing the
    # output blocks towards each other
    f1 = np.zeros(24)
    f1[3 * 1] = 1.0
    f1[3 * 0] = -1.0
    f2 = np.zeros(24)
    f2[3 * 2 + 1] = -1.0
    f2[3 * 3 + 1] = 1.0
    C = np.zeros((2, 2))
    for j, f in enumerate((f1, f2)):
        # the load is self-equilibrated; lstsq picks one solution among the rigid-body
        # motions, to which both measured distances (on the axes) are blind
        q = np.linalg.lstsq(K, f, rcond=1e-14)[0]
        C[0, j] = q[3 * 1] - q[3 * 0]
        C[1, j] = -(q[3 * 2 + 1] - q[3 * 3 + 1])
    return np.linalg.inv(C)


def test_prbm_equals_independent_linkage_model():
    K_link = _linkage_stiffness(K_R, K_A, ALPHA, LA)
    core = bridge_from_hinges(K_R, K_A, ALPHA, LA)
    K_prbm = np.array([[core["K11"], core["K12"]], [core["K12"], core["K22"]]])
    # the stiff transverse spring (1e5 K_a) and lstsq rounding perturb it by < 1e-6
    np.testing.assert_allclose(K_link, K_prbm, rtol=1e-6)
    ratio_link = -K_link[1, 0] / K_link[1, 1]
    assert ratio_link == pytest.approx(float(core["ratio"]), rel=1e-6)


@pytest.mark.parametrize("alpha_deg", [3.0, 20.0, 60.0])
def test_prbm_equals_linkage_at_other_angles(alpha_deg):
    K_link = _linkage_stiffness(K_R, K_A / 100, math.radians(alpha_deg), LA)
    core = bridge_from_hinges(K_R, K_A / 100, math.radians(alpha_deg), LA)
    k_in_link = K_link[0, 0] - K_link[0, 1] ** 2 / K_link[1, 1]
    assert k_in_link == pytest.approx(float(core["K_in"]), rel=1e-6)


def test_ideal_hinges_give_cot_alpha():
    for a in np.radians([3.0, 5.2, 30.0, 60.0]):
        # rotation free, axis rigid: the rigid-link ratio exactly, to rounding of 1e-18/1e9
        r = bridge_from_hinges(1e-12, 1e12, a, LA)["ratio"]
        assert r == pytest.approx(1 / math.tan(a), rel=1e-9)


def test_infinite_axial_stiffness():
    core = bridge_from_hinges(K_R, 1e30, ALPHA, LA)
    # axially rigid arms: pure rotation, ratio = cot(alpha), K_in = 2 K_r / (l sin)^2
    assert core["ratio"] == pytest.approx(1 / math.tan(ALPHA), rel=1e-12)
    assert core["K_in"] == pytest.approx(2 * K_R / (LA * math.sin(ALPHA)) ** 2, rel=1e-12)


def test_input_compliance_closed_form():
    core = bridge_from_hinges(K_R, K_A, ALPHA, LA)
    c, s = math.cos(ALPHA), math.sin(ALPHA)
    compliance = 2 * c**2 / K_A + LA**2 * s**2 / (2 * K_R)
    assert 1 / core["K_in"] == pytest.approx(compliance, rel=1e-12)


def test_energy_balance():
    res = analyze_bridge(THESIS_DESIGN, rotation_model="exact", axial_model="exact")
    work = 0.5 * res.stack_force * res.stroke
    K_r, K_a = res.hinge_rotational_stiffness, res.hinge_axial_stiffness
    stored = 8 * (0.5 * K_r * res.hinge_rotation**2 + 0.5 * res.hinge_axial_force**2 / K_a)
    # same linear system: equal to rounding
    assert stored == pytest.approx(work, rel=1e-10)


def test_optimum_angle_closed_form():
    core = bridge_from_hinges(K_R, K_A, ALPHA, LA)
    a_star, r_star = optimum_angle(core["k_r"], core["k_a"])
    num = minimize_scalar(lambda a: -bridge_from_hinges(K_R, K_A, a, LA)["ratio"],
                          bounds=(1e-4, 0.5), method="bounded",
                          options={"xatol": 1e-12})
    # a flat maximum: the angle to 1e-5, the ratio to 1e-9
    assert num.x == pytest.approx(a_star, rel=1e-5)
    assert -num.fun == pytest.approx(r_star, rel=1e-9)


def test_ratio_below_cot_alpha_for_real_hinges():
    res = analyze_bridge(THESIS_DESIGN)
    assert res.amplification_ratio < res.ideal_ratio


def test_stiffness_matrix_positive_definite():
    # stored energy > 0 for any input/output motion (the matrix is symmetric by construction)
    res = analyze_bridge(THESIS_DESIGN)
    assert np.all(np.linalg.eigvalsh(np.array(res.stiffness_matrix)) > 0)


def test_stress_scales_with_stroke():
    a = analyze_bridge(THESIS_DESIGN, stroke=10e-6)
    b = analyze_bridge(THESIS_DESIGN, stroke=20e-6)
    # linear model: stresses proportional to the stroke
    assert b.bending_stress == pytest.approx(2 * a.bending_stress, rel=1e-12)
    assert b.total_stress == pytest.approx(2 * a.total_stress, rel=1e-12)


def test_thesis_design_default_models_by_hand():
    # second derivation of the default analysis: Schotborgh's K_r (Eq. 2.2, the printed
    # coefficients), the axial stiffness from the Euler-Bernoulli integral 1/(E b) int dx/h
    # (which Paros-Weisbord's full axial form equals), then the two-spring arm of the module
    # docstring
    from scipy.integrate import quad

    g, E = THESIS_DESIGN, 70.3e9  # al5083
    R, t, b = g.notch_radius, g.neck_thickness, g.width
    beta = t / (2 * R)
    K_r = E * b * t**2 / 12 * (-0.0089 + 1.3556 * math.sqrt(beta) - 0.5227 * beta)
    i1 = quad(lambda x: 1 / (t + 2 * R - 2 * math.sqrt(R * R - x * x)), -R, R,
              points=[0.0], epsrel=1e-12, limit=200)[0]
    K_a = E * b / i1
    k_r, k_a = 2 * K_r / g.arm_length**2, K_a / 2
    s, c = math.sin(g.alpha), math.cos(g.alpha)
    res = analyze_bridge(THESIS_DESIGN)
    # same formulas by other code: quadrature tolerance only
    assert res.amplification_ratio == pytest.approx(s * c * (k_a - k_r) / (k_r * c**2 + k_a * s**2),
                                                    rel=1e-8)
    assert res.input_stiffness == pytest.approx(k_r * k_a / (k_r * c**2 + k_a * s**2), rel=1e-8)
    # and the figures printed in docs/design.md (rounded to 1e-3)
    assert res.amplification_ratio == pytest.approx(10.442, rel=1e-3)
    assert res.input_stiffness == pytest.approx(2.347e6, rel=1e-3)
    assert res.match.stiffness_ok


@pytest.mark.parametrize("kw, name", [
    (dict(neck_thickness=8e-3), "neck_thickness"),
    (dict(notch_radius=-1e-3), "notch_radius"),
    (dict(alpha=0.0), "alpha"),
    (dict(alpha=math.pi / 2), "alpha"),
    (dict(width=0.0), "width"),
])
def test_bad_geometry(kw, name):
    with pytest.raises(ParameterError) as exc:
        THESIS_DESIGN.replace(**kw)
    assert exc.value.name == name


def test_unknown_material_and_model():
    with pytest.raises(ParameterError, match="material"):
        analyze_bridge(THESIS_DESIGN, material="unobtainium")
    with pytest.raises(ParameterError, match="axial_model"):
        analyze_bridge(THESIS_DESIGN, axial_model="schotborgh")
    assert isinstance(THESIS_DESIGN, BridgeGeometry)

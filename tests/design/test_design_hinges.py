"""Hinge compliance models against the exact Euler-Bernoulli integrals (thesis 2.3)."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage.design import (
    HINGE_MODELS,
    HingeValidityWarning,
    axial_compliance,
    hinge_compliance,
    rotational_compliance,
    shear_compliance,
    stress_concentration,
)

R = 4e-3
B = 6.6e-3
E = 70e9
T_OVER_R = np.linspace(0.05, 1.0, 20)


def _gauss_profile_integrals(R, t):
    """Second, independent quadrature: composite Gauss-Legendre in phi with x = R sin(phi),
    h = 2R(1 + beta - cos(phi)), panels graded towards the neck."""
    beta = t / (2 * R)
    edges = np.unique(np.concatenate([[0.0], np.geomspace(1e-4 * math.sqrt(beta), math.pi / 2, 60)]))
    xg, wg = np.polynomial.legendre.leggauss(40)
    i3 = i1 = 0.0
    for a, b in itertools.pairwise(edges):
        phi = 0.5 * (b - a) * xg + 0.5 * (a + b)
        w = 0.5 * (b - a) * wg
        h = 2 * R * (1 + beta - np.cos(phi))
        dx = R * np.cos(phi)
        i3 += 2 * np.sum(w * dx / h**3)
        i1 += 2 * np.sum(w * dx / h)
    return i3, i1


@pytest.mark.parametrize("tr", [0.05, 0.3, 1.0])
def test_exact_quadrature_matches_second_quadrature(tr):
    t = tr * R
    i3, i1 = _gauss_profile_integrals(R, t)
    # both are converged quadratures of smooth integrands: 1e-9 is far above their error
    assert rotational_compliance(R, t, B, E, model="exact") == pytest.approx(12 * i3 / (E * B), rel=1e-9)
    assert axial_compliance(R, t, B, E, model="exact") == pytest.approx(i1 / (E * B), rel=1e-9)


@pytest.mark.parametrize("model", ["paros-weisbord", "wu-zhou"])
def test_closed_forms_equal_exact_integrals(model):
    t = T_OVER_R * R
    exact_rot = rotational_compliance(R, t, B, E, model="exact")
    exact_ax = axial_compliance(R, t, B, E, model="exact")
    # the requirement: the full closed forms are the integrals, to 1e-6 relative
    np.testing.assert_allclose(rotational_compliance(R, t, B, E, model=model), exact_rot, rtol=1e-6)
    np.testing.assert_allclose(axial_compliance(R, t, B, E, model=model), exact_ax, rtol=1e-6)


def test_paros_weisbord_shear_equals_exact():
    t = T_OVER_R * R
    # Eq. 2.4 at theta_m = pi/2 is the bending end-deflection integral: 1e-6 relative
    np.testing.assert_allclose(shear_compliance(R, t, B, E, model="paros-weisbord"),
                               shear_compliance(R, t, B, E, model="exact"), rtol=1e-6)


def test_thin_hinge_limit():
    # t << R: alpha/M -> 9 pi sqrt(R) / (2 E b t^2.5) (Paros-Weisbord simplified is the limit);
    # at t/R = 1e-3 the next term is O(t/R), so 0.1 % bounds it
    t = 1e-3 * R
    exact = rotational_compliance(R, t, B, E, model="exact")
    assert 9 * math.pi * math.sqrt(R) / (2 * E * B * t**2.5) == pytest.approx(exact, rel=1e-3)


def test_simplified_within_its_band():
    tr = np.linspace(0.01, 0.2, 12)
    t = tr * R
    rot = rotational_compliance(R, t, B, E, model="paros-weisbord-simplified")
    ax = axial_compliance(R, t, B, E, model="paros-weisbord-simplified")
    rot_x = rotational_compliance(R, t, B, E, model="exact")
    ax_x = axial_compliance(R, t, B, E, model="exact")
    # the band we state for t/R <= 0.2: rotation within 3 %, axial within 10 %
    assert np.max(np.abs(rot / rot_x - 1)) < 0.03
    assert np.max(np.abs(ax / ax_x - 1)) < 0.10
    # and the error shrinks towards the thin limit (monotone in t/R)
    assert np.all(np.diff(np.abs(rot / rot_x - 1)) > 0)


def test_schotborgh_against_exact_and_sign():
    tr_thin = np.linspace(0.05, 0.1, 6)
    k_s = 1 / rotational_compliance(R, tr_thin * R, B, E, model="schotborgh")
    k_x = 1 / rotational_compliance(R, tr_thin * R, B, E, model="exact")
    # thin hinges: beam theory is accurate there, and Schotborgh's FEM fit must meet it;
    # measured deviation <= 1.4 %, so 2 %
    assert np.max(np.abs(k_s / k_x - 1)) < 0.02
    # with the sign flipped (+0.0089) the fit would be > 9 % stiffer at t/R = 0.05
    beta = 0.025
    t = 0.05 * R
    flipped = E * B * t**2 / 12 * (0.0089 + 1.3556 * math.sqrt(beta) - 0.5227 * beta)
    assert flipped / k_x[0] - 1 > 0.09
    # thick hinges: the FEM fit is softer than beam theory (which over-predicts stiffness),
    # by at most 21 % over its range (measured 20.3 % at 0.65)
    tr = np.linspace(0.05, 0.65, 13)
    ratio = (1 / rotational_compliance(R, tr * R, B, E, model="schotborgh")) / (
        1 / rotational_compliance(R, tr * R, B, E, model="exact"))
    assert np.all(ratio[tr >= 0.2] < 1.0)
    assert np.min(ratio) > 0.79


def test_scaling_with_width_and_modulus():
    a = hinge_compliance(R, 0.8e-3, B, E, model="exact")
    b2 = hinge_compliance(R, 0.8e-3, 2 * B, 2 * E, model="exact")
    # compliance is 1/(E b) exactly: only rounding differs
    assert b2.rotational == pytest.approx(a.rotational / 4, rel=1e-12)
    assert b2.axial == pytest.approx(a.axial / 4, rel=1e-12)


def test_models_report_what_they_provide():
    h = hinge_compliance(R, 0.8e-3, B, E, model="schotborgh")
    assert math.isnan(h.axial) and math.isnan(h.shear)
    assert h.valid_range == (0.05, 0.65)
    assert "Schotborgh" in h.reference
    for name, m in HINGE_MODELS.items():
        hc = hinge_compliance(R, 0.5e-3, B, E, model=name)
        assert np.isfinite(hc.rotational)
        assert np.isfinite(hc.axial) == ("axial" in m.provides)


def test_validity_warning_and_strict():
    with pytest.warns(HingeValidityWarning, match=r"0.05 <= t/R <= 0.65"):
        h = hinge_compliance(R, 0.9 * R, B, E, model="schotborgh")
    assert not h.in_range
    with pytest.raises(ParameterError, match=r"t/R.*0.05 <= t/R <= 0.65"):
        hinge_compliance(R, 0.9 * R, B, E, model="schotborgh", strict=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert hinge_compliance(R, 0.3 * R, B, E, model="schotborgh").in_range


@pytest.mark.parametrize("kwargs, name", [
    (dict(R=1e-3, t=2e-3, b=B, E=E), "t"),
    (dict(R=1e-3, t=2.5e-3, b=B, E=E), "t"),
    (dict(R=-1e-3, t=0.1e-3, b=B, E=E), "R"),
    (dict(R=1e-3, t=0.1e-3, b=0.0, E=E), "b"),
    (dict(R=1e-3, t=0.1e-3, b=B, E=-1.0), "E"),
])
def test_bad_hinge_input(kwargs, name):
    with pytest.raises(ParameterError) as exc:
        hinge_compliance(kwargs["R"], kwargs["t"], kwargs["b"], kwargs["E"])
    assert exc.value.name == name


def test_unknown_model():
    with pytest.raises(ParameterError, match="one of: exact"):
        hinge_compliance(R, 1e-3, B, E, model="castigliano")


def test_bending_stress_equals_eq_2_6():
    # Eq. 2.6 sigma = E (1+beta)^0.45 / (beta^2 f(beta)) theta is K_t 6 M / (t^2 b) with
    # M = theta / (alpha/M) of the full Paros-Weisbord model: a second derivation
    t = 0.8e-3
    beta = t / (2 * R)
    theta = 3e-3
    q = 2 * beta + beta**2
    f = (1 / q) * ((3 + 4 * beta + 2 * beta**2) / ((1 + beta) * q)
                   + 6 * (1 + beta) / q**1.5 * math.atan(math.sqrt((2 + beta) / beta)))
    eq26 = E * (1 + beta) ** 0.45 / (beta**2 * f) * theta
    M = theta / rotational_compliance(R, t, B, E, model="paros-weisbord")
    ours = stress_concentration(R, t) * 6 * M / (t**2 * B)
    assert ours == pytest.approx(eq26, rel=1e-12)


def test_nonphysical_fit_refused_even_when_not_strict():
    # Schotborgh's bracket -0.0089 + 1.3556 sqrt(beta) - ... is negative for t/R < ~8.6e-5
    with pytest.warns(HingeValidityWarning), pytest.raises(ParameterError, match="not positive"):
        hinge_compliance(R, 5e-5 * R, B, E, model="schotborgh")
    # the simplified axial form pi sqrt(R/t) - 2.57 is negative for t/R > ~1.49
    with pytest.warns(HingeValidityWarning), pytest.raises(ParameterError, match="not positive"):
        hinge_compliance(R, 1.8 * R, B, E, model="paros-weisbord-simplified")

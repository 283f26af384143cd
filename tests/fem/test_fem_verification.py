"""Verification of the FE pipeline against closed forms (cantilever) and the beam integral
(notch hinge), as the issue asks."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from piezostage.fem import beam_integral_compliance, cantilever, notch_hinge_compliance


def test_cantilever_matches_timoshenko_within_half_percent():
    r = cantilever(length=0.1, height=0.01)
    # the tolerance; measured -0.21 % (clamp and Saint-Venant effects near the root)
    assert r.fem == pytest.approx(r.timoshenko, rel=5e-3)
    # at L/H = 10 the shear term is 0.8 % of the bending one (closed form), so the case tells
    # the two theories apart, and the FEM sides with Timoshenko: its distance to it is 0.37 x
    # its distance to Euler-Bernoulli
    assert r.timoshenko / r.euler_bernoulli - 1 > 7e-3
    assert abs(r.fem - r.timoshenko) < 0.6 * abs(r.fem - r.euler_bernoulli)


def test_slender_cantilever_matches_euler_bernoulli():
    r = cantilever(length=0.2, height=0.005, element_size=1.25e-3)
    # L/H = 40: shear adds 0.05 %; 0.5 % as above
    assert r.fem == pytest.approx(r.euler_bernoulli, rel=5e-3)


def test_beam_integral_against_closed_form():
    # independent derivation: Paros-Weisbord's exact closed form of 12/(Eb) int dx/h^3
    # (Paros & Weisbord 1965, Machine Design 37, Eq. for alpha_z/M_z, full notch)
    R, t, b, E = 4e-3, 0.8e-3, 6.6e-3, 70e9
    beta = t / (2 * R)
    q = 2 * beta + beta ** 2
    f = (1 / q) * ((3 + 4 * beta + 2 * beta ** 2) / ((1 + beta) * q)
                   + 6 * (1 + beta) / q ** 1.5 * math.atan(math.sqrt((2 + beta) / beta)))
    closed = 3.0 / (2 * E * b * R ** 2) * f
    # quadrature at rtol 1e-11 against an exact closed form
    assert beam_integral_compliance(R, t, b, E) == pytest.approx(closed, rel=1e-9)


@pytest.mark.parametrize("t_over_r", [0.05, 0.2, 0.65])
def test_notch_hinge_within_literature_band(t_over_r):
    R = 4e-3
    r = notch_hinge_compliance(R, t_over_r * R)
    # Yong et al. 2008 (thesis Fig. 2.10): FEA is 2-30 % more compliant than the beam
    # integral over 0.05 <= t/R <= 0.65. Band edges widened by 1 point for the discretisation.
    assert 0.01 <= r.excess <= 0.31


def test_notch_hinge_excess_grows_with_t_over_r():
    R = 4e-3
    ex = [notch_hinge_compliance(R, q * R, size_factor=1.5).excess for q in (0.1, 0.3, 0.6)]
    assert np.all(np.diff(ex) > 0)


def test_notch_hinge_mesh_converged():
    R, t = 4e-3, 0.8e-3
    a = notch_hinge_compliance(R, t, size_factor=1.0).fem
    b = notch_hinge_compliance(R, t, size_factor=0.6).fem
    # default hinge mesh within 0.1 % of a finer one (measured 0.01 %)
    assert a == pytest.approx(b, rel=1e-3)


def test_plane_strain_is_stiffer_by_one_minus_nu_squared():
    R, t, nu = 4e-3, 0.4e-3, 0.33
    s = notch_hinge_compliance(R, t, poisson_ratio=nu, plane="stress", size_factor=1.5)
    e = notch_hinge_compliance(R, t, poisson_ratio=nu, plane="strain", size_factor=1.5)
    # thin hinge, bending dominated: plane strain compliance ~ (1 - nu^2) x plane stress;
    # 1 % for the shear and end effects, which scale differently
    assert e.fem / s.fem == pytest.approx(1 - nu ** 2, rel=1e-2)


def test_quad_reference_independent_of_helper():
    R, t = 3e-3, 0.3e-3
    val = quad(lambda x: (t + 2 * R - 2 * math.sqrt(R * R - x * x)) ** -3, -R, R,
               points=[0.0], limit=200, epsrel=1e-10)[0]
    assert beam_integral_compliance(R, t, 1.0, 1.0) == pytest.approx(12 * val, rel=1e-8)

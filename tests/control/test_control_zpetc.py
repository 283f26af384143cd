"""ZPETC: zero phase and unit DC gain over frequency, non-minimum-phase zeros, preview, and
the time-domain inverse (Tomizuka 1987)."""

import control as ct
import numpy as np
import pytest
import scipy.signal

from piezostage import ParameterError
from piezostage.control import closed_loop, discretize_pi, zpetc

TS = 1e-4
F = np.logspace(-2, np.log10(0.5 / TS), 800)[:-1]  # 0.01 Hz to just below Nyquist


def _product(f):
    return f.frequency_response(F) * f.loop_response(F)


def test_stage_loop_zero_phase_and_unit_dc(stage, design):
    for filt in (design.zpetc_pi, design.zpetc_ff):
        g = _product(filt)
        # cancellation of A and B^a by polynomial arithmetic: phase zero to 1e-8 rad
        assert np.max(np.abs(np.angle(g))) < 1e-8
        # no unacceptable zeros on the stage's loop: the product is 1 at every frequency
        assert filt.unacceptable_zeros.size == 0
        assert np.max(np.abs(g - 1.0)) < 1e-8
        assert filt.preview_steps == filt.delay == 1


def _nmp_loop():
    # G_cl = z^-1 (1 - 1.6 z^-1)(1 - 0.5 z^-1) / A with A stable: one zero outside, one inside
    a = np.convolve([1.0, -0.6], [1.0, -1.2, 0.5])
    b = np.convolve([1.0, -1.6], [1.0, -0.5])
    b = b * np.sum(a) / np.sum(b)  # unit DC gain
    return np.concatenate([[0.0], b]), a


def test_zero_outside_unit_circle():
    num, den = _nmp_loop()
    f = zpetc(num, den, sample_time=TS)
    np.testing.assert_allclose(f.unacceptable_zeros, [1.6], rtol=1e-12)
    np.testing.assert_allclose(f.cancelled_zeros, [0.5], rtol=1e-12)
    assert f.preview_steps == 2  # delay 1 + one unacceptable zero
    g = _product(f)
    assert np.max(np.abs(np.angle(g))) < 1e-12  # real and positive: exactly zero phase
    # magnitude: |B^u(e^jw)|^2 / B^u(1)^2 with B^u = 1 - 1.6 z^-1 (closed form)
    w = 2 * np.pi * F * TS
    expected = np.abs(1 - 1.6 * np.exp(-1j * w)) ** 2 / (1 - 1.6) ** 2
    np.testing.assert_allclose(np.abs(g), expected, rtol=1e-10)
    assert abs(g[0]) == pytest.approx(1.0, abs=1e-6)  # DC (0.01 Hz)


def test_zero_on_the_unit_circle_and_radius_rule():
    # a zero at z = -1 (Tustin-discretised plants have them) is unacceptable
    a = np.array([1.0, -0.9])
    b = np.array([0.05, 0.05])
    f = zpetc(b, a, sample_time=TS)
    np.testing.assert_allclose(f.unacceptable_zeros, [-1.0], atol=1e-12)
    assert np.max(np.abs(np.angle(_product(f)))) < 1e-12
    # a zero at -0.95 is acceptable by Tomizuka's rule, unacceptable with a margin around -1
    b2 = np.array([0.5, 0.475]) * 0.1 / 0.975
    assert zpetc(b2, a).unacceptable_zeros.size == 0
    assert zpetc(b2, a, minus_one_margin=0.1).unacceptable_zeros.size == 1
    assert zpetc(b2, a, zero_radius=0.9).unacceptable_zeros.size == 1


def test_lightly_damped_stage_zeros_by_radius(design):
    num, den = design.zpetc_pi.loop_num, design.zpetc_pi.loop_den
    # the design plant's zero pair (identified, near Eq. 3.1's at 177 Hz) maps by ZOH to
    # |z| = exp(Re(s0) Ts) to O((|s0| Ts)^2) (rtol 5e-5), the PI's zero sits at 1 - Ts ki / kp
    # (Tustin: (1 - a)/(1 + a), a = Ts ki / (2 kp)); a radius just below all three (R < 1)
    # makes them unacceptable and keeps them out of the filter's poles
    z_plant = np.exp(np.real(ct.zeros(design.plant)) * TS)
    a = TS * design.pi.ki / (2 * design.pi.kp)
    z_pi = (1 - a) / (1 + a)
    f = zpetc(num, den, zero_radius=min(z_plant.min(), z_pi) - 1e-3)
    assert f.unacceptable_zeros.size == 3
    mags = np.sort(np.abs(f.unacceptable_zeros))
    np.testing.assert_allclose(np.sort(np.r_[z_plant, z_pi]), mags, rtol=5e-5)
    assert f.preview_steps == 1 + 3
    g = _product(f)
    # still zero phase, but |B^u(1)| is ~1e-6 so the product's gain reaches ~1e9 at Nyquist:
    # the conditioning costs digits (1e-5 rad measured, 1e-4 allowed: the round-off grows
    # with 1/|B^u(1)|, which depends on the identified zeros) and shows why R < 1 is a poor
    # choice here
    assert np.max(np.abs(np.angle(g))) < 1e-4
    assert np.max(np.abs(g)) > 1e8


def test_time_domain_inverse_with_preview():
    num, den = _nmp_loop()
    f = zpetc(num, den, sample_time=TS)
    t = np.arange(20000) * TS
    r = 1e-5 * (1 - np.cos(2 * np.pi * 5 * t))  # smooth, starts at rest
    r_z = f.apply(r)
    y = scipy.signal.lfilter(num, den, r_z)
    y0 = scipy.signal.lfilter(num, den, r)
    # zero phase: at 5 Hz the error is |1 - |B^u|^2/B^u(1)^2| r, tiny; without ZPETC it is the
    # loop's lag (delay and a zero outside the circle)
    err = np.max(np.abs(y - r)[:-10])
    err0 = np.max(np.abs(y0 - r))
    # closed form of that error: (|1 - 1.6 e^-jw|^2 / 0.36 - 1) 2e-5 m = 8.7e-10 m at 5 Hz
    w = 2 * np.pi * 5 * TS
    bound = (abs(1 - 1.6 * np.exp(-1j * w)) ** 2 / 0.36 - 1) * 2e-5
    assert err < 1.01 * bound
    assert err < 0.01 * err0


def test_bad_loops_are_refused():
    with pytest.raises(ParameterError, match="causal"):
        zpetc([0.0, 1.0], [0.0, 1.0, -0.5])
    with pytest.raises(ParameterError, match="stable closed loop"):
        zpetc([0.0, 0.1], [1.0, -1.1])
    with pytest.raises(ParameterError, match="z = 1"):
        zpetc([0.0, 1.0, -1.0], [1.0, -0.5])
    with pytest.raises(ParameterError, match="non-zero"):
        zpetc([0.0, 0.0], [1.0, -0.5])


def test_pi_loop_zpetc_is_recomputed_not_eq_3_12(stage):
    # Eq. (3.12) as printed has a DC gain of 0.875 (its denominator sums to 0.0008); the loop
    # we compute from the plant and a PI has unit DC gain, as a PI loop must
    printed = np.array([0.1509, -0.2683, -0.0305, 0.2686, -0.12]).sum() / np.array(
        [1, -3.606, 4.895, -2.965, 0.6768]).sum()
    assert printed == pytest.approx(0.875, abs=1e-3)
    num, den = closed_loop(stage.nominal_model, discretize_pi(5.9e5, 6.7e7))
    assert np.sum(num) / np.sum(den) == pytest.approx(1.0, abs=1e-9)

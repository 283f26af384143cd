"""ZPETC: zero phase and unit DC gain over frequency, non-minimum-phase zeros, preview, and
the time-domain inverse (Tomizuka 1987)."""

import control as ct
import numpy as np
import pytest
import scipy.signal

from piezostage import ParameterError
from piezostage.control import zero_damping_ratio, zpetc

TS = 1e-4
F = np.logspace(-2, np.log10(0.5 / TS), 800)[:-1]  # 0.01 Hz to just below Nyquist


def _product(f):
    return f.frequency_response(F) * f.loop_response(F)


def _independent_loops(design):
    """The design's two closed loops on the unit circle at F, from python-control alone:
    ``c2d`` of the design plant (ZOH) and of the PI (its method), combined point by point
    (no polynomial products, so nothing shared with ``closed_loop``):
    ``C P / (1 + C P)`` and, with the quasi-static feedforward 1/K0, ``P (C + 1/K0) / (1 + C P)``
    (notches, if any, on the whole command)."""
    ts = design.settings.pi.sample_time
    z = np.exp(2j * np.pi * F * ts)
    c = ct.c2d(ct.tf([design.pi.kp, design.pi.ki], [1, 0]), ts, design.settings.pi.method)(z)
    assert design.plant_delay == 0.0  # (test_control_delay covers a delayed plant)
    p = ct.c2d(design.plant, ts, "zoh")(z)
    for nt in design.settings.notches:
        p = p * ct.tf(nt.b, nt.a, ts)(z)  # biquads: ascending z^-1 = descending z
    k0 = float(np.real(ct.dcgain(design.plant)))
    return c * p / (1 + c * p), p * (c + 1 / k0) / (1 + c * p)


def test_stage_loop_zero_phase_and_unit_dc(stage, design):
    loop_pi, loop_ff = _independent_loops(design)
    for filt, loop in ((design.zpetc_pi, loop_pi), (design.zpetc_ff, loop_ff)):
        # the filter times the loop it precedes, that loop derived independently: 1 at every
        # frequency (no unacceptable zeros on the stage's loops). 1e-4: python-control's c2d
        # of the plant carries ~1e-6 of round-off (poles near z = 1), measured 3.4e-6 (PI) and
        # 6.6e-6 (FF); the filter of the other loop is off by 0.47 rad and 0.6
        g = filt.frequency_response(F) * loop
        assert np.max(np.abs(np.angle(g))) < 1e-4
        assert np.max(np.abs(g - 1.0)) < 1e-4
        assert filt.unacceptable_zeros.size == 0
        # and on the loop it records, where the cancellation is exact polynomial arithmetic
        own = _product(filt)
        assert np.max(np.abs(np.angle(own))) < 1e-8
        assert np.max(np.abs(own - 1.0)) < 1e-8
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


def test_zero_damping_ratio_closed_form():
    # a continuous zero s0 = w (-zeta + j sqrt(1 - zeta^2)) maps to z = exp(s0 Ts); the ratio
    # read back is zeta for any Ts (exactly, up to round-off: 1e-12), 1 for a real zero in
    # (0, 1), negative outside the unit circle, 0 on it
    for zeta in (0.01, 0.125, 0.5, 0.9):
        for ts in (1e-4, 1e-3):
            s0 = 2 * np.pi * 178.0 * (-zeta + 1j * np.sqrt(1 - zeta**2))
            np.testing.assert_allclose(zero_damping_ratio(np.exp(np.array([s0, s0.conjugate()]) * ts)),
                                       zeta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(zero_damping_ratio([0.5, 1.6, np.exp(0.3j)]), [1.0, -1.0, 0.0],
                               atol=1e-15)
    # near z = -1 (arg = pi) the damping is small: -ln(0.95) / hypot(ln 0.95, pi)
    np.testing.assert_allclose(zero_damping_ratio([-0.95]),
                               -np.log(0.95) / np.hypot(np.log(0.95), np.pi), rtol=1e-14)
    assert np.isnan(zero_damping_ratio([1.0])[0])


def test_lightly_damped_zeros_by_damping(design):
    # Tomizuka's unacceptable zeros also include those the designer does not want to cancel:
    # the design plant's zero pair (178 Hz, damping 0.125, near Eq. 3.1's) is below a 0.2
    # threshold, the PI's real zero is not (damping 1)
    num, den = design.zpetc_ff.loop_num, design.zpetc_ff.loop_den
    s0 = ct.zeros(design.plant)
    zeta0 = float(-np.real(s0[0]) / np.abs(s0[0]))
    assert 0.1 < zeta0 < 0.15
    f = zpetc(num, den, sample_time=TS, zero_damping=0.2)
    assert f.unacceptable_zeros.size == 2 and f.cancelled_zeros.size == 1
    # the ZOH maps the plant's zeros to exp(s0 Ts) to O((|s0| Ts)^2): rtol 1e-3 on the ratio
    np.testing.assert_allclose(zero_damping_ratio(f.unacceptable_zeros), zeta0, rtol=1e-3)
    assert f.preview_steps == design.zpetc_ff.preview_steps + 2
    # the closed form: G_zpetc G_cl = |B^u(e^jw)|^2 / B^u(1)^2 with B^u the pair's
    # polynomial in z^-1, built here from the zeros alone; zero phase and 1 at DC
    bu = np.real(np.poly(f.unacceptable_zeros))
    zinv = np.exp(-2j * np.pi * F * TS)
    expect = np.abs(np.polyval(bu[::-1], zinv)) ** 2 / np.sum(bu) ** 2
    g = _product(f)
    np.testing.assert_allclose(g.real, expect, rtol=1e-6)
    assert np.max(np.abs(g.imag)) < 1e-6 * np.max(np.abs(g.real))
    # 1 at DC to the closed form's own rtol: the loop's numerator at z = 1 is 1.5e5 times
    # smaller than its coefficients (the PI's integrator), so the factored filter's DC gain
    # carries the root-finding's rounding (measured 1e-7 on one processor, < 1e-8 on another)
    assert abs(g[0] - 1.0) < 1e-6
    # why it is not used on this stage: the factor of a pair near z = 1 (its frequency far
    # below Nyquist) is 0.49 at 100 Hz (the shaped staircase corner's band) and ~1e5 at
    # Nyquist (measured: the staircase overshoot 65-68 % with it, docs/control.md "ZPETC")
    h100 = np.interp(100.0, F, g.real)
    assert 0.3 < h100 < 0.7
    assert g.real[-1] > 1e4
    # a smooth reference (1 Hz) is still tracked with zero phase: the loop's error is the
    # factor's departure from 1 at 1 Hz in phase with r's cosine, (g - 1) 1e-5 cos (g(1 Hz) - 1
    # = -6.1e-5: 0.6 nm); atol 3e-12 m, 0.5 % of it (measured 3e-13: g read off the log grid)
    t = np.arange(40000) * TS
    r = 1e-5 * (1 - np.cos(2 * np.pi * t))
    y = scipy.signal.lfilter(num, den, f.apply(r))
    g1 = np.interp(1.0, F, g.real)
    k = slice(20000, -10)  # after the loop's slowest pole (a few 10 ms) and the ZPETC's
    # poles at the pair (|z| = 0.986: 1e-120 after 2 s) have decayed
    np.testing.assert_allclose((y - r)[k], -(g1 - 1) * 1e-5 * np.cos(2 * np.pi * t[k]),
                               rtol=0, atol=3e-12)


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
    # zero phase: in steady state the error is the closed form (|B^u(e^jw)|^2 / B^u(1)^2 - 1)
    # times the cosine's part of r, in phase with it (no lag): e = -(g - 1) 1e-5 cos(w k),
    # g = |1 - 1.6 e^-jw|^2 / 0.36 at 5 Hz (4.4e-10 m). From sample 500 (the loop's poles,
    # |z| <= 0.71, have decayed by 1e-70) to 10 samples before the end (the held tail);
    # atol 1e-17 m, 2e-8 of that error: round-off of 1e-5 m signals (measured 7e-19)
    w = 2 * np.pi * 5 * TS
    g = abs(1 - 1.6 * np.exp(-1j * w)) ** 2 / 0.36
    k = slice(500, -10)
    np.testing.assert_allclose((y - r)[k], -(g - 1) * 1e-5 * np.cos(2 * np.pi * 5 * t[k]),
                               rtol=0, atol=1e-17)
    # without ZPETC the error is the loop's lag (delay and the zero outside the circle)
    assert np.max(np.abs(y - r)[:-10]) < 0.01 * np.max(np.abs(y0 - r))


def test_bad_loops_are_refused():
    with pytest.raises(ParameterError, match="causal"):
        zpetc([0.0, 1.0], [0.0, 1.0, -0.5])
    with pytest.raises(ParameterError, match="stable closed loop"):
        zpetc([0.0, 0.1], [1.0, -1.1])
    with pytest.raises(ParameterError, match="z = 1"):
        zpetc([0.0, 1.0, -1.0], [1.0, -0.5])
    with pytest.raises(ParameterError, match="non-zero"):
        zpetc([0.0, 0.0], [1.0, -0.5])


def test_pi_loop_zpetc_is_recomputed_not_eq_3_12(design):
    # Eq. (3.12) as printed has the DC gain sum(num) / sum(den) = 0.875 (its denominator sums
    # to 0.0008): a ZPETC built for it amplifies DC by 1 / 0.875. The loop we compute from
    # the plant and the PI has an integrator, so unit DC gain, and its filter passes DC as is
    num312 = np.array([0.1509, -0.2683, -0.0305, 0.2686, -0.12])
    den312 = np.array([1, -3.606, 4.895, -2.965, 0.6768])
    printed = zpetc(num312, den312, sample_time=TS)
    # closed form; rel 1e-9: round-off of sums of O(1) coefficients over a 8e-4 sum
    assert complex(printed.frequency_response(0.0)) == pytest.approx(
        den312.sum() / num312.sum(), rel=1e-9)
    for filt in (design.zpetc_pi, design.zpetc_ff):
        # 1e-9: DC gains are sums of coefficients, round-off only
        assert complex(filt.frequency_response(0.0)) == pytest.approx(1.0, abs=1e-9)

"""Discrete PI, notch and closed loop against python-control and closed forms."""

import control as ct
import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    closed_loop,
    discrete_plant,
    discretize_pi,
    notch,
    resonance_notches,
)


def _tf_z_inverse(sys):
    """Ascending z^-1 coefficients of a discrete python-control TF (den[0] = 1)."""
    num = np.atleast_1d(np.squeeze(sys.num[0][0])).astype(float)
    den = np.atleast_1d(np.squeeze(sys.den[0][0])).astype(float)
    num = np.concatenate([np.zeros(den.size - num.size), num])
    return num / den[0], den / den[0]


@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_pi_discretisation_matches_python_control(method):
    kp, ki, ts = 5.9e5, 6.7e7, 1e-4
    pi = discretize_pi(kp, ki, sample_time=ts, method=method)
    ref = ct.c2d(ct.tf([kp, ki], [1, 0]), ts, method=method)
    num, den = _tf_z_inverse(ref)
    # same bilinear / hold formulae: agreement to round-off
    np.testing.assert_allclose(pi.num, num, rtol=1e-12)
    np.testing.assert_allclose(pi.den, den, rtol=1e-12)


def test_notch_gain_at_centre_dc_and_nyquist():
    ts = 1e-4
    nt = notch(132.0, damping=0.7, depth=0.12, sample_time=ts)

    def gain(f):
        zinv = np.exp(-2j * np.pi * f * ts)
        return abs(np.polyval(nt.b[::-1], zinv) / np.polyval(nt.a[::-1], zinv))

    # pre-warping keeps the centre exact; the bilinear map keeps DC and maps s = inf to Nyquist
    assert gain(132.0) == pytest.approx(0.12, rel=1e-9)
    assert gain(0.0) == pytest.approx(1.0, rel=1e-12)
    assert gain(0.5 / ts) == pytest.approx(1.0, rel=1e-9)
    assert np.all(np.abs(np.roots(nt.a)) < 1)
    with pytest.raises(ParameterError, match="notch frequency"):
        notch(6000.0, sample_time=ts)
    with pytest.raises(ParameterError, match="notch depth"):
        notch(100.0, depth=1.5)


def test_closed_loop_matches_python_control_feedback(stage):
    g = stage.nominal_model
    pi = discretize_pi(5.9e5, 6.7e7)
    num, den = closed_loop(g, pi)
    ref = ct.feedback(ct.c2d(ct.tf([5.9e5, 6.7e7], [1, 0]), 1e-4, "tustin")
                      * ct.c2d(g, 1e-4, "zoh"), 1)
    f = np.array([0.1, 1.0, 10.0, 100.0, 132.0, 1000.0])
    zinv = np.exp(-2j * np.pi * f * 1e-4)
    ours = np.polyval(num[::-1], zinv) / np.polyval(den[::-1], zinv)
    theirs = ref(np.exp(2j * np.pi * f * 1e-4))
    # python-control's c2d carries ~2e-6 of round-off in the plant's static gain (poles near
    # z = 1), which discrete_plant restores: agreement to 1e-5
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)
    # an integrator in the loop: unit DC gain; the ZOH plant gives one sample of delay
    assert np.sum(num) / np.sum(den) == pytest.approx(1.0, abs=1e-9)
    assert num[0] == 0.0
    # the zero-order hold keeps the continuous static gain (python-control's dcgain)
    pn, pd = discrete_plant(g, 1e-4)
    assert np.sum(pn) / np.sum(pd) == pytest.approx(float(np.real(ct.dcgain(g))), rel=1e-9)


def test_feedforward_loop_matches_its_closed_form(stage):
    g = stage.nominal_model
    ts = 1e-4
    k0 = float(np.real(ct.dcgain(g)))
    num, den = closed_loop(g, discretize_pi(5.9e5, 6.7e7), feedforward_gain=k0)
    # independent: P (C + 1/K0) / (1 + C P) evaluated point by point from python-control's
    # c2d of the plant (ZOH) and of the PI (Tustin); 1e-5 as above (c2d's round-off near z = 1)
    f = np.array([0.1, 1.0, 10.0, 100.0, 132.0, 1000.0, 4000.0])
    z = np.exp(2j * np.pi * f * ts)
    c = ct.c2d(ct.tf([5.9e5, 6.7e7], [1, 0]), ts, "tustin")(z)
    p = ct.c2d(g, ts, "zoh")(z)
    ours = np.polyval(num[::-1], 1 / z) / np.polyval(den[::-1], 1 / z)
    np.testing.assert_allclose(ours, p * (c + 1 / k0) / (1 + c * p), rtol=1e-5)
    # the integrator makes the DC gain 1 whatever the feedforward; the poles are the PI loop's
    assert np.sum(num) / np.sum(den) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(den, closed_loop(g, discretize_pi(5.9e5, 6.7e7))[1], rtol=0,
                               atol=1e-12)


def test_unstable_loop_is_refused(stage):
    with pytest.raises(ParameterError, match="stable closed loop"):
        closed_loop(stage.nominal_model, discretize_pi(1e9, 1e12))


def test_bad_gains_are_refused():
    with pytest.raises(ParameterError, match="ki"):
        discretize_pi(1.0, 0.0)
    with pytest.raises(ParameterError, match="method"):
        discretize_pi(1.0, 1.0, method="euler")


def test_resonance_notch_cancels_the_stage_resonance(stage):
    (nt,) = resonance_notches(stage.nominal_model)
    # centre at the resonance of Eq. (3.1) as printed (denominator s^3 + 635.8 s^2 + 7.6e5 s
    # + 3.4e8, the stage model's up to a factor): 132.17 Hz, damping 0.0860; zeros with the
    # pole's damping, so depth = 0.0860 / 0.7. rel 1e-9: the same roots, round-off only
    r = np.roots([1.0, 635.8, 7.6e5, 3.4e8])
    p = r[np.argmax(r.imag)]
    wn, zeta = abs(p), -p.real / abs(p)
    assert wn / (2 * np.pi) == pytest.approx(132.17, abs=0.005)
    assert nt.frequency == pytest.approx(wn / (2 * np.pi), rel=1e-9)
    assert nt.depth == pytest.approx(zeta / 0.7, rel=1e-9)
    # the notch's own gain at its centre is that depth (evaluated here on the unit circle)
    zc = np.exp(-2j * np.pi * nt.frequency * 1e-4)
    assert abs(np.polyval(nt.b[::-1], zc) / np.polyval(nt.a[::-1], zc)) == pytest.approx(
        nt.depth, rel=1e-9)
    # plant x notch: the resonant pair is replaced by one with damping 0.7, so the plant's
    # resonance peak (1.52 x DC, +3.6 dB) is gone: the product never exceeds its DC gain
    zinv = np.exp(-2j * np.pi * np.linspace(1, 1000, 3000) * 1e-4)
    pn, pd = discrete_plant(stage.nominal_model, 1e-4)

    def mag(b, a):
        return np.abs(np.polyval(b[::-1], zinv) / np.polyval(a[::-1], zinv))

    dc = 153e-6 / 150
    assert np.max(mag(pn, pd)) / dc > 1.5
    assert np.max(mag(np.convolve(pn, nt.b), np.convolve(pd, nt.a))) / dc < 1.0 + 1e-6
    assert resonance_notches(ct.tf([1.0], [1.0, 2.0, 1.0])) == ()  # no resonance

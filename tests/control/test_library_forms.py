"""The notch and the ZPETC frequency responses now come from python-control / scipy
(``control.c2d(..., "tustin", prewarp_frequency=)``, ``scipy.signal.freqz``): checked against
the hand derivations they replaced, to round-off."""

import numpy as np
import pytest

from piezostage.control import closed_loop, discretize_pi, notch, zpetc


def _hand_bilinear(p, c):
    # p0 s^2 + p1 s + p2 with s = c (1 - z^-1) / (1 + z^-1), times (1 + z^-1)^2
    return np.array([p[0] * c * c + p[1] * c + p[2], -2.0 * p[0] * c * c + 2.0 * p[2],
                     p[0] * c * c - p[1] * c + p[2]])


@pytest.mark.parametrize("f", [3.0, 237.4, 4900.0])
@pytest.mark.parametrize("damping", [0.05, 0.7])
def test_notch_is_the_prewarped_bilinear_substitution(f, damping):
    ts, depth = 1e-4, 0.05
    nt = notch(f, damping=damping, depth=depth, sample_time=ts)
    w = 2 * np.pi * f
    c = w / np.tan(w * ts / 2)
    b = _hand_bilinear([1.0, 2 * depth * damping * w, w * w], c)
    a = _hand_bilinear([1.0, 2 * damping * w, w * w], c)
    # both normalised to a0 = 1; measured difference <= 4e-16 relative, 1e-12 allows for the
    # c^2 ~ 1e8 terms' cancellation in b1, a1 at low frequency
    np.testing.assert_allclose(nt.b, b / a[0], rtol=1e-12, atol=1e-12 * np.max(np.abs(b / a[0])))
    np.testing.assert_allclose(nt.a, a / a[0], rtol=1e-12, atol=1e-12)


def test_zpetc_responses_are_the_polynomial_sums(stage):
    ts = 1e-4
    num, den = closed_loop(stage.nominal_model, discretize_pi(5.9e5, 6.7e7, sample_time=ts))
    z = zpetc(num, den, sample_time=ts)
    f = np.geomspace(0.1, 0.5 / ts, 300)
    zinv = np.exp(-2j * np.pi * f * ts)[:, None]

    def direct(c):  # sum_i c_i z^-i, each power computed on its own
        return np.sum(np.asarray(c)[None, :] * zinv ** np.arange(len(c))[None, :], axis=1)

    g = direct(z.num) / direct(z.den) * zinv[:, 0] ** (-z.preview_steps)
    # Horner (freqz) against explicit powers: round-off of degree-n polynomials, 1e-9 relative
    np.testing.assert_allclose(z.frequency_response(f), g, rtol=1e-9)
    np.testing.assert_allclose(z.loop_response(f), direct(z.loop_num) / direct(z.loop_den),
                               rtol=1e-9)
    # any shape in, the same shape out (freqz takes a flat array)
    assert z.frequency_response(f.reshape(3, 100)).shape == (3, 100)
    assert z.loop_response(np.float64(10.0)).shape == ()

"""The zero-phase Butterworth filter: its gain and phase against the Butterworth closed form."""

import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage._zero_phase import zero_phase_butter

TS = 1e-4


@pytest.mark.parametrize(("order", "cutoff_hz"), [(1, 300.0), (2, 90.0), (5, 60.0)])
def test_gain_is_the_squared_butterworth_magnitude_with_zero_phase(order, cutoff_hz):
    # forward and backward: |H|^2 = 1 / (1 + (w / wc)^(2 order)) of the bilinear transform's
    # prewarped frequency, phase 0; read off a sine's middle (the ends carry the padding's
    # transients): rtol 1e-4 and 1e-5 rad (the sine fitted by least squares over whole cycles)
    q = zero_phase_butter(order, cutoff_hz * 2.0 * TS)
    t = np.arange(200_000) * TS
    for f in (0.2 * cutoff_hz, cutoff_hz, 2.0 * cutoff_hz):
        y = q.apply(np.sin(2 * np.pi * f * t))
        mid = slice(50_000, 150_000)
        basis = np.stack([np.sin(2 * np.pi * f * t[mid]), np.cos(2 * np.pi * f * t[mid])], 1)
        (a, b), *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
        warp = np.tan(np.pi * f * TS) / np.tan(np.pi * cutoff_hz * TS)
        assert np.hypot(a, b) == pytest.approx(1.0 / (1.0 + warp ** (2 * order)), rel=1e-4)
        assert abs(np.arctan2(b, a)) < 1e-5


def test_designed_once_and_read_only():
    q = zero_phase_butter(2, 0.004)
    assert zero_phase_butter(2, np.float64(0.004)) is q
    assert not q.sos.flags.writeable
    # scipy's default padding: 3 (2 sections + 1) for one second-order section
    assert q.edge == 9


def test_short_or_multidimensional_record_is_refused():
    q = zero_phase_butter(2, 0.004)
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones(q.edge))
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones((2, q.edge)))
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones((2, 2, 100)))
    # a constant passes (unit DC gain, started in its steady state): to 1e-10, the rounding of
    # a pole pair at 0.994 (measured 2e-12)
    np.testing.assert_allclose(q.apply(np.ones(q.edge + 1)), 1.0, rtol=1e-10)

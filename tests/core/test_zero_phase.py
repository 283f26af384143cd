"""The compiled zero-phase Butterworth filter against scipy.signal.sosfiltfilt, bit for bit."""

import numpy as np
import pytest
import scipy.signal

from piezostage._errors import ParameterError
from piezostage._zero_phase import zero_phase_butter


@pytest.mark.parametrize(("order", "wn", "btype"), [
    (2, 0.004, "lowpass"), (2, 0.024, "lowpass"), (1, 0.3, "lowpass"), (5, 0.1, "lowpass"),
    (8, 0.6, "lowpass"), (2, (0.0185, 0.037), "bandpass"), (3, (0.1, 0.4), "bandpass"),
    (2, 0.05, "highpass"),
])
def test_apply_equals_scipy_sosfiltfilt_bit_for_bit(order, wn, btype):
    rng = np.random.default_rng(order)
    q = zero_phase_butter(order, wn, btype=btype)
    sos = scipy.signal.butter(order, wn, btype=btype, output="sos")
    np.testing.assert_array_equal(q.sos, sos)
    for n in (q.edge + 1, q.edge + 7, 1000, 90_000):
        x = 1e-4 + np.cumsum(rng.standard_normal(n)) * 1e-7
        np.testing.assert_array_equal(q.apply(x), scipy.signal.sosfiltfilt(sos, x))


@pytest.mark.parametrize(("order", "wn", "btype"), [(2, 0.002, "lowpass"),
                                                    (2, (0.0185, 0.037), "bandpass")])
def test_records_filtered_together_as_alone(order, wn, btype):
    # the rows of a 2-D record, filtered in one pass, each give scipy's result for it alone
    rng = np.random.default_rng(9)
    q = zero_phase_butter(order, wn, btype=btype)
    sos = scipy.signal.butter(order, wn, btype=btype, output="sos")
    for rows in (1, 2, 3):
        x = np.cumsum(rng.standard_normal((rows, 5000)), axis=1) * [[1e-6], [3.0], [-2e-9]][:rows]
        y = q.apply(x)
        assert y.shape == x.shape
        for row, out in zip(x, y, strict=True):
            np.testing.assert_array_equal(out, scipy.signal.sosfiltfilt(sos, row))


def test_designed_once_and_read_only():
    q = zero_phase_butter(2, 0.004)
    assert zero_phase_butter(2, np.float64(0.004)) is q
    assert not q.sos.flags.writeable and not q.zi.flags.writeable


def test_short_or_2d_record_is_refused():
    q = zero_phase_butter(2, 0.004)
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones(q.edge))
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones((2, q.edge)))
    with pytest.raises(ParameterError, match="padding"):
        q.apply(np.ones((2, 2, 100)))
    scipy.signal.sosfiltfilt(q.sos.copy(), np.ones(q.edge + 1))  # the same bound as scipy's
    with pytest.raises(ValueError):
        scipy.signal.sosfiltfilt(q.sos.copy(), np.ones(q.edge))

"""The compiled error figures of tracking_metrics against the metrics module's numpy functions
(vaf, rms_error, max_abs_error: an independent evaluation of the same definitions)."""

import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage.metrics import max_abs_error, rms_error, tracking_metrics, vaf


@pytest.mark.parametrize("ref", ["sine", "staircase"])
def test_compiled_figures_equal_the_numpy_definitions(ref):
    rng = np.random.default_rng(11)
    n = 20_000
    t = np.arange(n) * 1e-4
    if ref == "sine":
        r = 75e-6 * (1.0 - np.cos(2.0 * np.pi * t))
    else:
        r = 30e-6 * np.floor(t / 0.5)
    y_true = r + 2e-7 * np.sin(40.0 * t) + 1e-8
    y_meas = y_true + 5e-8 * rng.standard_normal(n)
    m = tracking_metrics(t, r, y_meas, y_true)
    # summation order only (numpy's pairwise sums against a sequential loop): 1e-12 relative
    # is about 1e4 times the round-off of 2e4 terms
    assert m.vaf_percent == pytest.approx(vaf(r, y_meas), rel=1e-12)
    assert m.rms_error == pytest.approx(rms_error(r, y_meas), rel=1e-12)
    assert m.max_error == max_abs_error(r, y_meas)  # a maximum: exact
    assert m.rms_error_true == pytest.approx(rms_error(r, y_true), rel=1e-12)
    assert m.max_error_true == max_abs_error(r, y_true)


def test_constant_reference_and_shape_mismatch_are_refused():
    t = np.arange(10) * 1e-4
    with pytest.raises(ParameterError, match="constant"):
        tracking_metrics(t, np.zeros(10), np.ones(10), np.ones(10))
    with pytest.raises(ParameterError, match="shape"):
        tracking_metrics(t, np.arange(10.0), np.ones(9), np.ones(10))

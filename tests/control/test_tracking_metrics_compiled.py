"""The compiled error figures of tracking_metrics against the metrics module's numpy functions
(vaf, rms_error, max_abs_error: an independent evaluation of the same definitions)."""

import itertools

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


def test_settling_and_jumps_equal_their_numpy_definitions():
    # a smooth reference: the settling time is one sample after the last |r - y_true| above
    # 2 % of the range (numpy evaluation of the definition); a staircase: the jumps are the
    # samples whose change exceeds 1 % of the range (as many as its levels minus one)
    n = 20_000
    t = np.arange(n) * 1e-4
    r = 75e-6 * (1.0 - np.cos(2.0 * np.pi * t))
    y_true = r + 10e-6 * np.exp(-t / 0.05)
    m = tracking_metrics(t, r, y_true, y_true)
    last = np.flatnonzero(np.abs(y_true - r) > 0.02 * np.ptp(r))[-1]
    assert m.settling_time == (last + 1) * 1e-4
    stairs = 30e-6 * np.floor(t / 0.5)
    m = tracking_metrics(t, stairs, stairs, stairs)
    assert m.settling_time == 0.0 and m.unsettled_steps == 0 and m.overshoot_percent == 0.0
    from piezostage.metrics import reference_jumps

    expected = np.flatnonzero(np.abs(np.diff(stairs)) > 0.01 * np.ptp(stairs)) + 1
    np.testing.assert_array_equal(reference_jumps(stairs), expected)
    assert expected.size == 3


@pytest.mark.parametrize("ref", ["sine", "staircase"])
def test_scored_in_blocks_equals_the_whole_record_bit_for_bit(ref):
    # the loop scores y_meas block by block (TrackingScore): any split into blocks must give
    # tracking_metrics' figures exactly (sequential sums in the same order), and the
    # steady-state error must be steady_state_error's own value (the same samples, the same
    # numpy mean); the blocks must come in order
    from piezostage.metrics import TrackingScore, steady_state_error

    rng = np.random.default_rng(12)
    n = 30_001
    t = np.arange(n) * 1e-4
    r = (75e-6 * (1.0 - np.cos(2.0 * np.pi * t)) if ref == "sine"
         else 30e-6 * np.floor(t / 0.5))
    y_true = r + 2e-7 * np.sin(40.0 * t) + 1e-8
    y_meas = y_true + 5e-8 * rng.standard_normal(n)
    whole = tracking_metrics(t, r, y_meas, y_true, resonance_frequency=130.0)
    assert whole.steady_state_error == steady_state_error(r, y_meas)
    for cuts in ([0, n], [0, 1, 7, 14_000, 14_001, n], [*range(0, n, 4096), n]):
        score = TrackingScore(r)
        for a, b in itertools.pairwise(cuts):
            score.add(a, y_meas[a:b].copy())
        m = score.metrics(1e-4, y_true, resonance_frequency=130.0)
        assert m.as_dict() == pytest.approx(whole.as_dict(), rel=0, abs=0, nan_ok=True)
        # a reference without steps: the true position block by block as well
        assert score.streams_true == (ref == "sine")
        if score.streams_true:
            for a, b in itertools.pairwise(cuts):
                score.add_true(a, y_true[a:b].copy())
            m = score.metrics(1e-4, resonance_frequency=130.0)
            assert m.as_dict() == pytest.approx(whole.as_dict(), rel=0, abs=0, nan_ok=True)
        else:  # the per-step figures read the whole true position
            with pytest.raises(ParameterError, match=r"y_true.*steps"):
                score.add_true(0, y_true[:10])
    score = TrackingScore(r)
    score.add(0, y_meas[:100])
    with pytest.raises(ParameterError, match="y_meas"):
        score.add(50, y_meas[50:200])  # not the next block
    with pytest.raises(ParameterError, match="y_meas"):
        score.metrics(1e-4, y_true)  # not every sample added
    score.add(100, y_meas[100:])
    with pytest.raises(ParameterError, match="y_true"):
        score.metrics(1e-4)  # no true position, given or added


@pytest.mark.parametrize("start", [0.0, 60e-6])
def test_settled_error_in_blocks_equals_the_whole_record(start):
    # SettledScore fed in blocks gives settled_error's figures bit for bit; a run that starts
    # away from the reference (60 um: a start-up transient) settles where numpy says
    from piezostage.metrics import SettledScore, settled_error

    n = 20_001
    t = np.arange(n) * 1e-4
    r = 75e-6 * (1.0 - np.cos(2.0 * np.pi * t))
    y = r + 3e-7 * np.sin(30.0 * t) + start * np.exp(-t / 0.01)
    whole = settled_error(r, y, band=5e-6)
    k = int(np.flatnonzero(np.abs(r - y) <= 5e-6)[0])
    assert whole.index == k
    e = (r - y)[k:]
    assert whole.vaf_percent == pytest.approx(100 * (1 - np.var(e) / np.var(r[k:])), rel=1e-12)
    for cuts in ([0, n], sorted({0, 1, k, k + 1, 9_000, n}), [*range(0, n, 512), n]):
        score = SettledScore(r, band=5e-6)
        for a, b in itertools.pairwise(cuts):
            score.add(a, y[a:b].copy())
        assert score.result() == whole
    with pytest.raises(ParameterError, match="y"):
        SettledScore(r, band=5e-6).result()  # nothing added


@pytest.mark.parametrize("offset", [0.0, 10e-6, 50e-6])
def test_one_pass_vaf_keeps_its_digits_with_a_large_mean_error(offset):
    # the error's variance is one pass over the blocks, about the first sample's error: a
    # large mean error (an offset of 50 um against 1 um of noise, 1e6 samples) must not cost
    # the digits E[e]^2 - E[e^2] would (5.7e-12 % of VAF without the shift). Truth: numpy's
    # two-pass variances in long double. Band 5e-14 %: 3.5 ulp of a VAF near 100 % (measured
    # 0 to 7.2e-15)
    rng = np.random.default_rng(3)
    n = 1_000_000
    t = np.arange(n) * 1e-4
    r = 75e-6 - 75e-6 * np.cos(2 * np.pi * t)
    y = r - offset - 1e-6 * rng.standard_normal(n)
    m = tracking_metrics(1e-4, r, y, y)
    e = (r - y).astype(np.longdouble)
    exact = 100 * (1 - np.var(e) / np.var(r.astype(np.longdouble)))
    assert abs(m.vaf_percent - float(exact)) <= 5e-14


@pytest.mark.parametrize("lead", [0, 40])
def test_per_level_figures_equal_their_numpy_definitions(lead):
    # settling, overshoot and unsettled levels of a staircase (some never settle)
    # against the definitions evaluated with numpy, level by level
    rng = np.random.default_rng(4)
    n = 12_000
    t = np.arange(n) * 1e-4
    r = 20e-6 * np.floor(t / 0.2) % 100e-6
    r[4000:6000] = 0.0
    y_true = r + 3e-7 * rng.standard_normal(n)
    y_true[5950:6000] += 5e-6  # the level at 0.4 s ends outside its band
    m = tracking_metrics(t, r, y_true, y_true, lead_steps=lead)
    jumps = np.flatnonzero(np.abs(np.diff(r)) > 0.01 * np.ptp(r)) + 1
    bounds = [*jumps, n]
    settle, overshoot, unsettled = 0.0, 0.0, 0
    for a, b in itertools.pairwise(bounds):
        b = max(b - lead if b < n else b, a + 1)
        step = r[a] - r[a - 1]
        out = np.flatnonzero(np.abs(y_true[a:b] - r[a:b]) > 0.02 * abs(step))
        if out.size and out[-1] == b - a - 1:
            unsettled += 1
        elif out.size:
            settle = max(settle, (out[-1] + 1) * 1e-4)
        overshoot = max(overshoot, 100.0 * np.max(np.sign(step) * (y_true[a:b] - r[a:b]))
                        / abs(step))
    assert unsettled == m.unsettled_steps >= 1
    assert m.settling_time == settle and m.overshoot_percent == overshoot

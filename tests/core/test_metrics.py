"""Metrics against hand-computed values."""

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.metrics import (
    max_abs_error,
    rms_error,
    settled_error,
    steady_state_error,
    step_info,
    vaf,
)


def test_vaf_hand_values():
    y_e = np.array([1.0, 2.0, 3.0, 4.0])  # var = 1.25
    y_m = np.array([1.0, 2.0, 3.0, 5.0])  # error [0,0,0,-1]: var = 0.1875
    assert vaf(y_e, y_m) == pytest.approx(100 * (1 - 0.1875 / 1.25), abs=1e-12)
    assert vaf(y_e, y_e) == 100.0
    # a constant offset does not count (variance-based, as Eq. 3.4)
    assert vaf(y_e, y_e + 7.0) == pytest.approx(100.0, abs=1e-12)
    with pytest.raises(ParameterError):
        vaf(np.ones(4), y_m)


def test_rms_and_max_error():
    a = np.array([0.0, 0.0, 0.0, 0.0])
    b = np.array([1.0, -1.0, 1.0, -3.0])
    assert rms_error(a, b) == pytest.approx(np.sqrt((1 + 1 + 1 + 9) / 4))
    assert max_abs_error(a, b) == 3.0


def test_steady_state_error_on_held_levels():
    r = np.repeat([0.0, 1.0, 2.0], 100)
    y = r.copy()
    y[80:100] += 0.1   # settled part of level 0 (last 20 %): error 0.1
    y[100:150] += 5.0  # transient of level 1, outside the last 20 %: ignored
    y[280:300] -= 0.3  # settled part of level 2: error 0.3
    assert steady_state_error(r, y) == pytest.approx((0.1 * 20 + 0.0 + 0.3 * 20) / 60)


def test_steady_state_error_without_held_levels_uses_the_record_tail():
    # a sine never holds a value: the last 20 % of the record counts
    t = np.arange(10_000) * 1e-4
    r = np.sin(2 * np.pi * t)
    y = r.copy()
    y[-2000:] += 0.25
    y[:100] += 9.0  # outside the tail: ignored
    assert steady_state_error(r, y) == pytest.approx(0.25, abs=1e-15)


def _steady_state_error_numpy(r, y, window=None, hold_fraction=0.2):
    # the former numpy form (a second derivation of the runs): np.diff splits the record
    change = np.flatnonzero(np.diff(r) != 0) + 1
    bounds = np.concatenate([[0], change, [r.size]])
    starts, ends = bounds[:-1], bounds[1:]
    held = (ends - starts) >= 10
    picks = []
    for a, b in zip(starts[held], ends[held], strict=True):
        m = window if window is not None else max(1, int(hold_fraction * (b - a)))
        picks.append(np.arange(max(a, b - m), b))
    if not picks:
        m = window if window is not None else max(1, int(hold_fraction * r.size))
        picks = [np.arange(r.size - m, r.size)]
    idx = np.concatenate(picks)
    return float(np.mean(np.abs(r[idx] - y[idx])))


@pytest.mark.parametrize("kind", ["noise", "levels", "rounded", "levels-nan"])
def test_steady_state_error_equals_the_numpy_form(kind):
    # the compiled run detection selects the same samples in the same order: equal to the bit
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(12, 400))
        if kind == "noise":
            r = rng.normal(size=n)
        elif kind == "levels":
            r = np.repeat(rng.normal(size=n // 2 + 1), rng.integers(2, 30))[:n]
        elif kind == "rounded":
            r = np.round(rng.normal(size=n))
        else:
            r = np.repeat(rng.integers(0, 3, size=n // 7 + 1).astype(float), 7)[:n]
            r[rng.integers(0, r.size)] = np.nan
        assert r.size == n  # (windows up to 12 <= n: the numpy form wraps around past it)
        y = r + rng.normal(size=r.size)
        for window in (None, 3, 12):
            for fraction in (0.05, 0.2, 1.0):
                got = steady_state_error(r, y, window=window, hold_fraction=fraction)
                want = _steady_state_error_numpy(r, y, window, fraction)
                assert got == want or (np.isnan(got) and np.isnan(want))


def test_settled_error_against_numpy():
    rng = np.random.default_rng(4)
    t = np.arange(5000) * 1e-4
    r = 1.0 - np.cos(2 * np.pi * t)
    y = r + 0.01 * rng.normal(size=t.size)
    y[:700] = 0.5  # a start-up transient: r passes 0.5 +/- 0.1 first at sample k
    k = int(np.flatnonzero(np.abs(r - y) <= 0.1)[0])
    fig = settled_error(r, y, band=0.1)
    assert fig.index == k
    e = r[k:] - y[k:]
    # sequential against numpy's pairwise sums: round-off of 5000 terms
    assert fig.vaf_percent == pytest.approx(100 * (1 - np.var(e) / np.var(r[k:])), rel=1e-12)
    assert fig.max_error == np.max(np.abs(e))
    none = settled_error(r, r + 1.0, band=0.5)
    assert none.index == -1 and np.isnan(none.vaf_percent)
    assert none.max_error == np.max(np.abs(r - (r + 1.0)))  # the whole run
    assert settled_error(np.ones(10), np.ones(10), band=0.0).vaf_percent == 100.0
    with pytest.raises(ParameterError):
        settled_error(r, y[:-1], band=0.1)
    with pytest.raises(ParameterError):
        settled_error(r, y, band=-1.0)


def test_step_info_first_order():
    # y = 1 - exp(-t/tau): rise 10-90 % = tau ln 9, 2 % settling = tau ln 50, no overshoot
    tau = 0.1
    t = np.arange(0, 2.0, 1e-5)
    y = 1 - np.exp(-t / tau)
    info = step_info(t, y, final_value=1.0)
    assert info.rise_time == pytest.approx(tau * np.log(9), abs=2e-5)  # one sample
    assert info.settling_time == pytest.approx(tau * np.log(50), abs=2e-5)
    assert info.overshoot_percent == 0.0


def test_step_info_second_order_overshoot():
    # underdamped: overshoot = exp(-pi zeta / sqrt(1 - zeta^2))
    zeta, wn = 0.3, 2 * np.pi * 10
    t = np.arange(0, 3.0, 1e-5)
    wd = wn * np.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    info = step_info(t, y, final_value=1.0)
    expected = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))
    assert info.overshoot_percent == pytest.approx(expected, rel=1e-4)
    assert info.peak_time == pytest.approx(np.pi / wd, abs=2e-5)


def test_step_info_measures_from_the_step_time_and_initial_value():
    # y = 3 + 2 (1 - exp(-(t - t0) / tau)) after t0 = 0.1 s: the same figures as from 0 to 1
    tau, t0 = 0.05, 0.1
    t = np.arange(0, 1.0, 1e-5)
    y = 3.0 + 2.0 * np.where(t >= t0, 1 - np.exp(-(t - t0) / tau), 0.0)
    info = step_info(t, y, step_time=t0, final_value=5.0)
    assert info.initial_value == 3.0
    assert info.rise_time == pytest.approx(tau * np.log(9), abs=2e-5)  # one sample each end
    assert info.settling_time == pytest.approx(tau * np.log(50), abs=2e-5)
    # a downward step: the same figures (normalised by the step's sign)
    down = step_info(t, -y, step_time=t0, final_value=-5.0)
    assert down.rise_time == info.rise_time and down.settling_time == info.settling_time


def test_step_info_without_rise_or_settling_is_nan():
    # half-way to the final value: never reaches 90 %, never enters the 2 % band
    t = np.arange(0, 1.0, 1e-4)
    info = step_info(t, 0.5 * (1 - np.exp(-t / 0.05)), final_value=1.0)
    assert np.isnan(info.rise_time) and np.isnan(info.settling_time)
    assert info.overshoot_percent == 0.0


def test_step_info_peak_is_in_the_step_direction():
    # a non-minimum-phase dip to -1.5 before rising to 1: the peak is the maximum (1.0 here),
    # not the largest |y| (python-control's Peak would be 1.5)
    t = np.arange(0, 1.0, 1e-3)
    y = np.where(t < 0.2, -1.5 * np.sin(np.pi * t / 0.2), 1 - np.exp(-(t - 0.2) / 0.02))
    info = step_info(t, y, final_value=1.0)
    assert info.peak == pytest.approx(y.max())
    assert info.peak_time > 0.2 and info.overshoot_percent == 0.0  # not the dip at 0.1 s

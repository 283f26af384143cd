"""PI design: tangent (process-reaction) figures against closed forms, the Ziegler-Nichols rule,
the specification search against an independent step simulation, Eq. (3.7) in SI."""

import math

import control as ct
import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    fopdt_tangent,
    spec_pi,
    thesis_pi,
    ziegler_nichols_pi,
)

from .conftest import assert_settles_at


def _lag_chain_truth(n: int, tau: float = 1.0, gain: float = 1.0):
    """Inflection point of K / (tau s + 1)^n: t = (n-1) tau, slope K m^m e^-m / (m! tau)."""
    m = n - 1
    ti = m * tau
    slope = gain * m**m * math.exp(-m) / (math.factorial(m) * tau)
    yi = gain * (1.0 - math.exp(-m) * sum(m**k / math.factorial(k) for k in range(n)))
    return ti, yi, slope, ti - yi / slope, gain / slope


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_tangent_figures_of_lag_chains(n):
    g = ct.tf([1.0], [1.0, 1.0]) ** n
    f = fopdt_tangent(g)
    ti, yi, slope, L, T = _lag_chain_truth(n)
    # closed forms; the inflection is located by Brent's method on y'' to ~1e-12
    assert f.inflection_time == pytest.approx(ti, rel=1e-9)
    assert f.max_slope == pytest.approx(slope, rel=1e-9)
    assert f.inflection_value == pytest.approx(yi, rel=1e-9)
    assert f.dead_time == pytest.approx(L, rel=1e-8)
    assert f.time_constant == pytest.approx(T, rel=1e-9)
    assert f.gain == pytest.approx(1.0, rel=1e-12)


def test_tangent_scales_with_time_constant_and_gain():
    # K / (tau s + 1)^3 with tau = 2 ms, K = 1.5e-6 m/V: L and T scale with tau, K is the gain
    tau, K = 2e-3, 1.5e-6
    g = ct.tf([K], [tau, 1.0]) ** 1 * ct.tf([1.0], [tau, 1.0]) ** 2
    f = fopdt_tangent(g)
    _, _, _, L, T = _lag_chain_truth(3, tau=tau, gain=K)
    assert f.dead_time == pytest.approx(L, rel=1e-8)
    assert f.time_constant == pytest.approx(T, rel=1e-8)
    assert f.gain == pytest.approx(K, rel=1e-12)


def test_ziegler_nichols_rule():
    g = ct.tf([1.0], [1.0, 1.0]) ** 3
    d = ziegler_nichols_pi(g, sample_time=1e-2)
    _, _, _, L, T = _lag_chain_truth(3)
    # ZN process reaction PI: kp = 0.9 T / (K L), Ti = L / 0.3 (exact arithmetic)
    assert d.kp == pytest.approx(0.9 * T / L, rel=1e-8)
    assert d.ki == pytest.approx(0.3 * d.kp / L, rel=1e-8)
    assert d.process.dead_time == pytest.approx(L, rel=1e-8)
    # ZN on 1/(s+1)^3 gives a stable, oscillatory loop (quarter-decay design)
    assert d.step is not None and d.step.overshoot_percent > 10


def _ct_step(g, kp, ki, duration, ts=1e-4):
    """Unit-step response of the discrete PI loop (ZOH plant, Tustin PI) by python-control."""
    loop = ct.feedback(ct.c2d(ct.tf([kp, ki], [1, 0]), ts, "tustin") * ct.c2d(g, ts, "zoh"), 1)
    t = np.arange(round(duration / ts) + 1) * ts
    return t, ct.step_response(loop, T=t).outputs


def _ct_step_info(g, kp, ki, duration, ts=1e-4):
    """Step figures of that response by python-control's step_info (2 % band)."""
    t, y = _ct_step(g, kp, ki, duration, ts)
    return ct.step_info(y, T=t, SettlingTimeThreshold=0.02)


def test_ziegler_nichols_on_the_stage_model(stage):
    g = stage.nominal_model
    d = ziegler_nichols_pi(g)
    # independent tangent: python-control's step response on a 0.1 us grid, differentiated
    # numerically (central differences: O(dt^2) error, measured 1e-8 relative); the steepest
    # point of the first rise (before 5 ms, the first peak of the resonant response)
    dt = 1e-7
    t = np.arange(0.0, 5e-3, dt)
    y = ct.step_response(g, T=t).outputs
    dy = np.gradient(y, t)
    k = int(np.argmax(dy))
    K = float(np.real(ct.dcgain(g)))
    # rel 1e-6 on values (grid and differences), abs dt on the time (the grid)
    assert d.process.gain == pytest.approx(K, rel=1e-9)
    assert d.process.inflection_time == pytest.approx(t[k], abs=dt)
    assert d.process.max_slope == pytest.approx(dy[k], rel=1e-6)
    assert d.process.dead_time == pytest.approx(t[k] - y[k] / dy[k], rel=1e-4, abs=2 * dt)
    assert d.process.time_constant == pytest.approx(K / dy[k], rel=1e-6)
    # the reported step figures are the discrete loop's (python-control's simulation):
    # one sample of grid difference allowed on the times (no near-tie: the last exit from
    # the 2 % band is 2.5e-5 outside it, 40 x the simulations' agreement); rel 1e-4 on the
    # overshoot (c2d's round-off, measured 1e-6)
    info = _ct_step_info(g, d.kp, d.ki, 0.2)
    assert d.step.rise_time == pytest.approx(info["RiseTime"], abs=1.5e-4)
    assert d.step.settling_time == pytest.approx(info["SettlingTime"], abs=1.5e-4)
    assert d.step.overshoot_percent == pytest.approx(info["Overshoot"], rel=1e-4)


def test_spec_design_reports_figures_an_independent_simulation_confirms(stage):
    g = stage.nominal_model
    d = spec_pi(g)
    # independent check: python-control's discrete loop (ZOH plant, Tustin PI) and step_info
    ts = 1e-4
    t, y = _ct_step(g, d.kp, d.ki, 2.0)
    info = ct.step_info(y, T=t, SettlingTimeThreshold=0.02)
    # same definition of the rise time (10-90 %); one sample of grid difference allowed
    assert d.step.rise_time == pytest.approx(info["RiseTime"], abs=1.5 * ts)
    assert_settles_at(t, y, d.step.settling_time)
    # the thesis's rise-time target is met within 5 %; 20 % overshoot with 0.08 s settling is
    # not reachable by a PI on this plant: the search trades overshoot for settling
    assert info["RiseTime"] == pytest.approx(0.04, rel=0.05)
    assert d.step.settling_time == pytest.approx(0.08, rel=0.1)


def test_spec_design_follows_a_slower_request(stage):
    fast = spec_pi(stage.nominal_model, rise_time=0.04, settling_time=0.08)
    slow = spec_pi(stage.nominal_model, rise_time=0.2, settling_time=0.4, overshoot_percent=0)
    # the slower request's figures, by python-control's simulation of the loop (5 %: the
    # search's tolerance; measured: both targets met to the sample)
    t, y = _ct_step(stage.nominal_model, slow.kp, slow.ki, 2.0)
    info = ct.step_info(y, T=t, SettlingTimeThreshold=0.02)
    assert info["RiseTime"] == pytest.approx(0.2, rel=0.05)
    assert slow.step.settling_time == pytest.approx(0.4, rel=0.05)
    assert_settles_at(t, y, slow.step.settling_time)
    assert info["Overshoot"] < 1.0  # asked for 0 %
    assert slow.ki < fast.ki


# Eq. (3.1)'s eight decades of coefficients make scipy's bilinear solve warn; the result is
# checked against the printed coefficients below
@pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")
def test_thesis_gains_in_si_and_eq_3_12_poles():
    d = thesis_pi()
    assert d.kp == pytest.approx(8.721e6)  # 8721 V/mm
    assert d.ki == pytest.approx(8721 * 2009 * 1e3)  # V/(m s)
    printed = thesis_pi(interpretation="as-printed")
    assert printed.ki == pytest.approx(2009 * 1e3)
    # Eq. (3.12) as printed is the Tustin discretisation of the continuous closed loop of
    # Eq. (3.1) [mm/V] with Eq. (3.7) read as kp (1 + 2009/s) in V/mm: our SI gains, converted
    # back, reproduce its coefficients; the as-printed K_I = 2009 does not
    num312 = np.array([0.1509, -0.2683, -0.0305, 0.2686, -0.12])
    den312 = np.array([1, -3.606, 4.895, -2.965, 0.6768])
    g_mm = ct.tf([0.39, 108.6, 4.9e5], [1, 635.8, 7.6e5, 3.4e8])
    dev, slowest = [], []
    for t in (d, printed):
        c_mm = ct.tf([t.kp / 1e3, t.ki / 1e3], [1, 0])  # V/mm
        cl = ct.c2d(ct.feedback(c_mm * g_mm, 1), 1e-4, "tustin")
        num = np.asarray(cl.num[0][0]) / cl.den[0][0][0]
        den = np.asarray(cl.den[0][0]) / cl.den[0][0][0]
        dev.append(max(np.max(np.abs(num - num312)), np.max(np.abs(den - den312) / np.abs(den312))))
        slowest.append(np.max(np.abs(np.roots(den))))
    # printed to four digits, and Eq. (3.12)'s coefficients are ill-conditioned: 2 % agreement
    assert dev[0] < 0.02
    # K_I = 2009 V/(mm s) alone leaves a closed-loop pole at s = -0.21 rad/s (z = 0.99998),
    # which Eq. (3.12) does not have (its slowest pole has |z| = 0.9947)
    assert np.max(np.abs(np.roots(den312))) < 0.996
    assert slowest[0] < 0.996 < 0.9999 < slowest[1]


def test_bad_plants_are_refused():
    with pytest.raises(ParameterError, match="stable plant"):
        fopdt_tangent(ct.tf([1.0], [1.0, -1.0, 1.0]))
    with pytest.raises(ParameterError, match="proper"):
        fopdt_tangent(ct.tf([1.0, 0.0, 1.0], [1.0, 1.0]))
    with pytest.raises(ParameterError, match="continuous"):
        fopdt_tangent(ct.tf([1.0], [1.0, -0.5], 1e-4))
    with pytest.raises(ParameterError, match="inflection"):
        fopdt_tangent(ct.tf([1.0], [1.0, 1.0]))  # first order: steepest at t = 0
    with pytest.raises(ParameterError, match="settling_time"):
        spec_pi(ct.tf([1.0], [1.0, 1.0]) ** 2, rise_time=0.5, settling_time=0.2)


def test_spec_design_read_back_from_the_disk_cache_is_the_searched_one(tmp_path, monkeypatch):
    """A spec design is stored in the design-model cache and read back to the last bit (a
    second process does not search again); a corrupt entry or another search revision is
    searched again."""
    from piezostage.control import CACHE_ENV, _pi

    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    g = ct.tf([2.0e-6], [1e-4, 2e-2, 1.0]) * ct.tf([1.0], [1e-3, 1.0])
    kw = dict(rise_time=0.05, settling_time=0.12, overshoot_percent=5.0)
    _pi._spec_pi_cached.cache_clear()
    searched = spec_pi(g, **kw)
    (entry,) = tmp_path.glob("spec-pi-*.json")
    _pi._spec_pi_cached.cache_clear()
    calls = []
    real = _pi._spec_pi_search
    monkeypatch.setattr(_pi, "_spec_pi_search", lambda *a: calls.append(a) or real(*a))
    assert spec_pi(g, **kw) == searched and calls == []  # every field equal: no NaN here
    entry.write_text("{not json")
    _pi._spec_pi_cached.cache_clear()
    assert spec_pi(g, **kw) == searched and len(calls) == 1
    monkeypatch.setattr(_pi, "_SPEC_SEARCH_REVISION", _pi._SPEC_SEARCH_REVISION + 1)
    _pi._spec_pi_cached.cache_clear()
    assert spec_pi(g, **kw) == searched and len(calls) == 2
    monkeypatch.setenv(CACHE_ENV, "off")
    _pi._spec_pi_cached.cache_clear()
    assert spec_pi(g, **kw) == searched and len(calls) == 3
    _pi._spec_pi_cached.cache_clear()

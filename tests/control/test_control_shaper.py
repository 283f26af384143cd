"""Input shaping of the tracking reference (ZV/ZVD, Singer & Seering 1990): the shaper's
closed-form properties, its discrete realisation on the stage's mode, and its effect on the
staircase corners and the 1 Hz sine (docs/control.md, "Input shaping")."""

import control as ct
import numpy as np
import pytest
import scipy.signal as ss

from piezostage import ParameterError
from piezostage.cli._main import main
from piezostage.control import (
    CONTROLLERS,
    design_tracking,
    input_shaper,
    residual_vibration,
    thesis_reference,
    track,
    tracking_metrics,
)

TS = 1e-4


@pytest.fixture(scope="module")
def zvd_design(design):
    # the default design: "auto" picks ZVD for the 132 Hz pair (damping 0.086 < 0.3)
    assert design.shaper is not None and design.shaper.kind == "zvd"
    return design


@pytest.fixture(scope="module")
def unshaped_design(stage):
    return design_tracking(stage, shaper="none")


def test_pole_pair_is_a_factor_of_the_plant(stage, mode):
    wn, zeta = mode
    den = np.asarray(stage.nominal_model.den[0][0], dtype=float)
    # s^2 + 2 zeta wn s + wn^2 divides the denominator: its roots are poles of the plant
    roots = np.roots([1.0, 2 * zeta * wn, wn * wn])
    for s in roots:
        assert abs(np.polyval(den, s)) / abs(np.polyval(den, 0)) < 1e-9  # round-off
    # Eq. (3.1)'s lightly damped pair: 132 Hz, damping 0.086 (docs/control.md)
    assert wn / (2 * np.pi) == pytest.approx(132.17, abs=0.01)
    assert zeta == pytest.approx(0.086, abs=5e-4)


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_zero_residual_vibration_for_the_nominal_mode(mode, kind):
    wn, zeta = mode
    sh = input_shaper(kind, wn, zeta, sample_time=TS)
    # Singer & Seering (1990) closed forms: K = exp(-zeta pi / sqrt(1 - zeta^2)), damped half
    # period Td/2 = pi / (wn sqrt(1 - zeta^2)); ZV: (1, K) / (1 + K) at (0, Td/2); ZVD:
    # (1, 2K, K^2) / (1 + K)^2 at (0, Td/2, Td). 1e-12: the formulas' round-off
    k = np.exp(-zeta * np.pi / np.sqrt(1.0 - zeta**2))
    half = np.pi / (wn * np.sqrt(1.0 - zeta**2))
    amps, times = (([1.0, k], [0.0, half]) if kind == "zv"
                   else ([1.0, 2.0 * k, k**2], [0.0, half, 2.0 * half]))
    norm = float(np.sum(amps))
    np.testing.assert_allclose(sh.amplitudes, np.asarray(amps) / norm, rtol=1e-12)
    np.testing.assert_allclose(sh.times - sh.times[0], times, rtol=1e-12, atol=1e-15)
    assert residual_vibration(sh.amplitudes, sh.times, wn, zeta) < 1e-12  # round-off


def test_zvd_is_robust_to_a_shifted_resonance(mode):
    wn, zeta = mode
    zv = input_shaper("zv", wn, zeta, sample_time=TS)
    zvd = input_shaper("zvd", wn, zeta, sample_time=TS)

    def v(sh, w):
        return residual_vibration(sh.amplitudes, sh.times, w, zeta)

    # ZVD's dV/dw is zero at the design frequency: V grows quadratically, ZV's linearly
    for rel in (0.05, 0.1):
        assert v(zvd, wn * (1 + rel)) < 0.25 * v(zv, wn * (1 + rel))
    # closed form for an undamped mode: ZV leaves |cos(pi w / (2 w_n))|
    zv0 = input_shaper("zv", wn, 0.0, sample_time=TS)
    assert residual_vibration(zv0.amplitudes, zv0.times, 1.1 * wn, 0.0) == pytest.approx(
        abs(np.cos(np.pi * 1.1 / 2)), rel=1e-12)


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_discrete_shaper_removes_the_ringing_of_the_mode(mode, kind):
    wn, zeta = mode
    sh = input_shaper(kind, wn, zeta, sample_time=TS)
    g = ct.c2d(ct.tf([wn * wn], [1.0, 2 * zeta * wn, wn * wn]), TS, "zoh")
    b, a = np.asarray(g.num[0][0], float), np.asarray(g.den[0][0], float)
    n = 4000
    step = np.ones(n)
    step[:1000] = 0.0
    ref = sh.apply(step)
    y0 = ss.lfilter(b, a, step)
    y1 = ss.lfilter(b, a, ref)
    tail = slice(1000 + sh.taps.size + 10, n)  # after the last impulse
    ring0 = np.ptp(y0[tail])
    ring1 = np.ptp(y1[tail])
    # splitting fractional delays between samples leaves a little; 2 % of the unshaped ringing
    assert ring1 < 0.02 * ring0
    assert y1[-1] == pytest.approx(1.0, abs=1e-3)  # unit DC gain


def test_preview_removes_the_delay(mode):
    wn, zeta = mode
    sh = input_shaper("zvd", wn, zeta, sample_time=TS)
    centroid = float(np.dot(sh.amplitudes, sh.times))
    assert sh.advance_steps == round(centroid / TS)
    t = np.arange(3000) * TS
    ramp = 1e-3 * t
    err = sh.apply(ramp)[500:2500] - ramp[500:2500]
    # a ramp is delayed by the taps' centroid, then advanced by the rounded centroid:
    # the rest is at most half a sample of the ramp (plus round-off)
    assert np.max(np.abs(err)) <= 0.5 * 1e-3 * TS + 1e-15
    const = np.full(100, 3e-6)
    assert np.allclose(sh.apply(const), const, rtol=0, atol=1e-20)


def test_lead_steps_leave_the_preview_out_of_the_previous_level():
    t = np.arange(4000) * TS
    r = np.where(t >= 0.1, 10e-6, 0.0) + np.where(t >= 0.2, 10e-6, 0.0)
    # the stage moves 30 samples before each corner (a previewed reference), exactly
    y = np.where(t >= 0.1 - 30 * TS, 10e-6, 0.0) + np.where(t >= 0.2 - 30 * TS, 10e-6, 0.0)
    m0 = tracking_metrics(t, r, y, y)
    m1 = tracking_metrics(t, r, y, y, lead_steps=30)
    # without the lead, the early move reads as a 100 % overshoot of the first level that
    # never settles
    assert m0.overshoot_percent == pytest.approx(100.0, rel=1e-9)
    assert m0.unsettled_steps == 1
    assert m1.overshoot_percent == pytest.approx(0.0, abs=1e-9)
    assert m1.unsettled_steps == 0
    assert m1.settling_time == pytest.approx(0.0, abs=1e-12)


def test_bad_shaper_is_refused(stage, mode):
    with pytest.raises(ParameterError, match="shaper"):
        design_tracking(stage, shaper="zvdd")
    with pytest.raises(ParameterError, match="omega_n"):
        input_shaper("zv", 2 * np.pi * 6000, 0.1, sample_time=TS)
    assert main(["compare", "--reference", "staircase", "--shaper", "zvdd"]) == 2


def test_cli_reports_the_shaper(capsys):
    import json

    assert main(["track", "--reference", "staircase", "--duration", "1.8",
                 "--controller", "pi+ff+zpetc", "--shaper", "zv", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["shaper"]["kind"] == "zv"
    # on the identified model's pair: Eq. (3.1)'s 132.17 Hz recovered within 1 Hz (the fit
    # has no phase-lag term by default and bends the poles a little to absorb the
    # hysteresis' lag: 131.8 Hz)
    assert out["shaper"]["frequency"] == pytest.approx(out["resonance_frequency"], rel=1e-12)
    assert out["shaper"]["frequency"] == pytest.approx(132.17, abs=1.0)
    assert out["shaper"]["advance_steps"] == 16  # centroid K/(1+K) T_d/2 = 1.6 ms


@pytest.fixture(scope="module")
def staircase_pairs(stage, unshaped_design, zvd_design):
    ref = thesis_reference("staircase")
    return {c: (track(ref, c, design=unshaped_design, stage=stage, seed=1).metrics,
                track(ref, c, design=zvd_design, stage=stage, seed=1).metrics)
            for c in CONTROLLERS}


def test_zvd_settles_the_staircase_corners(staircase_pairs):
    m = staircase_pairs
    # PI alone keeps the raw reference: the same run with or without the option
    assert m["pi"][1] == m["pi"][0]
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        # measured seed 1: unshaped 32-49 % overshoot, 41-101 % ringing (resonance, ZPETC
        # saturating); shaped 2.7-9.1 % and 4.1-9.4 %. The shaper cuts the overshoot 5.4-18x:
        # asserted at 3x (smallest measured cut 5.4x, PI+FF), a ratio rather than a level
        assert m[c][0].overshoot_percent > 20
        assert m[c][0].ringing_percent > 20
        assert m[c][1].overshoot_percent < m[c][0].overshoot_percent / 3.0
        assert m[c][1].ringing_percent < 0.25 * m[c][0].ringing_percent
        assert m[c][1].unsettled_steps == 0
        assert m[c][1].settling_time < m[c][0].settling_time
        assert m[c][1].vaf_percent > m[c][0].vaf_percent
    # and the shaped ZPETC runs beat PI alone in settling time (52 ms against 88 ms, seed 1)
    assert m["pi+zpetc"][1].settling_time < 0.8 * m["pi"][1].settling_time


def test_zvd_keeps_the_sine(stage, unshaped_design, zvd_design):
    ref = thesis_reference("sine")
    v0 = {c: track(ref, c, design=unshaped_design, stage=stage, seed=1).metrics.vaf_percent
          for c in CONTROLLERS}
    v1 = {c: track(ref, c, design=zvd_design, stage=stage, seed=1).metrics.vaf_percent
          for c in CONTROLLERS}
    for c in CONTROLLERS:
        # the previewed shaper differs from the sine by ~1e-5 of it: VAF within 0.002 %
        assert v1[c] == pytest.approx(v0[c], abs=0.002)


def test_auto_shaper_needs_a_lightly_damped_pair(stage):
    # a well-damped second-order plant (damping 0.5): "auto" shapes nothing, "zvd" still can;
    # a first-order plant has nothing to shape for
    damped = ct.tf([1.02e-6 * 800.0**2], [1.0, 800.0, 800.0**2])
    assert design_tracking(stage, plant=damped).shaper is None
    assert design_tracking(stage, plant=damped, shaper="zvd").shaper.damping == pytest.approx(
        0.5, rel=1e-9)
    first = ct.tf([1.02e-6], [1.0 / 500.0, 1.0])
    assert design_tracking(stage, plant=first).resonance_frequency is None
    with pytest.raises(ParameterError, match="shaper"):
        design_tracking(stage, plant=first, shaper="zv")

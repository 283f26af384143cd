"""The zero-phase input shaper (``shaper_phase="zero"``, docs/control.md "Input shaping"):
closed-form cancellation of the damped mode, symmetry (zero phase), unit DC gain, its cost on
the staircase against the centroid-advanced ZVD (closed form), and its C-runtime realisation
(the preview grows by its half-length; replay to 1e-9 V)."""

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    design_tracking,
    input_shaper,
    residual_vibration,
    thesis_reference,
    track,
)
from piezostage.metrics import vaf
from piezostage.runtime import Controller, controller_params, export_controller

TS = 1e-4


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_zero_phase_shaper_cancels_the_damped_mode(mode, kind):
    wn, zeta = mode
    sh = input_shaper(kind, wn, zeta, sample_time=TS, phase="zero")
    # impulses symmetric about 0, summing to 1, cancelling the damped pole (round-off)
    np.testing.assert_allclose(sh.times, -sh.times[::-1], rtol=0, atol=1e-18)
    np.testing.assert_allclose(sh.amplitudes, sh.amplitudes[::-1], rtol=1e-15)
    assert sh.amplitudes.sum() == pytest.approx(1.0, abs=1e-15)
    assert residual_vibration(sh.amplitudes, sh.times, wn, zeta) < 1e-12
    # the FIR: symmetric about its centre tap (zero phase once advanced by it), unit DC gain
    assert sh.taps.size == 2 * sh.advance_steps + 1
    np.testing.assert_allclose(sh.taps, sh.taps[::-1], rtol=0, atol=1e-17)
    assert sh.taps.sum() == pytest.approx(1.0, abs=1e-14)
    # the discrete FIR's transform at the pole, relative to one tap: the fractional delays
    # split between samples leave < 1e-4 (measured 4e-5 ZV, 2e-5 ZVD)
    s = -zeta * wn + 1j * wn * np.sqrt(1 - zeta * zeta)
    k = np.arange(sh.taps.size) - sh.advance_steps
    assert abs(np.sum(sh.taps * np.exp(-s * k * TS))) < 1e-4
    # undamped ZV: the closed form (1/4, 1/2, 1/4) at -T/2, 0, T/2
    sh0 = input_shaper("zv", wn, 0.0, sample_time=TS, phase="zero")
    np.testing.assert_allclose(sh0.amplitudes, [0.25, 0.5, 0.25], rtol=1e-15)
    # the Hann window spans a quarter of the damped period (rounded to an odd sample count)
    td = 2 * np.pi / (wn * np.sqrt(1 - zeta * zeta))
    assert abs(sh.smoothing - td / 4) <= TS


def test_zero_phase_shaper_keeps_a_ramp_and_a_constant(mode):
    wn, zeta = mode
    sh = input_shaper("zv", wn, zeta, sample_time=TS, phase="zero")
    ramp = 1e-3 * np.arange(3000) * TS
    # symmetric taps centred on the sample: a ramp passes exactly (round-off)
    np.testing.assert_allclose(sh.apply(ramp)[200:2800], ramp[200:2800], rtol=0, atol=1e-18)
    const = np.full(300, 3e-6)
    np.testing.assert_allclose(sh.apply(const), const, rtol=1e-14)


def test_zero_phase_staircase_cost_closed_form(mode):
    # a 30 um step through the unsmoothed zero-phase ZV leaves a^2 h^2 T_d of squared error
    # (a = 1 / (2 + 2 cosh x) before and after the corner); the centroid ZVD leaves
    # h^2 sum_i c_i^2 dt_i over its three sub-steps; the smoothing adds little. The staircase
    # (8 steps over 9 s, var(r) = 1556 um^2) then caps the VAF at 100 - cost / var
    wn, zeta = mode
    r = thesis_reference("staircase").values
    zero = input_shaper("zv", wn, zeta, sample_time=TS, phase="zero")
    zvd = input_shaper("zvd", wn, zeta, sample_time=TS)
    a = zero.amplitudes[0]
    td = 2 * zero.times[-1]
    cost_zero = 8 * a * a * (30e-6) ** 2 * td / 9.0
    cap_zero = 100 * (1 - cost_zero / np.var(r))
    # the Hann smoothing only adds error (it rounds the sub-steps): measured +16 %
    assert 100 - cap_zero <= 100 - vaf(r, zero.apply(r)) <= 1.25 * (100 - cap_zero)
    # the centroid-advanced ZVD costs more: its cap is below the 99.95 % + the
    # 0.016 % that 0.5 um of sensor noise costs; the zero-phase ZV's is above it
    assert vaf(r, zvd.apply(r)) < 99.966 < vaf(r, zero.apply(r))


def test_zero_phase_is_an_option_of_the_design(stage, design):
    d = design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                        hysteresis_rest_state=design.hysteresis_rest_state, shaper="zv",
                        shaper_phase="zero")
    assert d.shaper.phase == "zero" and d.info()["shaper"]["phase"] == "zero"
    assert design.shaper.phase == "centroid"  # the default is unchanged
    with pytest.raises(ParameterError, match="shaper_phase"):
        design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                        shaper_phase="causal")


@pytest.fixture(scope="module")
def zero_design(stage, design):
    return design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                           hysteresis_rest_state=design.hysteresis_rest_state, shaper="zv",
                           shaper_phase="zero")


def test_runtime_preview_grows_by_the_half_length(zero_design):
    p = controller_params(zero_design, "pi+ff+zpetc")
    assert p.preview == zero_design.shaper.advance_steps + zero_design.zpetc_ff.preview_steps
    # the C shaper ring and ZPETC against the offline whole-array filters (second derivation)
    n = 4000
    t = np.arange(n) * TS
    r = 40e-6 + 20e-6 * ((t > 0.1) & (t < 0.25)) + 10e-6 * np.sin(2 * np.pi * 5 * t) * (
        (t > 0.25) & (t < 0.35))
    offline = zero_design.zpetc_ff.apply(zero_design.shaper.apply(r))
    ctl = Controller(p)
    got = np.empty(n)
    for k in range(n):
        ctl.step(r[min(k + p.preview, n - 1)], r[k])
        got[k] = ctl.signals()["r_loop"]
    # round-off of two filter forms (the ZPETC's poles near z = 1; see test_runtime_c)
    np.testing.assert_allclose(got[:n - p.preview], offline[:n - p.preview], rtol=0,
                               atol=5e-14)


def test_exported_zero_phase_design_replays(zero_design, stage, tmp_path):
    out = export_controller(zero_design, "pi+ff+zpetc", tmp_path / "exp", stage=stage, seed=0)
    data = np.loadtxt(out.directory / "vectors.csv", delimiter=",", skiprows=1)
    r, y, u = data[:, 0], data[:, 1], data[:, 2]
    assert out.preview_steps == zero_design.shaper.advance_steps + \
        zero_design.zpetc_ff.preview_steps
    ctl = Controller(controller_params(zero_design, "pi+ff+zpetc"))
    assert np.max(np.abs(ctl.run(r, y) - u)) <= 1e-9  # the replay bound, V


def test_zero_phase_shaper_tracks_the_staircase(stage, zero_design):
    # PI+FF+ZPETC on the staircase: the continuous, centred reference lets the ZPETC follow
    # the corner (measured 99.950 %, seed 0, against 99.892 % behind the centroid ZVD)
    m = track(thesis_reference("staircase"), "pi+ff+zpetc", design=zero_design, stage=stage,
              seed=0).metrics
    assert m.vaf_percent > 99.94  # 0.01 % below the measured value: noise from seed to seed


def test_cli_shaper_phase(capsys):
    from piezostage.cli._main import main

    assert main(["track", "--reference", "staircase", "--duration-s", "0.9", "--shaper", "zv",
                 "--shaper-phase", "zero"]) == 0
    assert "ZV zero-phase at 132" in capsys.readouterr().out
    assert main(["track", "--shaper-phase", "causal"]) == 2
    err = capsys.readouterr().err
    assert "--shaper-phase" in err and "centroid, zero" in err

"""The virtual stage against the thesis's figures and its own invariants."""

import numba
import numpy as np
import pytest

from piezostage import ParameterError, signals
from piezostage.hysteresis import loop_width
from piezostage.stage import (
    StageParameters,
    VirtualStage,
    modal_blocks,
    output,
    sensor_reading,
    stage_step,
)


def test_step_150_v_settles_near_153_um(stage):
    sig = signals.step(amplitude=150.0, duration=1.1, step_time=0.1)
    r = stage.simulate(sig.values, seed=0)
    final = np.mean(r.y[-1000:])
    # issue: 153 um +/- 5 % at 150 V (thesis 3.8); the calibration makes the 1 s value 153 um
    assert final == pytest.approx(153e-6, rel=0.05)
    assert np.mean(r.y_true[-100:]) == pytest.approx(153e-6, rel=0.01)


def test_chirp_frf_matches_eq_3_1_shape(stage):
    # a 40 s log chirp 1 -> 200 Hz; FRF by the ratio of full-record FFTs over the excited band
    sig = signals.log_chirp(f0=1.0, f1=200.0, duration=40.0, amplitude=40.0, offset=75.0)
    r = stage.simulate(sig.values, seed=3)
    n = r.u.size
    f = np.fft.rfftfreq(n, stage.params.sample_time)
    U = np.fft.rfft(r.u - r.u.mean())
    Y = np.fft.rfft(r.y - r.y.mean())
    band = (f >= 2.0) & (f <= 150.0)
    H = Y[band] / U[band]
    G = stage.nominal_model(2j * np.pi * f[band])
    # the zero-order hold delays by half a sample: part of the digital set-up, not of Eq. (3.1)
    w = 2 * np.pi * f[band]
    H = H * np.exp(0.5j * w * stage.params.sample_time)
    # the twin's small-signal gain at this amplitude: rate-independent hysteresis acts as one
    # complex describing-function gain (magnitude and a constant lag) at every frequency
    low = f[band] <= 10.0
    k = np.mean(H[low] / G[low])
    ratio = H / (k * G)
    # smooth over 1/24 octave to average the noise and the chirp's spectral ripple
    logf = np.log2(f[band])
    centers = np.arange(logf[0] + 1 / 48, logf[-1], 1 / 24)
    mag_db, phase_deg = [], []
    for c in centers:
        sel = np.abs(logf - c) <= 1 / 48
        z = np.mean(ratio[sel])
        mag_db.append(20 * np.log10(np.abs(z)))
        phase_deg.append(np.degrees(np.angle(z)))
    mag_db, phase_deg = np.array(mag_db), np.array(phase_deg)
    # issue: within 1.5 dB and 10 degrees from 2 to 150 Hz (measured: 0.15 dB, 0.7 degrees;
    # the describing-function gain k is 0.84 with a 9.4 degree lag at +/-40 V)
    assert np.max(np.abs(mag_db)) < 1.5, np.max(np.abs(mag_db))
    assert np.max(np.abs(phase_deg)) < 10.0, np.max(np.abs(phase_deg))


def test_triangle_loop_width_between_5_and_20_percent(stage):
    sig = signals.triangle(duration=4.0, cycles=2)
    r = stage.simulate(sig.values, seed=1)
    last = r.t >= 2.0
    w = loop_width(r.u[last], r.y[last])
    assert 0.05 < w < 0.20


def test_same_seed_same_numbers_different_seed_different_noise(stage):
    u = signals.sine(duration=0.5).values
    a = stage.simulate(u, seed=7)
    b = stage.simulate(u, seed=7)
    c = stage.simulate(u, seed=8)
    np.testing.assert_array_equal(a.y, b.y)
    assert np.any(a.y != c.y)
    np.testing.assert_array_equal(a.y_true, c.y_true)  # the noise is the only random part
    # measured noise: 0.5 um RMS default (quantisation adds ~LSB/sqrt(12) = 27 nm)
    assert np.std(a.y - a.y_true) == pytest.approx(0.5e-6, rel=0.05)


def test_noise_drawn_in_chunks_beside_the_kernel_is_the_one_stream(stage):
    """A record of several noise chunks (drawn in a helper thread, the last one partial) gives
    bit for bit what the kernel gives in one call on noise(n, seed) drawn at once."""
    from piezostage.stage import run_open_loop

    u = signals.log_chirp(f0=10.0, f1=150.0, duration=17.00013).values  # 170 001 samples
    r = stage.simulate(u, seed=11)
    A, B, C, band, pv = stage.kernel_arrays()
    x, st = stage.initial_state()
    outs = [np.empty(u.size) for _ in range(3)]
    run_open_loop(stage.check_command(u), stage.noise(u.size, 11), A, B, C, band, pv, x, st,
                  *outs)
    for got, want in zip((r.u, r.y_true, r.y), outs, strict=True):
        np.testing.assert_array_equal(got, want)


def test_amplifier_limits_and_dac_quantisation(stage):
    p = stage.params
    sig = signals.step(amplitude=150.0, duration=0.05, step_time=0.01)
    r = stage.simulate(sig.values, seed=0)
    slope = np.max(np.abs(np.diff(r.u))) / p.sample_time
    assert slope <= p.slew_rate * (1 + 1e-12)
    lsb = 2 * p.dac_range / 2**p.dac_bits * p.amplifier_gain
    settled = r.u[-10:]
    np.testing.assert_allclose(settled / lsb, np.round(settled / lsb), atol=1e-9)


@pytest.mark.parametrize("den, mul, lsb, full_scale", [
    (1.5, 5000.0, 20 / 2**16, 10.0),  # the ADC path: sensor gain, sensitivity, 16 bits
    (50.0, 1.0, 20 / 2**16, 10.0),  # the DAC path: amplifier gain
    (1.7, 3.3, 1e-3, 5.0),  # a non-dyadic step
    (3.0, 1.0, 0.1, 1e6),  # codes far beyond 2**16
])
def test_division_free_quantiser_gives_the_divisions_bits(den, mul, lsb, full_scale):
    # _quantise_scaled (the codes from x K + 0.5, the divisions only near a code's edge) against
    # the plain _quantise(x / den * mul) it replaces, bit for bit: random inputs over the range
    # and beyond, and inputs placed on the edges between codes and one and two ulp beside them
    # (where the estimate cannot decide and the exact divisions must be taken)
    from piezostage.stage._kernel import _quantise, _quantise_scaled

    @numba.njit
    def both(x, out1, out2):
        for i in range(x.size):
            out1[i] = _quantise(x[i] / den * mul, lsb, full_scale)
            out2[i] = _quantise_scaled(x[i], den, mul, lsb, full_scale)

    rng = np.random.default_rng(17)
    span = full_scale * den / mul
    edges = (rng.integers(-40_000, 40_000, 100_000) - 0.5) * lsb * den / mul
    x = np.concatenate([rng.uniform(-1.2 * span, 1.2 * span, 500_000), edges,
                        np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf),
                        np.nextafter(np.nextafter(edges, np.inf), np.inf),
                        [np.nan, np.inf, -np.inf, 0.0, -0.0, 1e300, -1e300]])
    a, b = np.empty_like(x), np.empty_like(x)
    both(x, a, b)
    np.testing.assert_array_equal(a.view(np.int64)[~np.isnan(a)], b.view(np.int64)[~np.isnan(a)])
    assert np.array_equal(np.isnan(a), np.isnan(b))


def test_open_loop_passes_equal_per_sample_kernel(stage):
    # the three-pass open loop and the per-sample closed-loop kernel are one physics
    u = signals.staircase(amplitude=100.0, steps=2, dwell=0.05).values
    r = stage.simulate(u, seed=5)
    A, B, C, band, pv = stage.kernel_arrays()
    x, st = stage.initial_state()
    noise = stage.noise(u.size, 5)

    @numba.njit
    def loop(u, noise, A, B, C, band, blocks, pv, x, h, up, q):
        work = np.empty_like(x)
        y = np.empty(u.size)
        for k in range(u.size):
            y[k] = sensor_reading(output(x, C), noise[k], pv)
            up, h, q = stage_step(x, h, q, up, u[k], A, B, band, blocks, pv, work)
        return y

    y = loop(u, noise, A, B, C, band, modal_blocks(A, band), pv, x, st[0], st[1], st[2])
    # the modal pass sums the blocks' outputs in another order: equal to round-off (1e-15 m)
    # except where that round-off crosses a quantisation threshold (one ADC LSB, rare)
    lsb = 2 * stage.params.adc_range / 2**stage.params.adc_bits / stage.params.sensor_sensitivity
    diff = np.abs(y - r.y)
    assert np.all(diff <= 1.5 * lsb * stage.params.sensor_gain)
    assert np.mean(diff > 0) < 1e-3


def test_creep_switch():
    u = signals.step(amplitude=100.0, duration=3.0, step_time=0.1).values
    with_creep = VirtualStage().simulate(u, seed=0).y_true
    no_creep = VirtualStage(StageParameters(creep_per_decade=0.0)).simulate(u, seed=0).y_true
    # with creep the output keeps rising between 1 s and 3 s (elements of 1 s and 10 s time
    # constant, 1 % per decade); without it the output is flat once the resonance has decayed
    rise_creep = with_creep[-1] / with_creep[11000] - 1
    rise_flat = no_creep[-1] / no_creep[11000] - 1
    assert 0.003 < rise_creep < 0.03
    assert abs(rise_flat) < 1e-6


def test_nominal_model_is_eq_3_1_rescaled_to_the_stroke(stage):
    # (replaces a check of G(0) = stroke / voltage_max, the formula that defines the model, and
    # of pole frequencies rounded to 0.1 Hz 0.02 Hz from a rounding tie) Eq. (3.1) as printed
    # in the thesis, in mm/V, typed here rather than read from the twin's parameters:
    num, den = [0.39, 108.6, 4.9e5], [1.0, 635.8, 7.6e5, 3.4e8]
    f = np.array([0.1, 10.0, 78.0, 132.0, 200.0, 1000.0])
    s = 2j * np.pi * f
    eq31 = 1e-3 * np.polyval(num, s) / np.polyval(den, s)  # m/V
    # the twin keeps the shape of Eq. (3.1) and sets the gain from the measured stroke (153 um
    # at 150 V, thesis 3.8) instead of Eq. (3.1)'s 216 um: one real factor at every frequency
    factor = (153e-6 / 150.0) / (1e-3 * 4.9e5 / 3.4e8)
    np.testing.assert_allclose(stage.nominal_model(s) / eq31, factor, rtol=1e-9)
    assert factor == pytest.approx(153 / 216.2, rel=1e-3)  # the docs' 216 / 153 = 1.41
    # the poles are the roots of Eq. (3.1)'s denominator (Vieta: their polynomial is it)
    np.testing.assert_allclose(np.real(np.poly(stage.nominal_model.poles())), den, rtol=1e-9)


def test_bad_parameters_and_commands(stage):
    with pytest.raises(ParameterError, match="u = 160"):
        stage.simulate(np.array([0.0, 160.0]))
    with pytest.raises(ParameterError, match="voltage_max"):
        StageParameters(voltage_max=-1.0)
    with pytest.raises(ParameterError, match="noise_rms"):
        StageParameters(noise_rms=-1e-6)
    with pytest.raises(ParameterError, match=r"stage\.nonsense"):
        StageParameters().replace(nonsense=1.0)
    with pytest.raises(ParameterError, match="bw_alpha"):
        _ = VirtualStage(StageParameters(bw_alpha=1.2)).hysteresis


def test_toml_override(tmp_path):
    cfg = tmp_path / "stage.toml"
    cfg.write_text("[stage]\nnoise_rms = 0.0\nslew_rate = 2e4\n")
    p = StageParameters.from_toml(cfg)
    assert p.noise_rms == 0.0 and p.slew_rate == 2e4
    assert p.sample_time == StageParameters().sample_time


def test_every_parameter_is_documented():
    import dataclasses
    from pathlib import Path

    from piezostage.stage import PARAMETER_DOCS

    fields = [f.name for f in dataclasses.fields(StageParameters)]
    assert list(PARAMETER_DOCS) == fields
    doc = (Path(__file__).parents[2] / "docs" / "virtual_stage.md").read_text()
    for name in fields:
        assert f"`{name}`" in doc

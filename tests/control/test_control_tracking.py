"""Tracking on the virtual stage (thesis 3.7): the qualitative findings, the metrics, and the
refusal of bad input. Figures are for seed 1; docs/control.md tabulates them."""

import numpy as np
import pytest

from piezostage import DataFileError, ParameterError
from piezostage.control import (
    CONTROLLERS,
    read_reference,
    thesis_reference,
    track,
    tracking_metrics,
)


@pytest.fixture(scope="module")
def sine_runs(stage, design):
    ref = thesis_reference("sine")
    return {c: track(ref, c, design=design, stage=stage, seed=1) for c in CONTROLLERS}


def test_feedforward_and_zpetc_beat_pi_on_the_sine(sine_runs):
    v = {c: r.metrics.vaf_percent for c, r in sine_runs.items()}
    rms = {c: r.metrics.rms_error for c, r in sine_runs.items()}
    # PI alone lags the 1 Hz sine (about 99.25 %); each addition removes most of the error.
    # Robust facts, not a ranking: over seeds 0-4 and the twin variations of docs/control.md
    # the RMS ratio PI / X is 4.1 to 7.9 and X's VAF at least 99.947 % (the ranking of the
    # three, decided by 0.0002-0.003 %, is reported there, not tested)
    assert v["pi"] < 99.5
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        assert v[c] > 99.9
        assert rms[c] < rms["pi"] / 3


@pytest.mark.parametrize("seed", [1, *(pytest.param(s, marks=pytest.mark.slow)
                                        for s in (2, 3, 4, 5))])
def test_staircase_corners(stage, design, seed):
    # thesis 3.7 (Fig. 3.27): "the PI controller only makes the system oscillate while
    # converging"; FF and/or ZPETC settle "as an overdamped system"
    ref = thesis_reference("staircase")
    m = {c: track(ref, c, design=design, stage=stage, seed=seed).metrics for c in CONTROLLERS}
    # PI alone: each corner rings at the resonance while the integrator converges (measured
    # seed 1 with the identified design: 17.0 % of the 30 um step peak to peak) but barely
    # overshoots (0.9 %). The robust finding: PI+FF, whose reference is ZVD-shaped, rings
    # less than half as much (4.2 %; overshoot of the three: 2.7-9.1 %). Whether ZPETC rings less than PI depends on how well the
    # identified plant's pole pair matches (8.8-16 % with the default fit, 4-10 % with the
    # phase-lag fit): reported in docs/control.md, not asserted.
    assert m["pi"].ringing_percent > 8
    assert m["pi"].overshoot_percent < 3
    assert m["pi+ff"].ringing_percent < 0.5 * m["pi"].ringing_percent
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        assert m[c].overshoot_percent < 15
    # every run settles on every level, the last (0 um at 0 V, the exercised stage's rest
    # position) included
    for c in CONTROLLERS:
        assert m[c].unsettled_steps == 0
        assert m[c].vaf_percent > 99


def test_literal_structure_rings_on_the_corners(stage, literal_design):
    # without the shaper, FF and ZPETC command each sharp corner at once: the resonance
    # (damping 0.086) rings and ZPETC's inverse saturates the amplifier (docs/control.md)
    ref = thesis_reference("staircase")
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        m = track(ref, c, design=literal_design, stage=stage, seed=1).metrics
        assert m.overshoot_percent > 20  # measured 43-64 %
        assert m.ringing_percent > 20


def test_zpetc_output_has_preview(stage, literal_design):
    ref = thesis_reference("staircase")
    res = track(ref, "pi+zpetc", design=literal_design, stage=stage, seed=1)
    k = 10000  # first corner at 1 s
    # one sample of preview: the filtered reference moves one sample before the corner
    assert res.r_loop[k - 2] == pytest.approx(0.0, abs=1e-12)
    assert res.r_loop[k - 1] > 30e-6


def test_metrics_on_known_signals():
    ts = 1e-4
    t = np.arange(4000) * ts
    r = np.where(t >= 0.1, 10e-6, 0.0)
    # a first-order approach with tau = 10 ms: settles into 2 % after tau ln 50 = 39.1 ms
    y = np.where(t >= 0.1, 10e-6 * (1 - np.exp(-(t - 0.1) / 0.01)), 0.0)
    m = tracking_metrics(t, r, y, y)
    assert m.settling_time == pytest.approx(0.01 * np.log(50), abs=ts)
    assert m.overshoot_percent == pytest.approx(0.0, abs=1e-9)
    assert m.unsettled_steps == 0
    # 5 % overshoot, then settled exactly
    y2 = r.copy()
    y2[1000:1010] = 10.5e-6
    m2 = tracking_metrics(t, r, y2, y2)
    assert m2.overshoot_percent == pytest.approx(5.0, rel=1e-9)
    assert m2.settling_time == pytest.approx(10 * ts, abs=1e-12)


def test_bad_input_is_refused(stage, design, tmp_path):
    ref = thesis_reference("sine")
    with pytest.raises(ParameterError, match="controller"):
        track(ref, "pid", design=design, stage=stage)
    with pytest.raises(ParameterError, match="stroke"):
        track(ref.values * 1.1, "pi", design=design, stage=stage)  # 165 um peak
    with pytest.raises(ParameterError, match="stroke"):
        track(ref.values - 1e-6, "pi", design=design, stage=stage)
    with pytest.raises(ParameterError, match="sample time"):
        track(thesis_reference("sine", sample_time=2e-4), "pi", design=design, stage=stage)
    f = tmp_path / "ref.csv"
    f.write_text("t,r\n0,0\n0.0002,1e-6\n0.0004,2e-6\n")
    with pytest.raises(DataFileError, match="sample time"):
        read_reference(f)
    f.write_text("t,x\n0,0\n0.0001,1e-6\n")
    with pytest.raises(DataFileError, match="header"):
        read_reference(f)
    f.write_text("t,r\n0,0\n0.0001,1e-6\n0.0002,2e-6\n")
    assert read_reference(f).values[-1] == pytest.approx(2e-6)


def test_twin_keeps_its_hysteresis_under_dither(stage):
    # the PI turns sensor noise into ~0.3 V RMS of dither on the command. A plain n = 1
    # Bouc-Wen operator loses h by about 2 beta |du| per reversal and its loop collapses; the
    # twin drives its state through a 1 V play, so its loop survives (docs/virtual_stage.md)
    from piezostage.hysteresis import bouc_wen_response, loop_width
    from piezostage.signals import triangle

    u = triangle(amplitude=74, offset=75, duration=4, cycles=2).values
    dither = np.clip(u + 0.3 * np.random.default_rng(0).standard_normal(u.size), 0, 150)
    half = slice(u.size // 2, None)
    op_clean = loop_width(u[half], bouc_wen_response(u, stage.hysteresis)[0][half])
    op_noisy = loop_width(u[half], bouc_wen_response(dither, stage.hysteresis)[0][half])
    assert op_noisy < 0.25 * op_clean  # the bare operator: 12.7 % -> 1.8 %
    twin_clean = stage.simulate(u, seed=0)
    twin_noisy = stage.simulate(dither, seed=0)
    w_clean = loop_width(u[half], twin_clean.y_true[half])
    w_noisy = loop_width(u[half], twin_noisy.y_true[half])
    assert w_noisy > 0.8 * w_clean  # the twin keeps most of its loop (measured in the docs)

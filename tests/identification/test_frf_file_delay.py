"""FRF files (read, write, round trip), periodic FRF estimation, delay estimation and the
delayed discrete plant (issue 12, points 4, 5 and the periodic option of 7)."""

import json

import control as ct
import numpy as np
import pytest
import scipy.signal

from piezostage._errors import DataFileError
from piezostage.cli._main import main
from piezostage.data import Record, write_record
from piezostage.identification import (
    FrequencyResponse,
    PlantModel,
    discrete_plant_delayed,
    estimate_frf,
    fit_transfer_function,
    load_model,
    read_frf,
    save_model,
    simulate_model,
    write_frf,
)

NUM, DEN = [0.39e-6, 108.6e-6, 4.9e-1], [1.0, 635.8, 7.6e5, 3.4e8]  # Eq. 3.1's shape, m/V
F = np.geomspace(1.0, 300.0, 400)
TS = 1e-4


def _frf(delay=0.0, sample_time=float("nan"), noise=0.0, seed=0):
    s = 2j * np.pi * F
    h = np.polyval(NUM, s) / np.polyval(DEN, s) * np.exp(-s * delay)
    if noise:
        rng = np.random.default_rng(seed)
        h = h * (1 + noise / np.sqrt(2) * (rng.standard_normal(F.size)
                                           + 1j * rng.standard_normal(F.size)))
    return FrequencyResponse(frequency=F, response=h, coherence=np.full(F.size, 0.99),
                             method="fft", sample_time=sample_time)


def test_frf_file_round_trip_and_fit(tmp_path):
    frf = _frf()
    path = write_frf(tmp_path / "frf.csv", frf)
    back = read_frf(path)
    # 17 significant digits: the same numbers
    np.testing.assert_array_equal(back.frequency, frf.frequency)
    np.testing.assert_allclose(back.response, frf.response, rtol=1e-15)
    np.testing.assert_array_equal(back.coherence, frf.coherence)
    assert np.isnan(back.sample_time)  # an analytic FRF: no ZOH, default delay 0
    fit = fit_transfer_function(back, 3)
    # noiseless closed-form FRF: the poles of Eq. 3.1 to 1e-6
    for p in np.roots(DEN):
        assert np.min(np.abs(fit.poles - p)) < 1e-6 * abs(p)
    assert fit.plant_delay == 0.0


def test_magnitude_db_phase_deg_file(tmp_path):
    frf = _frf()
    p = tmp_path / "analyser.csv"
    lines = ["# network analyser export: magnitude dB re 1 m/V, phase deg",
             "frequency_hz,magnitude_db,phase_deg,coherence"]
    lines += [f"{float(f)!r},{float(20 * np.log10(abs(h)))!r},"
              f"{float(np.degrees(np.angle(h)))!r},1"
              for f, h in zip(frf.frequency, frf.response, strict=True)]
    p.write_text("\n".join(lines) + "\n")
    back = read_frf(p)
    np.testing.assert_allclose(back.response, frf.response, rtol=1e-12)
    assert back.method == "file analyser.csv"


@pytest.mark.parametrize("text, word", [
    ("frequency_hz,re\n1,2\n", "re, im"),
    ("f,re,im\n1,2,3\n", "unknown column"),
    ("frequency_hz,re,im\n2,1,0\n1,1,0\n", "increasing"),
    ("frequency_hz,re,im,coherence\n1,1,0,1.5\n", "coherence"),
    ("# sample_time = -1\nfrequency_hz,re,im\n1,1,0\n", "sample_time"),
])
def test_bad_frf_files(tmp_path, text, word):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(DataFileError, match=word):
        read_frf(p)


def test_delay_auto_recovers_a_known_delay():
    # 3.4 samples of pure delay beyond the ZOH's half sample, 0.5 % complex noise
    tau = 3.4 * TS
    frf = _frf(delay=tau + 0.5 * TS, sample_time=TS, noise=0.005, seed=2)
    fit = fit_transfer_function(frf, 3, delay="auto")
    assert fit.delay_estimated
    # 0.05 sample = 5 us: the noise moves the phase by ~0.3 deg at the top frequency (300 Hz),
    # i.e. ~3 us of delay; the search's own tolerance is 1e-2 sample
    assert fit.plant_delay == pytest.approx(tau, abs=0.05 * TS)
    assert fit.plant.delay == fit.plant_delay and not hasattr(fit.model, "delay")
    # a fit that ignores the delay is visibly worse on the same data
    assert fit_transfer_function(frf, 3).fit_percent < fit.fit_percent - 1


def test_delay_and_phase_lag_are_stored(tmp_path):
    frf = _frf(delay=2.0 * TS + 0.5 * TS, sample_time=TS)
    fit = fit_transfer_function(frf, 3, delay="auto", fit_phase_offset=True)
    path = save_model(tmp_path / "tf.json", fit.plant)
    doc = json.loads(path.read_text())
    assert doc["delay"] == pytest.approx(2.0 * TS, abs=1e-3 * TS)
    assert doc["phase_lag"] == pytest.approx(0.0, abs=np.radians(0.01))  # a linear plant
    back = load_model(path)
    assert back.delay == doc["delay"] and back.phase_lag == doc["phase_lag"]


def test_discrete_plant_with_delay_is_exact():
    g = ct.tf(NUM, DEN)
    # without delay: python-control's ZOH of the state space (its transfer-function form
    # loses ~1e-4 on a plant in m/V, which discrete_plant_delayed avoids)
    zoh = ct.c2d(ct.ss(g), TS, "zoh")
    z = np.exp(2j * np.pi * F * TS)
    np.testing.assert_allclose(discrete_plant_delayed(g, TS, delay=0.0)(z), zoh(z), rtol=1e-9)
    t = np.arange(300) * TS
    fine = np.arange(0, 300 * TS, TS / 100)
    y_fine = ct.step_response(ct.ss(g), T=fine).outputs
    for tau in (2.0 * TS, 2.7 * TS, 0.3 * TS):
        gd = discrete_plant_delayed(g, TS, delay=tau)
        y = ct.step_response(gd, T=t).outputs
        # a ZOH step is exact: the continuous step response delayed by tau, at the samples
        # (tau on the fine grid, so the interpolation only picks grid values)
        ref = np.interp(t - tau, fine, y_fine, left=0.0)
        np.testing.assert_allclose(y, ref, rtol=0, atol=1e-9 * np.max(np.abs(ref)))
    assert discrete_plant_delayed(PlantModel(tf=g, delay=3 * TS), TS)(np.exp(1j * 0.3)) == pytest.approx(
        zoh(np.exp(1j * 0.3)) * np.exp(-3j * 0.3), rel=1e-9)


def test_periodic_frf_drops_the_transient():
    # a periodic multisine through a known discrete filter, from rest: after one period the
    # response is periodic (pole radius 0.95: 0.95^1000 ~ 1e-22), so the periodic estimate on
    # the remaining periods is the filter's exact response on the excited lines
    L, P = 1000, 6
    rng = np.random.default_rng(0)
    k = np.arange(1, 200)
    period = np.sum(np.cos(2 * np.pi * np.outer(np.arange(L), k) / L + rng.uniform(0, 2 * np.pi,
                                                                                  k.size)),
                    axis=1)
    u = np.tile(period, P)
    b, a = [0.05, 0.02], [1.0, -1.6, 0.9025]
    y = scipy.signal.lfilter(b, a, u)
    frf = estimate_frf(u=u, y=y, sample_time=TS, periods=P, drop_periods=1, f_min=10.0,
                       f_max=1990.0)
    _, h = scipy.signal.freqz(b, a, worN=frf.frequency, fs=1 / TS)
    np.testing.assert_allclose(frf.response, h, rtol=1e-9)
    assert frf.method == "periodic" and np.all(frf.coherence > 1 - 1e-12)
    # keeping the transient biases the estimate at the resonance
    raw = estimate_frf(u=u, y=y, sample_time=TS, periods=P, f_min=10.0, f_max=1990.0)
    assert np.max(np.abs(raw.response / h - 1)) > 1e-3
    with pytest.raises(Exception, match="periods"):
        estimate_frf(u=u[:-1], y=y[:-1], sample_time=TS, periods=P)


def test_cli_frf_out_then_tf_frf_is_the_same_fit(tmp_path, capsys, stage):
    from piezostage import signals

    # a 5 s chirp is plenty for this round trip
    r = stage.simulate(signals.log_chirp(f0=1.0, f1=150.0, duration=5.0).values, seed=4)
    write_record(tmp_path / "c.csv", Record(t=r.t, u=r.u, y=r.y))
    assert main(["identify", "frf", "--data", str(tmp_path / "c.csv"), "--f-min-hz", "1",
                 "--f-max-hz", "150", "--out", str(tmp_path / "frf.csv"), "--json"]) == 0
    capsys.readouterr()
    assert read_frf(tmp_path / "frf.csv").sample_time == pytest.approx(TS, rel=1e-9)
    outs = []
    for src in (["--data", str(tmp_path / "c.csv")], ["--frf", str(tmp_path / "frf.csv")]):
        assert main(["identify", "tf", *src, "--orders", "3", "--f-min-hz", "1",
                     "--f-max-hz", "150", "--json"]) == 0
        outs.append(json.loads(capsys.readouterr().out)["models"][0])
    # the file holds the same FRF (17 digits) and the same sample time (so the same ZOH delay)
    np.testing.assert_allclose(outs[1]["den"], outs[0]["den"], rtol=1e-6)
    assert outs[1]["fit_percent"] == pytest.approx(outs[0]["fit_percent"], abs=1e-6)
    assert main(["identify", "tf", "--orders", "3", "--json"]) == 2
    assert "--data/--frf" in capsys.readouterr().err


def test_validation_simulates_the_delay(chirp_record):
    g = ct.tf(NUM, DEN)
    u = chirp_record.u[:5000]
    y0 = simulate_model(g, u, sample_time=TS)
    y3 = simulate_model(PlantModel(tf=g, delay=3 * TS), u, sample_time=TS)
    np.testing.assert_allclose(y3[3:], y0[:-3], rtol=1e-12, atol=1e-18)

"""Where a 150 um sine fits at 1 Hz (docs/control.md, "Where a 150 um sine fits"): the band a
full-range voltage sine reaches, measured with the sensor, against the true position and the
twin's quasi-static stroke; the sine's placement option."""

import dataclasses

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import sine_band, thesis_reference
from piezostage.stage import VirtualStage


@pytest.fixture(scope="module")
def band(stage):
    return sine_band(stage, periods=5, seed=0)


def test_band_against_the_true_position(stage, band):
    # second derivation: the true position's own minimum and maximum per period of the same
    # drive; the windowed sensor means (+-5 ms, 101 samples, 0.5 um noise: 0.05 um each) sit
    # within 0.2 um of them (the 5 ms window itself: 0.04 V of the voltage's extreme)
    p = stage.params
    n = int(round(1.0 / p.sample_time))
    t = np.arange(5 * n) * p.sample_time
    u = 75.0 * (1.0 - np.cos(2 * np.pi * t))
    y = stage.simulate(u, seed=0).y_true
    crests = [y[k * n:(k + 1) * n].max() for k in range(5)]
    troughs = [y[k * n - 50:k * n + 50].min() for k in range(1, 5)]
    np.testing.assert_allclose(band.crests, crests, rtol=0, atol=0.2e-6)
    np.testing.assert_allclose(band.troughs[:-1], troughs, rtol=0, atol=0.2e-6)


def test_creep_lifts_the_troughs(stage, band):
    # the troughs rise period after period (creep builds up), from above the rest position
    assert np.all(np.diff(band.troughs) > 0)
    assert band.troughs[0] > 0.3e-6  # measured 0.79 um after the first period
    # the crests stay near the quasi-static stroke at 150 V (153 um after 1 s of creep)
    assert np.all(np.abs(band.crests - stage.params.stroke_at_max_voltage) < 2e-6)
    # the band: measured 1.35 to 152.01 um over 5 s, 150.66 um wide; a 150 um p-p sine fits,
    # centred at 76.68 um, with 0.33 um to spare on each side
    assert band.width > 150e-6
    assert band.width < 151.5e-6  # hysteresis and creep take ~2 um of the 153 um stroke


def test_without_creep_the_troughs_return_to_rest(stage):
    # independent check of the cause: a stage without creep returns to its rest position at
    # 0 V (within the sensor windows' noise, 0.05 um RMS each)
    no_creep = VirtualStage(dataclasses.replace(stage.params, creep_per_decade=0.0))
    b = sine_band(no_creep, periods=3, seed=0)
    assert np.all(np.abs(b.troughs) < 0.2e-6)


def test_sine_placement_option(band):
    r = thesis_reference("sine", offset=band.centre)
    assert r.values[0] == pytest.approx(band.centre - 75e-6, abs=1e-15)
    assert r.values.max() - r.values.min() == pytest.approx(150e-6, rel=1e-9)
    assert r.values.min() >= band.low and r.values.max() <= band.high
    assert thesis_reference("sine").values.min() == 0.0  # the thesis's 0-150 um by default
    with pytest.raises(ParameterError, match="offset"):
        thesis_reference("sine", offset=70e-6)
    with pytest.raises(ParameterError, match="offset"):
        thesis_reference("staircase", offset=80e-6)
    with pytest.raises(ParameterError, match="window"):
        sine_band(periods=1, window=0.3)


def test_cli_sine_offset_and_ilc_options(capsys):
    import json

    from piezostage.cli._main import main

    assert main(["track", "--reference", "sine", "--duration-s", "1", "--sine-offset-um",
                 "76.68", "--controller", "pi", "--learning", "ilc", "--iterations", "2",
                 "--ilc-feedback", "integral", "--ilc-gain-schedule", "harmonic",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ilc_feedback"] == "integral" and out["ilc_gain_schedule"] == "harmonic"
    assert len(out["iterations"]) == 2  # the harmonic gain runs every trial
    for argv, needle in ((["--reference", "staircase", "--sine-offset-um", "80"],
                          "--sine-offset-um"),
                         (["--reference", "sine", "--sine-offset-um", "10"], "--sine-offset-um"),
                         (["--learning", "ilc", "--ilc-feedback", "p"], "--ilc-feedback")):
        assert main(["track", *argv]) == 2
        assert needle in capsys.readouterr().err

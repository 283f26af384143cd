"""A plant with a pure delay (an identified model file's ``delay``): the discrete plant, the
PI design, the closed loops and the ZPETC filters all use it (issue 12, point 5)."""

import json

import control as ct
import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.control import closed_loop, design_tracking, discrete_plant, discretize_pi
from piezostage.identification import PlantModel, save_model

TS = 1e-4


def test_whole_sample_delay_is_z_to_the_minus_d(stage):
    g = stage.nominal_model
    n0, d0 = discrete_plant(g, TS)
    n3, d3 = discrete_plant(g, TS, delay=3 * TS)
    # e^{-3 s Ts} is exactly z^-3 after a ZOH: three more leading zeros, same denominator.
    # rtol 1e-5: the two discretisations (c2d, the modified z-transform) cancel coefficients
    # of poles near z = 1 differently (1e-6 in the numerator, see discrete_plant)
    np.testing.assert_allclose(d3[:d0.size], d0, rtol=1e-5, atol=1e-15)
    np.testing.assert_allclose(np.trim_zeros(n3, "f"), np.trim_zeros(n0, "f"), rtol=1e-5)
    assert np.flatnonzero(n3)[0] == np.flatnonzero(n0)[0] + 3


def test_design_uses_the_delay_and_zpetc_previews_it(stage):
    g = stage.nominal_model
    base = design_tracking(stage, plant=g, hysteresis=stage.hysteresis, shaper="none")
    delayed = design_tracking(stage, plant=g, hysteresis=stage.hysteresis, shaper="none",
                              plant_delay=2 * TS)
    assert delayed.plant_delay == pytest.approx(2 * TS)
    # independent: python-control's loop with the delay as z^-2 (exact for a whole-sample delay
    # after a ZOH), point by point on the unit circle and simulated for a step
    f = np.geomspace(0.1, 0.45 / TS, 300)
    z = np.exp(2j * np.pi * f * TS)
    c_tf = ct.c2d(ct.tf([delayed.pi.kp, delayed.pi.ki], [1, 0]), TS, "tustin")
    c, p = c_tf(z), ct.c2d(g, TS, "zoh")(z) * z**-2
    k0 = float(np.real(ct.dcgain(g)))
    loops = (c * p / (1 + c * p), p * (c + 1 / k0) / (1 + c * p))
    # the spec PI is searched on the delayed loop: its reported overshoot is that loop's
    # (0.730 %); the same gains without the delay give 0.174 %. abs 0.01 %-pt: the two
    # simulations agree to 3e-5 %-pt (c2d's round-off)
    t = np.arange(20001) * TS
    step = ct.step_response(ct.feedback(c_tf * ct.c2d(g, TS, "zoh") * ct.tf([1], [1, 0, 0], TS)),
                            T=t).outputs
    info = ct.step_info(step, T=t, SettlingTimeThreshold=0.02)
    assert delayed.pi.step.overshoot_percent == pytest.approx(info["Overshoot"], abs=0.01)
    assert delayed.pi.step.rise_time == pytest.approx(info["RiseTime"], abs=1.5 * TS)
    # ZPETC cancels the delay with two more samples of preview: zero phase and unit gain
    # against the independent delayed loops (1e-4: c2d's round-off, see test_control_zpetc;
    # a filter without the two samples is off by up to 2 * 2 pi * 4.5 kHz * Ts = 5.7 rad)
    for z0, zf, loop in ((base.zpetc_pi, delayed.zpetc_pi, loops[0]),
                         (base.zpetc_ff, delayed.zpetc_ff, loops[1])):
        assert zf.preview_steps == z0.preview_steps + 2
        prod = zf.frequency_response(f) * loop
        assert np.max(np.abs(np.angle(prod))) < 1e-4
        assert np.max(np.abs(prod - 1)) < 1e-4
    num, den = closed_loop(g, discretize_pi(delayed.pi.kp, delayed.pi.ki, sample_time=TS),
                           delay=2 * TS)
    assert np.sum(num) / np.sum(den) == pytest.approx(1.0, rel=1e-9)  # integral action


def test_model_file_delay_reaches_the_design(capsys, tmp_path, stage):
    g = ct.tf(stage.nominal_model.num[0][0], stage.nominal_model.den[0][0])
    path = save_model(tmp_path / "tf.json", PlantModel(tf=g, delay=3 * TS), source="test")
    assert json.loads(path.read_text())["delay"] == pytest.approx(3 * TS)
    assert main(["track", "--controller", "pi+zpetc", "--reference", "sine", "--duration", "1",
                 "--model", str(path), "--design-from", "truth", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["plant_delay"] == pytest.approx(3 * TS)
    assert d["zpetc_preview_steps"]["pi+zpetc"] == 1 + 3
    assert main(["control", "pi", "--model", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plant_delay"] == pytest.approx(3 * TS)

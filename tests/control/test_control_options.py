"""TrackingOptions (one place for the design's options), the PI file of the own-stage chain
(control pi --out -> control zpetc --pi-file -> track --pi-file), track --json's coefficients,
and the closed loop on a user's model (VirtualStage.from_model, track --plant)."""

import json

import control as ct
import numpy as np
import pytest

from piezostage._errors import DataFileError, ParameterError
from piezostage.cli._main import main
from piezostage.control import (
    PIDesign,
    TrackingOptions,
    closed_loop,
    design_tracking,
    discretize_pi,
    read_pi,
    write_pi,
    zpetc,
)
from piezostage.data import read_reference
from piezostage.identification import PlantModel, save_model
from piezostage.stage import VirtualStage

TS = 1e-4


@pytest.fixture(scope="module")
def truth_stage():
    return VirtualStage()


def test_options_object_and_keywords_give_the_same_design(truth_stage):
    opts = TrackingOptions(design_from="truth", shaper="none", zero_radius=0.9,
                           notch_frequencies=(132.0,))
    a = design_tracking(truth_stage, opts)
    b = design_tracking(truth_stage, design_from="truth", shaper="none", zero_radius=0.9,
                        notch_frequencies=(132.0,))
    assert a.pi.kp == b.pi.kp and np.array_equal(a.zpetc_ff.num, b.zpetc_ff.num)
    assert [n.frequency for n in a.settings.notches] == [132.0]
    assert a.shaper is None
    # the old keyword for the discretisation still works
    c = design_tracking(truth_stage, design_from="truth", method="zoh", shaper="none")
    assert c.settings.pi.method == "zoh"
    with pytest.raises(TypeError, match="no_such_option"):
        design_tracking(truth_stage, no_such_option=1)


@pytest.mark.parametrize(("field", "value"), [("shaper", "zz"), ("anti_windup", "off"),
                                              ("pi_method", "pid"), ("design_from", "twin"),
                                              ("feedforward_structure", "both")])
def test_bad_option_names_its_field(field, value):
    with pytest.raises(ParameterError, match=field):
        TrackingOptions(**{field: value})


def test_pi_file_round_trip_and_bad_files(tmp_path):
    path = tmp_path / "pi.json"
    write_pi(path, PIDesign(kp=1.5e5, ki=2.5e7, method="spec"), sample_time=TS)
    back = read_pi(path)
    assert (back.kp, back.ki, back.method) == (1.5e5, 2.5e7, "spec")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"kind": "transfer_function", "kp": 1, "ki": 1}))
    with pytest.raises(DataFileError, match="kind"):
        read_pi(bad)
    bad.write_text(json.dumps({"kind": "pi", "kp": 1.0, "ki": -1.0}))
    with pytest.raises(DataFileError, match="'ki'"):
        read_pi(bad)


def test_chain_pi_file_to_zpetc_and_track(tmp_path, capsys):
    g = VirtualStage().nominal_model
    model = tmp_path / "tf.json"
    save_model(model, g, fit_percent=99.0, source="test")
    pi_file = tmp_path / "pi.json"
    assert main(["control", "pi", "--model", str(model), "--out", str(pi_file), "--json"]) == 0
    spec = json.loads(capsys.readouterr().out)
    assert (read_pi(pi_file).kp, read_pi(pi_file).ki) == (spec["kp"], spec["ki"])
    # the chain must use the file, not redesign from the model: a hand-edited file whose
    # gains the spec search would not give (70 % and 80 % of its gains)
    pi = PIDesign(kp=0.7 * spec["kp"], ki=0.8 * spec["ki"], method="manual")
    write_pi(pi_file, pi, sample_time=TS)
    assert main(["control", "zpetc", "--model", str(model), "--pi-file", str(pi_file),
                 "--json"]) == 0
    z = json.loads(capsys.readouterr().out)
    # independent: the printed filter times python-control's loop for the file's gains (c2d
    # point by point) is 1 up to Nyquist; 1e-4: c2d's round-off (see test_control_zpetc);
    # the filter for the spec gains is off by 0.53 here
    f = np.geomspace(0.1, 0.45 / TS, 200)
    zz = np.exp(2j * np.pi * f * TS)
    c = ct.c2d(ct.tf([pi.kp, pi.ki], [1, 0]), TS, "tustin")(zz)
    p = ct.c2d(g, TS, "zoh")(zz)
    filt = (np.polyval(z["num"][::-1], 1 / zz) / np.polyval(z["den"][::-1], 1 / zz)
            * zz ** z["preview_steps"])
    assert np.max(np.abs(filt * c * p / (1 + c * p) - 1)) < 1e-4
    # and it is the library's filter for that loop (the CLI adds nothing)
    b, a = closed_loop(g, discretize_pi(pi.kp, pi.ki, sample_time=TS))
    ref = zpetc(b, a, sample_time=TS)
    np.testing.assert_allclose(z["num"], ref.num, rtol=1e-12)
    assert z["preview_steps"] == ref.preview_steps
    assert main(["track", "--model", str(model), "--design-from", "truth", "--pi-file",
                 str(pi_file), "--reference", "sine", "--duration-s", "0.2", "--controller",
                 "pi+zpetc", "--shaper", "none", "--json"]) == 0
    t = json.loads(capsys.readouterr().out)
    assert (t["kp"], t["ki"]) == (pi.kp, pi.ki)
    c = t["coefficients"]
    np.testing.assert_allclose(c["zpetc_num"], ref.num, rtol=1e-12)
    np.testing.assert_allclose(c["zpetc_den"], ref.den, rtol=1e-12)
    assert c["kp"] == pi.kp and c["n_shaper_taps"] == 0


def test_model_stage_is_the_linear_model_with_the_daq(tmp_path):
    g = ct.tf([2e-6 * (2 * np.pi * 80) ** 2], [1, 2 * 0.2 * 2 * np.pi * 80, (2 * np.pi * 80) ** 2])
    stage = VirtualStage.from_model(g)
    r = stage.simulate(np.linspace(0.0, 100.0, 3000), seed=3)
    # independent: python-control's ZOH simulation of the model driven by the voltage the
    # stack received (after DAC and slew). Tolerance 1e-7 of the 2e-4 m stroke: the kernel
    # runs the model in modal form at unit DC gain times d (measured 6e-9 relative); a wrong
    # gain, pole or sample shift is >= 1e-3
    y = ct.forced_response(ct.c2d(g, TS), T=np.arange(3000) * TS, U=r.u).outputs
    assert np.max(np.abs(r.y_true - y)) < 1e-7 * 2e-4
    # a pure delay of 3 samples shifts the output by 3 samples
    d = VirtualStage.from_model(PlantModel(tf=g, delay=3 * TS)).simulate(
        np.linspace(0.0, 100.0, 3000), seed=3)
    np.testing.assert_allclose(d.y_true[3:], r.y_true[:-3], rtol=0, atol=1e-15)
    assert d.y_true[:3].tolist() == [0.0, 0.0, 0.0]


def test_track_on_user_plant(tmp_path, capsys):
    from piezostage.data import read_record

    g = VirtualStage().nominal_model
    model, plant, run = tmp_path / "tf.json", tmp_path / "plant.json", tmp_path / "run.csv"
    save_model(model, g, fit_percent=99.0, source="test")
    # the loop's plant has twice the design model's gain: its error is about half the twin's
    # (4.9 um), so a loop that ran on the twin instead fails the check below
    g = 2.0 * g
    save_model(plant, g, fit_percent=99.0, source="test")
    assert main(["track", "--model", str(model), "--design-from", "truth", "--plant",
                 str(plant), "--reference", "sine", "--duration-s", "2", "--controller", "pi",
                 "--out", str(run), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["loop_plant"].startswith("model file")
    # independent: on a linear plant the PI's steady error on the 1 Hz, 75 um sine is
    # |S(j 2 pi)| 75 um, S = 1 / (1 + C P) of the continuous loop. 5 %: the 0.5 um sensor
    # noise adds in quadrature (0.5 %), the discrete PI and ZOH differ at 1 Hz by < 1 %
    c = ct.tf([out["kp"], out["ki"]], [1, 0])
    s = 1.0 / abs(1.0 + complex(ct.evalfr(c * g, 2j * np.pi)))
    rec = read_record(run)
    last = rec.t >= 1.0  # one whole cycle, long after the start-up transient
    rms = float(np.sqrt(np.mean((rec.r[last] - rec.y[last]) ** 2)))
    assert rms == pytest.approx(s * 75e-6 / np.sqrt(2), rel=0.05)
    assert main(["track", "--plant-hysteresis", str(model)]) == 2


def test_reference_reader_takes_a_record(tmp_path):
    from piezostage.data import Record, write_record

    t = np.arange(5) * TS
    path = tmp_path / "rec.csv"
    write_record(path, Record(t=t, u=np.zeros(5), y=np.zeros(5), r=t * 1e-3))
    np.testing.assert_allclose(read_reference(path).values, t * 1e-3)
    bad = tmp_path / "nor.csv"
    write_record(bad, Record(t=t, u=np.zeros(5), y=np.zeros(5)))
    with pytest.raises(DataFileError, match="'r'"):
        read_reference(bad)


def test_model_stage_runs_the_models_play():
    # a user's Bouc-Wen model with a play: the stage built from it must run that play ahead of
    # the operator (VirtualStage.from_model passed bw_play = 0 before the play was fitted).
    # Independent: the operator's own response (bouc_wen_response, the same Heun integration
    # as the kernel) to the voltage the stack received, through python-control's ZOH
    # simulation of the unit-DC plant. Tolerance 1e-6 of the ~150 um stroke (the kernel runs
    # the model in modal form, measured ~1e-9); the play's own effect here is ~2 um (1e-2)
    from piezostage.hysteresis import bouc_wen_response
    from piezostage.identification import BoucWenModel

    g = ct.tf([(2 * np.pi * 300) ** 2], [1, 2 * 0.3 * 2 * np.pi * 300, (2 * np.pi * 300) ** 2])
    common = dict(mass=1.0, stiffness=1.0, damping=1.0, d=1.0e-6, alpha=0.2, beta=0.02,
                  gamma=0.005, rest_voltage=0.0)
    u_cmd = np.concatenate([np.linspace(0.0, 100.0, 4000), np.linspace(100.0, 40.0, 2000),
                            np.linspace(40.0, 80.0, 2000)])
    runs = {}
    for play in (0.0, 2.0):
        model = BoucWenModel(**common, play=play)
        stage = VirtualStage.from_model(g, hysteresis=model)
        assert stage.params.bw_play == play
        res = stage.simulate(u_cmd, seed=0)
        xh, _ = bouc_wen_response(res.u, model.hysteresis, h0=model.state_at(0.0), u0=0.0,
                                  play=play)
        x_rest = model.hysteresis.d * 0.0 - model.state_at(0.0)
        y = ct.forced_response(ct.c2d(g, TS), T=np.arange(u_cmd.size) * TS,
                               U=xh - x_rest).outputs
        np.testing.assert_allclose(res.y_true, y, rtol=0, atol=1e-6 * 150e-6)
        runs[play] = res.y_true
    # after the 100 -> 40 V reversal the play holds the state for 2 x 2 V: a visible effect
    assert np.max(np.abs(runs[2.0] - runs[0.0])) > 1e-7


def test_design_play_errors_name_the_option():
    from piezostage._errors import ParameterError
    from piezostage.control import TrackingOptions

    for bad in ("wide", 9.0, -1.0):
        with pytest.raises(ParameterError, match=r"^design_play = "):
            TrackingOptions(design_play=bad)
    assert TrackingOptions(design_play="fit").design_play == "fit"
    assert TrackingOptions(design_play=2).design_play == 2.0


@pytest.mark.parametrize("extra", [["--design-from", "truth"], ["--hysteresis-model", "H"]])
def test_design_play_without_an_identified_hysteresis_is_refused(tmp_path, capsys, extra):
    # the play is of the Bouc-Wen model the design identifies: with a model file or the twin's
    # own model it would be silently unused (review, session 6)
    from piezostage.hysteresis import BoucWenParameters
    from piezostage.identification import BoucWenModel, save_model

    if "H" in extra:
        h = tmp_path / "bw.json"
        bw = BoucWenParameters(d=1e-6, alpha=0.3, beta=0.01, gamma=0.005, n=1.0)
        save_model(h, BoucWenModel(mass=0.1, stiffness=76700.0, damping=470.0, d=bw.d,
                                   alpha=bw.alpha, beta=bw.beta, gamma=bw.gamma))
        extra = ["--hysteresis-model", str(h)]
    rc = main(["track", "--design-play-v", "fit", "--duration-s", "0.1", *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: --design-play-v = ")

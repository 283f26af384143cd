"""The control CLI: JSON outputs (SI) and one-line errors with exit status 2."""

import json

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.data import read_record

from .conftest import assert_rises_at, assert_settles_at


def _json(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1  # exactly one JSON object
    return json.loads(out[0])


def _error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    return err


def test_pi_ziegler_nichols_json(capsys):
    # 1/(s+1)^3: the tangent figures L = 0.8055 s, T = 3.6945 s (closed forms)
    d = _json(capsys, ["control", "pi", "--method", "ziegler-nichols", "--num", "1",
                       "--den", "1,3,3,1", "--ts", "0.01", "--json"])
    assert d["dead_time"] == pytest.approx(0.80547195, rel=1e-6)
    assert d["time_constant"] == pytest.approx(3.69452805, rel=1e-6)
    assert d["gain"] == pytest.approx(1.0)
    assert d["kp"] == pytest.approx(0.9 * d["time_constant"] / d["dead_time"], rel=1e-9)
    assert d["ki"] == pytest.approx(0.3 * d["kp"] / d["dead_time"], rel=1e-9)


def _identified_plant(stage):
    # the plant every default uses (the session's cache, seed 0)
    from piezostage.control import design_models

    return design_models(stage, seed=0).plant.tf


def test_pi_spec_json_for_the_stage(capsys, stage):
    import control as ct

    d = _json(capsys, ["control", "pi", "--method", "spec", "--json"])
    # independent: the printed gains on the identified plant, simulated by python-control
    # (ZOH plant, Tustin PI), give the printed figures (one sample of grid difference)
    g, ts = _identified_plant(stage), d["sample_time"]
    loop = ct.feedback(ct.c2d(ct.tf([d["kp"], d["ki"]], [1, 0]), ts, "tustin")
                       * ct.c2d(g, ts, "zoh"), 1)
    t = np.arange(20001) * ts
    y = ct.step_response(loop, T=t).outputs
    assert_rises_at(t, y, d["rise_time"])
    # the settling time by its definition, not as a number (a near-tie: see
    # conftest.assert_settles_at; python-control's step_info reads 0.0882 s here)
    assert_settles_at(t, y, d["settling_time"])
    # the thesis's target, within 5 %, on the printed figure (checked above by its definition)
    assert d["rise_time"] == pytest.approx(0.04, rel=0.05)
    # Eq. (3.7) as printed, 8721 V/mm, in SI
    assert d["thesis_kp"] == pytest.approx(8.721e6, rel=1e-12)


def test_zpetc_json_with_a_zero_outside(capsys):
    # G_cl = z^-1 (0.5 - 0.8 z^-1) / (1 - 0.5 z^-1): zero at z = 1.6
    d = _json(capsys, ["control", "zpetc", "--num", "0,0.5,-0.8", "--den", "1,-0.5",
                       "--ts", "1e-4", "--json"])
    assert d["preview_steps"] == 2
    assert d["unacceptable_zeros"] == [[pytest.approx(1.6), pytest.approx(0.0)]]
    # num = A(z^-1) B^u_rev(z^-1) / (b0 B^u(1)^2) = (1 - 0.5 z^-1)(-1.6 + z^-1) / (0.5 * 0.36)
    np.testing.assert_allclose(d["num"], np.array([-1.6, 1.8, -0.5]) / 0.18, rtol=1e-12)
    assert d["den"] == [1.0]
    assert d["max_phase_error"] < 1e-12
    assert d["dc_gain"] == pytest.approx(1.0, abs=1e-12)


def test_zpetc_default_loop_and_plot(capsys, tmp_path, stage):
    import control as ct

    from piezostage.control import spec_pi

    d = _json(capsys, ["control", "zpetc", "--plot", str(tmp_path / "bode.png"), "--json"])
    assert d["max_phase_error"] < 1e-8
    assert (tmp_path / "bode.png").stat().st_size > 1000
    # independent: the printed filter times the spec PI loop on the identified plant, built
    # point by point from python-control's c2d, is 1 (zero phase, unit gain) up to Nyquist.
    # 1e-4: c2d's round-off near z = 1 (see test_control_zpetc); a wrong loop is off by > 0.1
    g, ts = _identified_plant(stage), d["sample_time"]
    pi = spec_pi(g, sample_time=ts)
    f = np.geomspace(0.1, 0.45 / ts, 200)
    z = np.exp(2j * np.pi * f * ts)
    c = ct.c2d(ct.tf([pi.kp, pi.ki], [1, 0]), ts, "tustin")(z)
    p = ct.c2d(g, ts, "zoh")(z)
    filt = (np.polyval(d["num"][::-1], 1 / z) / np.polyval(d["den"][::-1], 1 / z)
            * z ** d["preview_steps"])
    prod = filt * c * p / (1 + c * p)
    assert np.max(np.abs(prod - 1)) < 1e-4


def test_track_json_and_record(capsys, tmp_path):
    out = tmp_path / "run.csv"
    d = _json(capsys, ["track", "--controller", "pi+ff+zpetc", "--reference", "sine",
                       "--duration", "2", "--seed", "3", "--out", str(out), "--json"])
    for key in ("vaf_percent", "rms_error", "max_error", "steady_state_error", "settling_time"):
        assert key in d
    assert d["vaf_percent"] > 99.5
    assert d["rms_error"] < 5e-6  # SI: m
    # no oracle by default: both models identified on the stage, and the output says so
    assert d["design_from"] == "identified"
    assert d["plant_source"].startswith("identified on the virtual stage: log chirp")
    assert d["hysteresis_source"].startswith("identified on the virtual stage: triangle")
    rec = read_record(out)
    assert len(rec) == 20000 and rec.r is not None
    assert rec.r.max() == pytest.approx(150e-6, rel=1e-6)


def test_track_reference_file(capsys, tmp_path):
    t = np.arange(5000) * 1e-4
    f = tmp_path / "ref.csv"
    np.savetxt(f, np.column_stack([t, 40e-6 + 20e-6 * np.sin(2 * np.pi * 2 * t)]),
               delimiter=",", header="t,r", comments="")
    d = _json(capsys, ["track", "--controller", "pi", "--reference", str(f), "--json"])
    assert d["reference"] == "ref"
    assert d["duration"] == pytest.approx(0.5)


def test_compare_rows(capsys):
    d = _json(capsys, ["compare", "--reference", "sine", "--duration", "2", "--json"])
    assert [r["controller"] for r in d["rows"]] == ["pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"]
    assert all(r["vaf_percent"] > 98 for r in d["rows"])


def test_compare_prints_a_table(capsys):
    assert main(["compare", "--reference", "staircase", "--duration", "4.5"]) == 0
    out = capsys.readouterr().out
    assert "pi+ff+zpetc" in out and "VAF %" in out


@pytest.mark.parametrize("argv, needle", [
    (["track", "--controller", "pid"], "--controller"),
    (["track", "--reference", "ramp"], "--reference"),
    (["control", "pi", "--num", "1,2,3", "--den", "1,1"], "proper"),
    (["control", "pi", "--num", "1", "--den", "1,-1,1"], "stable plant"),
    (["control", "pi", "--method", "magic"], "--method"),
    (["control", "zpetc", "--num", "0,0.1", "--den", "1,-1.1"], "stable closed loop"),
    (["control", "zpetc", "--num", "0,1", "--den", "0,1,-0.5"], "causal"),
    (["track", "--kp", "1e9", "--ki", "1e12"], "stable closed loop"),
    (["track", "--anti-windup", "maybe"], "--anti-windup"),
    (["track", "--plot", "x.png", "--zoom-s", "4,3"], "--zoom-s"),
])
def test_bad_input_one_line_errors(capsys, argv, needle):
    assert needle in _error(capsys, argv)


def test_reference_outside_the_stroke(capsys, tmp_path):
    f = tmp_path / "far.csv"
    t = np.arange(100) * 1e-4
    np.savetxt(f, np.column_stack([t, np.full(100, 200e-6)]), delimiter=",", header="t,r",
               comments="")
    err = _error(capsys, ["track", "--reference", str(f)])
    assert "--reference" in err and "stroke" in err


def test_limit_cycle_is_warned_about(capsys):
    # Eq. (3.7)'s gains in SI: the linear loop is stable, but on the staircase the amplifier's
    # 150 V range and 1e5 V/s slew rate turn it into a limit cycle
    assert main(["track", "--pi", "thesis", "--controller", "pi", "--reference", "staircase",
                 "--duration", "2", "--json"]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert any("limit cycle" in w for w in d["warnings"]) and "warning:" in cap.err
    assert d["vaf_percent"] < 0


def test_model_files(capsys, tmp_path, stage):
    from piezostage.identification import BoucWenModel, save_model

    tf_path = save_model(tmp_path / "tf.json", stage.nominal_model, source="test")
    d = _json(capsys, ["control", "pi", "--method", "ziegler-nichols", "--model", str(tf_path),
                       "--json"])
    # the tangent's gain is the file's model's static gain (python-control's dcgain)
    import control as ct

    assert d["gain"] == pytest.approx(float(np.real(ct.dcgain(stage.nominal_model))), rel=1e-9)
    assert d["plant_source"].startswith("model file")
    bw = BoucWenModel(mass=0.1, stiffness=7.67e4, damping=470.0, d=1.06e-6, alpha=0.6,
                      beta=0.02, gamma=0.05)
    bw_path = save_model(tmp_path / "bw.json", bw)
    d = _json(capsys, ["track", "--controller", "pi+ff", "--reference", "sine", "--duration",
                       "1", "--model", str(tf_path), "--hysteresis-model", str(bw_path), "--json"])
    assert d["hysteresis_source"] == f"model file {bw_path}"
    assert d["design_from"] == "user model"
    assert d["plant_source"] == f"model file {tf_path}"
    assert d["vaf_percent"] > 99
    # a Bouc-Wen file where a transfer function is expected, and the reverse
    assert "transfer_function" in _error(capsys, ["control", "pi", "--model", str(bw_path)])
    assert "bouc_wen" in _error(capsys, ["track", "--hysteresis-model", str(tf_path)])


def test_truth_design_only_when_asked_and_stated(capsys):
    d = _json(capsys, ["track", "--controller", "pi+ff", "--reference", "sine", "--duration",
                       "1", "--design-from", "truth", "--json"])
    assert d["design_from"] == "truth"
    assert "true parameters" in d["plant_source"] and "true parameters" in d["hysteresis_source"]
    assert "--design-from" in _error(capsys, ["track", "--design-from", "oracle"])
    text = main(["compare", "--reference", "sine", "--duration", "0.5", "--design-from",
                 "truth"])
    assert text == 0
    out = capsys.readouterr().out
    assert "design from truth" in out and "true parameters" in out


def test_pi_and_zpetc_default_plant_is_identified(capsys):
    d = _json(capsys, ["control", "pi", "--json"])
    assert d["design_from"] == "identified"
    assert d["plant_source"].startswith("identified on the virtual stage")
    z = _json(capsys, ["control", "zpetc", "--json"])
    assert z["design_from"] == "identified" and "identified on the virtual stage" in z[
        "loop_source"]

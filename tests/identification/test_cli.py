"""``piezostage identify ...`` end to end on records of the virtual stage."""

import json

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.data import Record, write_record
from piezostage.identification import BoucWenModel, load_model


@pytest.fixture(scope="module")
def files(tmp_path_factory, chirp_record, triangle_record):
    d = tmp_path_factory.mktemp("identify")
    for name, r in (("chirp", chirp_record), ("tri", triangle_record)):
        write_record(d / f"{name}.csv", Record(t=r.t, u=r.u, y=r.y))
    return d


def _json(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_frf_and_tf(files, capsys):
    d = files
    res = _json(capsys, ["identify", "frf", "--data", str(d / "chirp.csv"), "--f-min-hz", "1",
                         "--f-max-hz", "150", "--out", str(d / "frf.csv"), "--json"])
    assert res["method"] == "fft" and res["points"] > 1000
    table = np.genfromtxt(d / "frf.csv", delimiter=",", comments="#", skip_header=3, names=True)
    assert len(table) == res["points"] and set(table.dtype.names) == {
        "frequency_hz", "re", "im", "magnitude", "phase_rad", "coherence"}
    res = _json(capsys, ["identify", "tf", "--data", str(d / "chirp.csv"), "--orders", "2,3",
                         "--out", str(d / "tf.json"), "--json"])
    assert res["selected_order"] == 3
    third = res["models"][1]
    assert third["order"] == 3 and len(third["den"]) == 4 and len(third["num"]) == 3
    assert res["models"][0]["fit_percent"] < third["fit_percent"]
    assert all(len(p) == 2 for p in third["poles"])
    model = load_model(d / "tf.json")
    np.testing.assert_allclose(model.den, third["den"], rtol=1e-12)


def test_mat_file(files, capsys, chirp_record):
    r = chirp_record
    write_record(files / "chirp.mat", Record(t=r.t, u=r.u, y=r.y))
    csv = _json(capsys, ["identify", "frf", "--data", str(files / "chirp.csv"), "--json"])
    mat = _json(capsys, ["identify", "frf", "--data", str(files / "chirp.mat"), "--json"])
    # CSV keeps 10 significant digits of u and y, MAT all 17: same FRF to 1e-6
    assert mat["points"] == csv["points"]
    assert mat["peak_gain"] == pytest.approx(csv["peak_gain"], rel=1e-6)


def test_hysteresis_validate_feedforward(files, capsys):
    d = files
    # a smaller GA than the thesis's (the full one is tested in test_bouc_wen.py)
    res = _json(capsys, ["identify", "hysteresis", "--data", str(d / "tri.csv"), "--seed", "0",
                         "--population", "60", "--generations", "8", "--out", str(d / "bw.json"),
                         "--json"])
    for key in ("mass", "stiffness", "damping", "d", "alpha", "beta", "gamma", "n", "offset",
                "vaf_percent", "history"):
        assert key in res
    assert res["vaf_percent"] >= 99.7
    assert len(res["history"]) == 8
    model = load_model(d / "bw.json")
    assert isinstance(model, BoucWenModel) and model.alpha == res["alpha"]
    val = _json(capsys, ["identify", "validate", "--model", str(d / "bw.json"), "--data",
                         str(d / "tri.csv"), "--json"])
    assert val["vaf_percent"] == pytest.approx(res["vaf_percent"], abs=1e-9)
    assert set(val) >= {"vaf_percent", "rms_error", "max_error"}
    ff = _json(capsys, ["identify", "feedforward", "--model", str(d / "bw.json"), "--json"])
    assert ff["reduction"] >= 5


@pytest.mark.parametrize("argv, word", [
    (["identify", "tf", "--orders", "0,3"], "--orders"),
    (["identify", "tf", "--orders", "9"], "--orders"),
    (["identify", "frf", "--f-max-hz", "6000"], "f-max-hz"),
    (["identify", "tf", "--f-max-hz", "5000"], "f-max-hz"),
    (["identify", "frf", "--method", "welch"], "--method"),
    (["identify", "tf", "--weighting", "pem"], "--weighting"),
])
def test_bad_options(files, capsys, argv, word):
    rc = main([*argv, "--data", str(files / "chirp.csv")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("error:") and word in err and len(err.strip().splitlines()) == 1


def test_bad_files(tmp_path, capsys):
    t = np.arange(200) * 1e-4
    t[100:] += 0.5e-4  # one step of 1.5 Ts
    p = tmp_path / "bad.csv"
    p.write_text("t,u,y\n" + "\n".join(f"{a:.17g},{np.sin(a * 900):.6g},0" for a in t))
    assert main(["identify", "frf", "--data", str(p)]) == 2
    assert "uniform" in capsys.readouterr().err
    short = tmp_path / "short.csv"
    write_record(short, Record(t=np.arange(20) * 1e-4, u=np.arange(20.0), y=np.zeros(20)))
    assert main(["identify", "frf", "--data", str(short)]) == 2
    assert "samples" in capsys.readouterr().err
    assert main(["identify", "hysteresis", "--data", str(short)]) == 2
    assert "samples" in capsys.readouterr().err


def test_bad_ga_options(files, capsys):
    for flag, value in (("--generations", "0"), ("--population", "2"), ("--crossover", "1.5")):
        rc = main(["identify", "hysteresis", "--data", str(files / "tri.csv"), flag, value])
        err = capsys.readouterr().err
        assert rc == 2 and f"error: {flag} = " in err, err


def test_hysteresis_from_linear_model(files, capsys):
    d = files
    # --phase-offset: the hysteresis's constant phase lag is fitted beside the linear model
    # (off by default); without it the linear model absorbs the lag (b/k 2.6 ms, not 2.0)
    _json(capsys, ["identify", "tf", "--data", str(d / "chirp.csv"), "--orders", "3", "--out",
                   str(d / "lin.json"), "--phase-offset", "--json"])
    res = _json(capsys, ["identify", "hysteresis", "--data", str(d / "tri.csv"), "--population",
                         "40", "--generations", "4", "--linear-model", str(d / "lin.json"),
                         "--mass-kg", "0.2", "--json"])
    assert res["mass"] == 0.2
    # the stage's low-frequency lag is ~2 ms: b/k from the fitted Eq. 3.1 shape within 10 %
    assert res["damping"] / res["stiffness"] == pytest.approx(2.0e-3, rel=0.1)


def test_prandtl_ishlinskii_cli(files, capsys):
    d = files
    res = _json(capsys, ["identify", "hysteresis", "--model", "prandtl-ishlinskii", "--data",
                         str(d / "tri.csv"), "--dead-zones", "4", "--initial-state", "fit",
                         "--out", str(d / "pi.json"), "--json"])
    assert res["model"] == "prandtl-ishlinskii" and res["modified"]
    assert res["vaf_percent"] > 99.8 and res["initial_state"] == "fit"
    assert all(w >= 0 for w in res["weights"])
    val = _json(capsys, ["identify", "validate", "--model", str(d / "pi.json"), "--data",
                         str(d / "tri.csv"), "--initial-state", "stored", "--json"])
    # the stored state is the identification record's own: the same VAF
    assert val["vaf_percent"] == pytest.approx(res["vaf_percent"], abs=1e-9)
    ff = _json(capsys, ["identify", "feedforward", "--model", str(d / "pi.json"), "--json"])
    # the exact PI inverse, quasi-static, on the twin (Bouc-Wen with play): the loop narrows
    assert ff["kind"] == "Prandtl-Ishlinskii" and not ff["dynamics_inverted"]
    assert ff["reduction"] >= 3


def test_initial_state_option(files, capsys):
    d = files
    for state in ("virgin",):
        res = _json(capsys, ["identify", "hysteresis", "--data", str(d / "tri.csv"),
                             "--population", "30", "--generations", "4", "--initial-state",
                             state, "--out", str(d / f"bw_{state}.json"), "--json"])
        assert res["initial_state"] == state
        assert load_model(d / f"bw_{state}.json").initial_state == state
    rc = main(["identify", "hysteresis", "--data", str(d / "tri.csv"), "--initial-state", "rest"])
    err = capsys.readouterr().err
    assert rc == 2 and "--initial-state" in err
    rc = main(["identify", "hysteresis", "--data", str(d / "tri.csv"), "--model", "preisach"])
    assert rc == 2 and "--model" in capsys.readouterr().err


@pytest.mark.slow
def test_tf_delay_auto_cli(files, capsys):
    d = files
    res = _json(capsys, ["identify", "tf", "--data", str(d / "chirp.csv"), "--orders", "3",
                         "--delay-s", "auto", "--max-delay-s", "3e-4", "--phase-offset", "--out",
                         str(d / "tfd.json"), "--json"])
    m = res["models"][0]
    assert m["delay_estimated"] and 0 <= m["plant_delay"] <= 3e-4
    model = load_model(d / "tfd.json")
    assert model.delay == pytest.approx(m["plant_delay"]) and model.phase_lag == m["phase_lag"]
    assert main(["identify", "tf", "--data", str(d / "chirp.csv"), "--delay-s", "soon"]) == 2
    assert "--delay-s" in capsys.readouterr().err


@pytest.mark.parametrize("argv, flag", [
    (["--model", "prandtl-ishlinskii", "--population", "10"], "--population"),
    (["--model", "prandtl-ishlinskii", "--play-v", "fit"], "--play-v"),
    (["--model", "prandtl-ishlinskii", "--no-refine"], "--no-refine"),
    (["--model", "prandtl-ishlinskii", "--mass-kg", "0.2"], "--mass-kg"),
    (["--operators", "8"], "--operators"),
    (["--dead-zones", "4"], "--dead-zones"),
])
def test_the_other_models_options_are_refused(files, capsys, argv, flag):
    # an option of the other model was silently unused (review, session 6): now one line
    # naming it, exit 2, before any identification
    rc = main(["identify", "hysteresis", "--data", str(files / "tri.csv"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert err[0].startswith(f"error: {flag} = ") and "the other model" in err[0]

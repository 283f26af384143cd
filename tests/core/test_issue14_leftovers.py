"""Leftovers of issue 14: ``track --out`` carries the feedforward voltage and the loop reference,
``identify validate`` refuses a record too short to judge a model, and the tracking commands
check their model and PI files before any design work."""

import json

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.data import Record, read_record, write_record

_TF = {"kind": "transfer_function", "num": [1.2e-6 * (2 * np.pi * 700) ** 2],
       "den": [1.0, 2 * 0.05 * 2 * np.pi * 700, (2 * np.pi * 700) ** 2], "order": 2,
       "fit_percent": 95.0, "source": "by hand"}
# alpha = 1.5 with beta <= gamma: dh/du = alpha d >= d, the displacement would fall while the
# voltage rises (BoucWenParameters.physical_problems): valid to simulate, not to invert
_BW_UNINVERTIBLE = {"kind": "bouc_wen", "mass": 0.1, "stiffness": 76.7e3, "damping": 470.0,
                    "d": 1.1e-6, "alpha": 1.5, "beta": 0.004, "gamma": 0.012, "n": 1.0,
                    "offset": 0.0, "vaf_percent": 99.0, "source": "by hand"}


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


# ---------------------------------------------------------------------------------------------
# 1. track --out: u_ff and r_loop

@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_record_extra_columns_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(3)
    n = 50
    rec = Record(t=np.arange(n) * 1e-4, u=rng.normal(size=n), y=rng.normal(size=n) * 1e-6,
                 r=rng.normal(size=n) * 1e-6, u_ff=rng.normal(size=n),
                 r_loop=rng.normal(size=n) * 1e-6)
    back = read_record(write_record(tmp_path / f"x{suffix}", rec))
    for name in ("u", "y", "r", "u_ff", "r_loop"):
        # CSV keeps 10 significant digits (write_record); MAT is exact
        np.testing.assert_allclose(getattr(back, name), getattr(rec, name), rtol=1e-9, atol=0)


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_record_without_extra_columns_still_reads(tmp_path, suffix):
    rec = Record(t=np.arange(4) * 1e-4, u=np.arange(4.0), y=np.zeros(4))
    p = write_record(tmp_path / f"x{suffix}", rec)
    if suffix == ".csv":
        assert "u_ff" not in p.read_text() and "r_loop" not in p.read_text()
    back = read_record(p)
    assert back.u_ff is None and back.r_loop is None and back.r is None


def test_record_extra_column_of_other_length_is_refused():
    from piezostage._errors import DataFileError

    with pytest.raises(DataFileError, match="u_ff has 3 samples"):
        Record(t=np.arange(4) * 1e-4, u=np.zeros(4), y=np.zeros(4), u_ff=np.zeros(3))


def test_track_out_has_feedforward_and_loop_reference(capsys, tmp_path):
    from piezostage.control import TrackingOptions, design_tracking, thesis_reference, track
    from piezostage.stage import VirtualStage

    assert main(["track", "--design-from", "truth", "--duration-s", "0.3", "--seed", "4",
                 "--out", str(tmp_path / "run.csv"), "--json"]) == 0
    capsys.readouterr()
    rec = read_record(tmp_path / "run.csv")
    # the same run through the library (second derivation of the columns)
    stage = VirtualStage()
    design = design_tracking(stage, TrackingOptions(design_from="truth"))
    sig = thesis_reference("staircase", duration=0.3, sample_time=stage.params.sample_time)
    res = track(sig, "pi+ff+zpetc", design=design, stage=stage, seed=4)
    # 10 significant digits in the CSV; atol 1e-15 m / 1e-8 V for the exact zeros at rest
    np.testing.assert_allclose(rec.u_ff, res.u_ff, rtol=1e-9, atol=1e-8)
    np.testing.assert_allclose(rec.r_loop, res.r_loop, rtol=1e-9, atol=1e-15)
    # not copies of u and r: the ZPETC and shaper reshape the reference, the PI adds to u_ff
    assert np.max(np.abs(rec.r_loop - rec.r)) > 1e-7  # m, against steps of 30 um
    assert np.max(np.abs(rec.u_ff)) > 1.0 and np.max(np.abs(rec.u - rec.u_ff)) > 0.1  # V


# ---------------------------------------------------------------------------------------------
# 2. identify validate: too short a record

def _step_record(path, n):
    u = np.r_[0.0, np.full(n - 1, 10.0)]
    y = np.r_[0.0, np.linspace(1e-6, 2e-6, n - 1)]
    write_record(path, Record(t=np.arange(n) * 1e-4, u=u, y=y))
    return path


def test_min_validation_samples_is_where_the_model_first_predicts_twice():
    import control as ct

    from piezostage.identification import PlantModel, min_validation_samples, simulate_model

    for delay in (0.0, 2e-4, 2.5e-4):
        tf = PlantModel(tf=ct.tf(_TF["num"], _TF["den"]), delay=delay)
        n_min = min_validation_samples(tf, sample_time=1e-4)
        # the input steps at sample 1 (the earliest): count the samples off the rest state
        ym = simulate_model(tf, np.r_[0.0, np.full(n_min - 1, 10.0)], sample_time=1e-4)
        assert np.count_nonzero(ym != ym[0]) == 2, (delay, ym)
        assert np.count_nonzero(ym[:-1] != ym[0]) == 1
    assert min_validation_samples(tf, sample_time=1e-4) == 4 + 2  # 1 + (1 + 2) + 2


@pytest.mark.parametrize("n", [2, 3])
def test_validate_refuses_too_short_a_record(capsys, tmp_path, n):
    (tmp_path / "tf.json").write_text(json.dumps(_TF))
    data = _step_record(tmp_path / "short.csv", n)
    rc = main(["identify", "validate", "--model", str(tmp_path / "tf.json"),
               "--data", str(data)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert str(data) in err[0] and f"{n} samples" in err[0] and ">= 4 samples" in err[0]


def test_validate_accepts_the_minimum(capsys, tmp_path):
    (tmp_path / "tf.json").write_text(json.dumps(_TF))
    data = _step_record(tmp_path / "four.csv", 4)
    assert main(["identify", "validate", "--model", str(tmp_path / "tf.json"),
                 "--data", str(data), "--json"]) == 0
    assert np.isfinite(json.loads(capsys.readouterr().out)["vaf_percent"])


# ---------------------------------------------------------------------------------------------
# 3. files checked before the design

@pytest.fixture
def no_design(monkeypatch):
    """Identifying the twin (seconds) fails the test: the files must be refused before it."""
    import piezostage.control as control

    def refuse(*args, **kwargs):
        raise AssertionError("design work started before the input files were checked")

    monkeypatch.setattr(control, "design_models", refuse)
    monkeypatch.setattr(control, "design_tracking", refuse)


@pytest.mark.parametrize("command", [["track"], ["compare"], ["export", "--out", "ctl"]])
def test_uninvertible_bouc_wen_is_refused_first(capsys, tmp_path, no_design, command):
    bw = tmp_path / "bw.json"
    bw.write_text(json.dumps(_BW_UNINVERTIBLE))
    rc = main([*command, "--hysteresis-model", str(bw), "--duration-s", "0.1"]
              if command[0] != "export" else [*command, "--hysteresis-model", str(bw)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert str(bw) in err[0] and "'alpha'" in err[0]


@pytest.mark.parametrize("flag", ["--hysteresis-model", "--model", "--pi-file"])
def test_folder_as_file_is_refused_first(capsys, tmp_path, no_design, flag):
    folder = tmp_path / "folder.json"
    folder.mkdir()
    rc = main(["track", flag, str(folder), "--duration-s", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and str(folder) in err[0] and "is a folder" in err[0], err


def test_limit_cycle_warning_in_json(capsys):
    # Eq. (3.7)'s gains in SI on the linear twin: a limit cycle (tests/control/test_control_cli)
    assert main(["track", "--pi", "thesis", "--controller", "pi", "--design-from", "truth",
                 "--duration-s", "1", "--json"]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert "warning" not in d and any("limit cycle" in w for w in d["warnings"])
    assert cap.err.count("warning: ") == 1

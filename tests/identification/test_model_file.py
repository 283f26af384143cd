"""Model file round trips and refusals (format shared with the control helper)."""

import json
import math

import control as ct
import numpy as np
import pytest

from piezostage._errors import DataFileError, ParameterError
from piezostage.hysteresis import BoucWenParameters
from piezostage.identification import BoucWenModel, PlantModel, load_model, save_model


def test_transfer_function_round_trip(tmp_path):
    g = ct.tf([0.39, 108.6, 4.9e5], [1.0, 635.8, 7.6e5, 3.4e8]) * 1e-6
    path = save_model(tmp_path / "m.json", g, fit_percent=91.5, source="unit test")
    doc = json.loads(path.read_text())
    assert doc["kind"] == "transfer_function"
    assert doc["order"] == 3
    assert doc["fit_percent"] == 91.5
    assert set(doc) == {"kind", "num", "den", "order", "fit_percent", "delay", "phase_lag",
                        "source"}
    assert doc["delay"] == 0.0 and doc["phase_lag"] == 0.0
    back = load_model(path)
    assert isinstance(back, PlantModel) and back.delay == 0.0
    w = np.logspace(0, 4, 50)
    # JSON floats are written with repr precision: the response must be identical to 1e-12
    np.testing.assert_allclose(back.tf(1j * w), g(1j * w), rtol=1e-12)
    assert back.fit_percent == 91.5
    assert back.source == "unit test"


def test_bouc_wen_round_trip(tmp_path):
    m = BoucWenModel(mass=0.1, stiffness=7.67e4, damping=470.0, d=1.1e-6, alpha=0.6,
                     beta=0.02, gamma=0.05, n=1.0, offset=2e-7, vaf_percent=99.8, source="x")
    path = save_model(tmp_path / "bw.json", m)
    doc = json.loads(path.read_text())
    assert list(doc) == ["kind", "mass", "stiffness", "damping", "d", "alpha", "beta", "gamma",
                         "n", "offset", "vaf_percent", "source", "rest_state", "initial_state",
                         "rest_voltage", "play"]
    back = load_model(path)
    assert back == m
    # the play: stored, read back, optional (an older file without it reads as 0), >= 0
    with_play = m.replace(play=1.25)
    assert load_model(save_model(tmp_path / "p.json", with_play)).play == 1.25
    del doc["play"]
    path.write_text(json.dumps(doc))
    assert load_model(path).play == 0.0
    doc["play"] = -0.5
    path.write_text(json.dumps(doc))
    with pytest.raises(DataFileError, match="play"):
        load_model(path)
    assert back.hysteresis == BoucWenParameters(d=1.1e-6, alpha=0.6, beta=0.02, gamma=0.05)
    # second derivation of the structure's figures (not their own formulas): the poles p1, p2
    # of k / (m s^2 + b s + k) (python-control's) have p1 p2 = omega_n^2 and p1 + p2 =
    # -2 zeta omega_n (this structure is overdamped, zeta = 2.7: two real poles)
    p1, p2 = back.linear_model.poles()
    wn = np.sqrt(np.real(p1 * p2))
    assert back.natural_frequency == pytest.approx(wn, rel=1e-9)
    assert back.damping_ratio == pytest.approx(-np.real(p1 + p2) / (2 * wn), rel=1e-9)


def test_nan_fit_written_as_null(tmp_path):
    path = save_model(tmp_path / "m.json", ct.tf([1.0], [1.0, 1.0]))
    assert json.loads(path.read_text())["fit_percent"] is None
    assert math.isnan(load_model(path).fit_percent)


@pytest.mark.parametrize("doc, word", [
    ({"kind": "nope"}, "kind"),
    ({"kind": "transfer_function", "num": [1], "order": 1, "fit_percent": 1}, "den"),
    ({"kind": "transfer_function", "num": [1, 2, 3], "den": [1, 1], "order": 1,
      "fit_percent": 1}, "proper"),
    ({"kind": "transfer_function", "num": ["a"], "den": [1, 1], "order": 1,
      "fit_percent": 1}, "num"),
    ({"kind": "bouc_wen", "mass": -1, "stiffness": 1, "damping": 1, "d": 1e-6, "alpha": 0.5,
      "beta": 0.01, "gamma": 0.01, "n": 1, "offset": 0, "vaf_percent": 99}, "mass"),
])
def test_bad_files_refused(tmp_path, doc, word):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(DataFileError, match=word):
        load_model(p)


def test_missing_and_invalid_json(tmp_path):
    with pytest.raises(DataFileError, match="does not exist"):
        load_model(tmp_path / "none.json")
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(DataFileError, match="JSON"):
        load_model(p)


def test_discrete_model_refused(tmp_path):
    with pytest.raises(ParameterError, match="continuous"):
        save_model(tmp_path / "d.json", ct.tf([1.0], [1.0, -0.5], 1e-4))

"""Strict model files (issue 14 point 4) and plausibility warnings (point 5): a file that is
valid but likely wrong (units, a fit with nothing to fit) is used, with one warning line on
stderr saying what was seen and what to check, also under "warnings" in --json."""

import json
import types

import numpy as np
import pytest

from piezostage._errors import DataFileError
from piezostage.cli._control import _divergence_warning
from piezostage.cli._main import main
from piezostage.identification import BoucWenModel, load_model

_BW = {"kind": "bouc_wen", "mass": 0.1, "stiffness": 76.7e3, "damping": 470.0, "d": 1.1e-6,
       "alpha": 0.3, "beta": 0.012, "gamma": 0.004, "n": 1.0, "offset": 0.0,
       "vaf_percent": 99.0, "source": "by hand"}
_TF = {"kind": "transfer_function", "num": [2.3e-2], "den": [1.0, 440.0, 1.93e7], "order": 2,
       "fit_percent": 95.0}


def _write(tmp_path, doc, name="m.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_valid_files_load(tmp_path):
    assert isinstance(load_model(_write(tmp_path, _BW)), BoucWenModel)
    assert load_model(_write(tmp_path, _TF)).den[2] == pytest.approx(1.93e7)


@pytest.mark.parametrize(("doc", "field", "valid"), [
    ({**_BW, "alhpa": 0.3}, "'alhpa'", "did you mean 'alpha'"),           # unknown key
    ({**_TF, "fit_precent": 90.0}, "'fit_precent'", "did you mean 'fit_percent'"),
    ({**_BW, "mass": "0.1"}, "'mass'", "a finite number"),                # wrong type
    ({**_BW, "stiffness": -5.0}, "'stiffness'", "> 0 N/m"),               # unphysical
    ({**_BW, "d": 0.0}, "'d'", "> 0 m/V"),
    ({**_BW, "n": 0.5}, "'n'", ">= 1"),
    ({**_BW, "vaf_percent": 150.0}, "'vaf_percent'", "<= 100"),
    ({**_TF, "order": 3}, "'order'", "2 (len(den) - 1)"),
    ({**_TF, "order": 2.0}, "'order'", "an integer"),
    ({**_TF, "delay": -1e-3}, "'delay'", ">= 0 s"),
    ({**_TF, "source": 5}, "'source'", "a text"),
])
def test_bad_model_file_names_file_and_field(tmp_path, doc, field, valid):
    p = _write(tmp_path, doc)
    with pytest.raises(DataFileError) as err:
        load_model(p)
    msg = str(err.value)
    assert str(p) in msg and field in msg and valid in msg, msg


def test_unphysical_bouc_wen_loop_refused_where_it_is_inverted(tmp_path, capsys):
    # alpha = -1.2 is a loop no feedforward can invert: identify feedforward names the file
    # and the field, without a BoucWenParameters(...) repr; validating the model still works
    p = _write(tmp_path, {**_BW, "alpha": -1.2})
    assert isinstance(load_model(p), BoucWenModel)
    with pytest.raises(DataFileError, match=r"field 'alpha' = -1\.2; valid range is > 0"):
        load_model(p, invertible=True)
    assert main(["identify", "feedforward", "--model", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(p) in err and "'alpha' = -1.2" in err
    assert "BoucWenParameters(" not in err


def _record(tmp_path, *, t_scale=1.0, y_scale=1.0, u_scale=1.0, n=2000):
    t = np.arange(n) * 1e-4
    u = 75.0 + 50.0 * np.sin(2 * np.pi * 20.0 * t)
    y = 1.2e-6 * u
    p = tmp_path / "rec.csv"
    np.savetxt(p, np.column_stack([t * t_scale, u * u_scale, y * y_scale]), delimiter=",",
               header="t,u,y", comments="")
    return p


@pytest.mark.parametrize(("scales", "seen"), [
    ({"y_scale": 1e6}, "is y in um or mm rather than m"),
    ({"t_scale": 1e3}, "is t in ms rather than s"),
    ({"u_scale": 1e3}, "is u in mV rather than V"),
])
def test_record_in_wrong_units_warns(tmp_path, capsys, scales, seen):
    p = _record(tmp_path, **scales)
    rc = main(["identify", "frf", "--data", str(p), "--json"])
    cap = capsys.readouterr()
    warnings = [line for line in cap.err.splitlines() if line.startswith("warning: ")]
    assert len(warnings) == 1 and seen in warnings[0], cap.err
    if rc == 0:  # the FRF of a ms-time record may still be computed: the warning is in --json
        assert any(seen in w for w in json.loads(cap.out)["warnings"])


def test_record_in_si_units_is_quiet(tmp_path, capsys):
    assert main(["identify", "frf", "--data", str(_record(tmp_path)), "--json"]) == 0
    cap = capsys.readouterr()
    assert "warning" not in cap.err and "warnings" not in json.loads(cap.out)


def test_tf_pole_above_nyquist_warns(capsys):
    from piezostage.cli._identify import _tf_plausibility

    frf = types.SimpleNamespace(sample_time=1e-4)  # Nyquist 5 kHz
    ok = types.SimpleNamespace(order=2, fit_percent=99.0,
                               natural_frequencies=np.array([2 * np.pi * 700.0] * 2))
    high = types.SimpleNamespace(order=4, fit_percent=100.0,
                                 natural_frequencies=np.array([2 * np.pi * 700.0,
                                                               2 * np.pi * 8000.0]))
    _tf_plausibility(frf, [ok])
    assert capsys.readouterr().err == ""
    _tf_plausibility(frf, [ok, high])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "order 4: pole at 8000 Hz, above" in err
    # an FRF file without a sample time: no Nyquist frequency to compare with
    _tf_plausibility(types.SimpleNamespace(sample_time=float("nan")), [high])
    assert capsys.readouterr().err == ""


def _run(r, y, controller="pi"):
    t = np.arange(r.size) * 1e-4
    return types.SimpleNamespace(t=t, r=r, y_true=y, controller=controller)


def test_start_up_transient_is_no_limit_cycle(capsys):
    # a sine that begins at 60 um: the stage starts at 0 and needs ~5 ms to get there, then
    # follows within 0.3 um -- the old check (max error > span) called this a limit cycle
    t = np.arange(20000) * 1e-4
    r = 60e-6 + 20e-6 * np.sin(2 * np.pi * 1.0 * t)
    y = r - 60e-6 * np.exp(-t / 1e-3) + 3e-7 * np.sin(2 * np.pi * 50 * t)
    assert _divergence_warning(_run(r, y)) is None
    assert capsys.readouterr().err == ""


def test_limit_cycle_after_settling_warns(capsys):
    t = np.arange(20000) * 1e-4
    r = 60e-6 + 20e-6 * np.sin(2 * np.pi * 1.0 * t)
    y = r + 30e-6 * np.sign(np.sin(2 * np.pi * 80 * t))  # settled once, then a 80 Hz cycle
    y[:10] = r[:10]
    msg = _divergence_warning(_run(r, y))
    assert msg is not None and "limit cycle" in msg and "after settling" in msg
    assert capsys.readouterr().err.count("\n") == 1
    # a run that kept no true position (track without --out) fed its score block by block:
    # the same warning, word for word
    from piezostage.cli._control import _settled_score
    from piezostage.signals import Signal

    score = _settled_score(Signal(t, r, "sine", unit="m"))
    for k0 in range(0, r.size, 7000):
        score.add(k0, y[k0:k0 + 7000])
    streamed = _run(r, None)
    assert _divergence_warning(streamed, score) == msg
    assert _divergence_warning(_run(r, r)) is None


@pytest.mark.parametrize(("extra", "seen"), [
    ({"lerned_x": 1}, "unknown field 'lerned_x'"),
    ({"sample_tme": 1e-4}, "did you mean 'sample_time'"),
    ({"length": 3}, "field 'length' = 3; valid range is 2"),
    ({"controller": 5}, "field 'controller' = 5; valid range is a text"),
])
def test_learned_file_is_strict(tmp_path, extra, seen):
    from piezostage.control import LEARNED_FORMAT, read_learned

    doc = {"format": LEARNED_FORMAT, "version": 1, "unit": "m", "sample_time": 1e-4,
           "learned": [0.0, 1e-9]}
    assert read_learned(_write(tmp_path, doc)).learned.size == 2
    p = _write(tmp_path, {**doc, **extra}, "bad.json")
    with pytest.raises(DataFileError) as err:
        read_learned(p)
    assert str(p) in str(err.value) and seen in str(err.value), str(err.value)

"""Strict TOML configs (_toml.read_toml, shared by stage, materials and decision files): an
unknown table or key is an error naming the file and suggesting the closest valid name."""

import pytest

from piezostage.cli._main import main


@pytest.mark.parametrize(("text", "needle"), [
    ("[stages]\nnoise_rms = 1e-9\n", "table = 'stages' is invalid: valid range is one of: stage "
     "(did you mean 'stage'?)"),
    ("[stage]\nnoise_rm = 1e-9\n", "[stage]: key = 'noise_rm' is invalid: valid range is one of: "),
    ("[stage]\nnoise_rm = 1e-9\n", "(did you mean 'noise_rms'?)"),
    ("top = 1\n", "table = 'top' is invalid: valid range is one of: stage\n"),
])
def test_stage_config_unknown_names(capsys, tmp_path, text, needle):
    cfg = tmp_path / "stage.toml"
    cfg.write_text(text)
    assert main(["simulate", "step", "--config", str(cfg), "--out", str(tmp_path / "s.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {cfg}: ") and needle in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s.csv").exists()


def test_materials_file_unknown_table_and_field(capsys, tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("[materials.x]\nyoungs_modulus = 7e10\n")
    assert main(["design", "analyze", "--materials-file", str(f)]) == 2
    assert "table = 'materials' is invalid: valid range is one of: material, stack (did you mean "\
        "'material'?)" in capsys.readouterr().err
    f.write_text("[material.x]\nyoungs_modulis = 7e10\n")
    assert main(["design", "analyze", "--materials-file", str(f), "--material", "x"]) == 2
    assert "[x]: key = 'youngs_modulis' is invalid" in capsys.readouterr().err


def test_decision_config_unknown_key(capsys, tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('criteria = ["a"]\nweight = [1.0]\n[scores]\nx = [1]\n')
    assert main(["design", "compare", "--config", str(f)]) == 2
    assert "'weight' is invalid: valid range is one of: criteria, max_score, scores, weights (did "\
        "you mean 'weights'?)" in capsys.readouterr().err


def test_config_folder_is_refused(capsys, tmp_path):
    assert main(["simulate", "step", "--config", str(tmp_path), "--out",
                 str(tmp_path / "s.csv")]) == 2
    assert "a TOML file, not a folder" in capsys.readouterr().err


def test_stage_sample_time_from_config_is_used_by_simulate(capsys, tmp_path):
    """The signal is made at the configured stage's sample time (no sample_time error)."""
    cfg = tmp_path / "ts.toml"
    cfg.write_text("[stage]\nsample_time = 2e-4\n")
    assert main(["simulate", "step", "--duration-s", "0.2", "--config", str(cfg), "--out",
                 str(tmp_path / "s.csv"), "--json"]) == 0
    import json

    res = json.loads(capsys.readouterr().out)
    assert res["samples"] == 1000 and res["sample_time"] == 2e-4

"""``piezostage fem ...`` commands: JSON keys (SI), errors as one line with exit status 2."""

import json

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.design import THESIS_DESIGN, get_material, get_stack
from piezostage.fem import static_analysis


def _json(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr().out
    assert rc == 0
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1  # exactly one JSON object on stdout
    return json.loads(lines[0])


def test_static_json_keys(capsys):
    d = _json(capsys, ["fem", "static", "--json", "--mesh-size-factor", "2"])
    for key in ("amplification_ratio", "input_stiffness", "input_displacement",
                "output_displacement", "max_von_mises", "n_nodes"):
        assert key in d
    # SI: metres and pascals; the thesis design at 120 V moves each input block ~10 um
    assert 5e-6 < d["input_displacement"] < 15e-6
    assert 20e6 < d["max_von_mises"] < 80e6
    # the command passes the library's figures through; its mm -> m conversion changes the
    # last bit of the geometry, and gmsh's mesh with it: measured 9e-7, so 1e-5
    lib = static_analysis(THESIS_DESIGN, get_material("al5083"), get_stack("pst150-10x10-20"),
                          mesh_size_factor=2.0)
    assert d["amplification_ratio"] == pytest.approx(lib.amplification_ratio, rel=1e-5)
    assert d["input_stiffness"] == pytest.approx(lib.input_stiffness, rel=1e-5)


def test_static_text_and_plot(capsys, tmp_path):
    png = tmp_path / "static.png"
    rc = main(["fem", "static", "--mesh-size-factor", "3", "--plot", str(png)])
    out = capsys.readouterr().out
    assert rc == 0
    assert "amplification ratio" in out
    assert png.stat().st_size > 10_000


def test_modal_json_frequencies(capsys):
    d = _json(capsys, ["fem", "modal", "--json", "--mesh-size-factor", "2", "--modes", "3"])
    f = np.array(d["frequencies"])
    assert f.shape == (3,)
    assert np.all(np.diff(f) > 0) and f[0] > 0


def test_harmonic_json(capsys):
    d = _json(capsys, ["fem", "harmonic", "--json", "--mesh-size-factor", "2",
                       "--n-frequencies", "31", "--modes", "4", "--match-identified"])
    assert len(d["frequency"]) == len(d["magnitude"]) == len(d["phase"]) == 31
    assert d["frequency"][0] == 0.0 and d["frequency"][-1] == pytest.approx(150.0)
    # H(0) against the static analysis's closing per volt (another solve; the mesh differs
    # in the last bit of the geometry as in test_static_json_keys: 1e-5)
    lib = static_analysis(THESIS_DESIGN, get_material("al5083"), get_stack("pst150-10x10-20"),
                          mesh_size_factor=2.0)
    assert d["magnitude"][0] == pytest.approx(lib.output_closing / lib.voltage, rel=1e-5)
    # a payload only adds mass: same static gain, working mode at the identified resonance
    assert d["matched_magnitude"][0] == pytest.approx(d["magnitude"][0], rel=1e-8)
    assert min(abs(f / d["identified_frequency"] - 1)
               for f in d["matched_natural_frequencies"]) < 1e-3
    assert d["identified_magnitude"][0] == pytest.approx(1.02e-6, rel=1e-3)  # 153 um / 150 V


@pytest.mark.parametrize(("argv", "flag"), [
    (["--t-mm", "9"], "--t-mm"),
    (["--alpha-deg", "1"], "--alpha-deg"),
    (["--la-mm", "8"], "--la-mm"),
    (["--voltage-v", "400"], "--voltage-v"),
    (["--mounting", "output-fixed"], "--mounting"),
    (["--plane", "membrane"], "--plane"),
    (["--mesh-size-factor", "0"], "--mesh-size-factor"),
])
def test_bad_input_one_line_error(capsys, argv, flag):
    rc = main(["fem", "static", *argv])
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert flag in lines[0]


def test_verify_json(capsys):
    d = _json(capsys, ["fem", "verify", "--json", "--t-over-r", "0.2"])
    assert abs(d["cantilever"]["error_vs_timoshenko"]) < 5e-3
    assert 0.01 < d["hinges"][0]["excess"] < 0.31

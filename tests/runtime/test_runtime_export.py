"""``piezostage export``: the files, the design as C that reads back to the same doubles,
controller.json with a meaning for every coefficient, and the command line."""

import json
import re

import numpy as np

from piezostage.runtime import controller_params, ffi, params_fields


def test_export_writes_every_file(export_dir):
    names = sorted(p.name for p in export_dir.iterdir())
    assert names == ["README.txt", "controller.json", "piezoctl.c", "piezoctl.h",
                     "piezoctl_params.c", "vectors.csv"]
    assert (export_dir / "vectors.csv").read_text().startswith("r_ahead,y,u\n")
    assert "extern const piezoctl_params_t piezoctl_design;" in (
        export_dir / "piezoctl.h").read_text()
    assert "cc -std=c99" in (export_dir / "README.txt").read_text()


def test_params_c_reads_back_to_the_same_doubles(export_dir, rt_design):
    # %.17g round-trips every double: each scalar initializer parses to the struct's value
    text = (export_dir / "piezoctl_params.c").read_text()
    values = params_fields(controller_params(rt_design, "pi+ff+zpetc"))
    found = dict(re.findall(r"^\s+\.(\w+) = ([-+0-9.e]+),$", text, re.M))
    scalars = [n for n, f in ffi.typeof("piezoctl_params_t").fields
               if f.type.kind == "primitive"]
    assert set(scalars) <= set(found)
    for name in scalars:
        assert float(found[name]) == values[name], name
    taps = re.search(r"\.zpetc_num = \{(.*?)\}", text, re.S).group(1)
    assert [float(v) for v in taps.replace("\n", "").split(",") if v.strip()] == \
        values["zpetc_num"]


def test_controller_json_explains_every_coefficient(export_dir, rt_design):
    info = json.loads((export_dir / "controller.json").read_text())
    assert info["controller"] == "pi+ff+zpetc"
    assert info["sample_time"] == 1e-4 and info["u_min"] == 0.0 and info["u_max"] == 150.0
    assert info["preview_steps"] == rt_design.shaper.advance_steps + \
        rt_design.zpetc_ff.preview_steps
    params = info["parameters"]
    assert set(params) == {n for n, _ in ffi.typeof("piezoctl_params_t").fields}
    assert all(p["meaning"] for p in params.values())
    assert params["kp"]["value"] == rt_design.pi.kp
    assert np.allclose(params["shaper_taps"]["value"], rt_design.shaper.taps, rtol=0, atol=0)
    assert "virtual stage" in info["design_source"]["plant"]
    assert info["vectors"]["samples"] >= 20_000 and info["vectors"]["saturated_samples"] > 0


def test_cli_export(tmp_path, capsys):
    from piezostage.cli._main import main

    out = tmp_path / "pi"
    assert main(["export", "--controller", "pi", "--shaper", "none", "--out", str(out),
                 "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["preview_steps"] == 0 and res["vector_samples"] == 25_000
    info = json.loads((out / "controller.json").read_text())
    assert info["parameters"]["feedforward"]["value"] == 0
    assert info["parameters"]["n_zpetc_num"]["value"] == 0
    assert main(["export", "--controller", "pid", "--out", str(out)]) == 2
    assert "--controller" in capsys.readouterr().err

"""The `piezostage` command: simulate, demo, JSON output, and one-line errors with exit 2."""

import json
import subprocess
import sys

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.data import read_record


def run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


def test_simulate_step_json_settles_near_153_um(capsys, tmp_path):
    out_file = tmp_path / "s.csv"
    rc, out, _ = run(capsys, "simulate", "step", "--amplitude-v", "150", "--duration-s", "1.2",
                     "--out", str(out_file), "--json")
    assert rc == 0
    res = json.loads(out)
    assert res["final_displacement"] == pytest.approx(153e-6, rel=0.05)
    rec = read_record(out_file)
    assert len(rec) == 12000 and rec.sample_time == pytest.approx(1e-4)


def test_simulate_triangle_prints_loop_width(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "triangle", "--out", str(tmp_path / "t.mat"))
    assert rc == 0
    line = next(s for s in out.splitlines() if "loop width" in s)
    width = float(line.split(":")[1].split("%")[0])
    assert 5.0 < width < 20.0


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_same_seed_byte_identical_different_seed_differs(capsys, tmp_path, suffix):
    files = []
    for name, seed in (("a", "4"), ("b", "4"), ("c", "5")):
        f = tmp_path / f"{name}{suffix}"
        assert run(capsys, "simulate", "multisine", "--duration-s", "0.5", "--f-min-hz", "4", "--seed", seed,
                   "--out", str(f))[0] == 0
        files.append(f)
    assert files[0].read_bytes() == files[1].read_bytes()
    assert files[0].read_bytes() != files[2].read_bytes()
    ya, yc = read_record(files[0]).y, read_record(files[2]).y
    assert np.any(ya != yc)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["simulate", "chirp", "--duration-s", "-1"], "--duration-s = -1 s is invalid"),
        (["simulate", "nonsense"], "No such command 'nonsense'"),
        (["simulate", "chirp", "--f-max-hz", "6000"], "--f-max-hz = 6000 Hz is invalid: valid range is (0, 5000) Hz"),
        (["simulate", "step", "--amplitude-v", "200"], "--offset-v + --amplitude-v = 200 V"),
        (["simulate", "sine", "--offset-v", "-10"], "--offset-v - --amplitude-v = -85 V"),
    ],
)
def test_bad_input_one_line_exit_2_no_file(capsys, tmp_path, args, needle):
    out_file = tmp_path / "x.csv"
    rc, _, err = run(capsys, *args, "--out", str(out_file))
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert needle in err
    assert not out_file.exists()
    assert list(tmp_path.iterdir()) == []


def test_bad_data_file_via_config(capsys, tmp_path):
    cfg = tmp_path / "stage.toml"
    cfg.write_text("[stage]\nnoise_rms = -1\n")
    rc, _, err = run(capsys, "simulate", "step", "--config", str(cfg), "--out",
                     str(tmp_path / "s.csv"))
    assert rc == 2 and "noise_rms" in err


def test_console_script_no_traceback(tmp_path):
    # the installed entry point: exit status 2 and one line, no traceback
    p = subprocess.run([sys.executable, "-m", "piezostage", "simulate", "chirp", "--duration",
                        "-5", "--out", str(tmp_path / "c.csv")], capture_output=True, text=True)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and p.stderr.count("\n") == 1


def test_demo_writes_plot(capsys, tmp_path):
    rc, out, _ = run(capsys, "demo", "--out", str(tmp_path), "--json")
    assert rc == 0
    res = json.loads(out)
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    assert res["stroke"] == pytest.approx(153e-6, rel=0.05)

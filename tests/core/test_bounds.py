"""Bounds before allocation: durations, populations and mesh sizes are checked against the
memory they need (one check, _validate.check_memory), with the figures in the message."""

import pytest

from piezostage._validate import RUN_BYTES_PER_SAMPLE, check_samples, memory_budget
from piezostage.cli._main import main


@pytest.fixture
def budget_100mb(monkeypatch):
    monkeypatch.setenv("PIEZOSTAGE_MEMORY_BUDGET", "1e8")
    assert memory_budget() == 100_000_000


def test_check_samples_message_has_need_budget_and_limit(budget_100mb):
    # 1e7 samples x 160 B = 1.6 GB > 100 MB; the limit scales the duration: 1000 s x 0.1/1.6
    with pytest.raises(ValueError) as exc:
        check_samples("duration", 1000.0, 1e7)
    assert RUN_BYTES_PER_SAMPLE == 160
    assert str(exc.value) == ("duration = 1000 s is invalid: valid range is at most 62.5 s on "
                              "this machine: 1e+07 samples need about 1.6 GB of memory, above "
                              "the budget of 100 MB (50% of the available memory)")
    check_samples("duration", 60.0, 6e5)  # 96 MB: allowed


@pytest.mark.parametrize(("args", "needle"), [
    (["simulate", "chirp", "--duration-s", "1000"], "--duration-s = 1000 s is invalid: valid range is "
     "at most 62.5 s"),
    (["simulate", "staircase", "--dwell-s", "1000"], "--dwell-s = 1000 s is invalid: valid range is "
     "at most 6.94 s"),
    (["track", "--duration-s", "1000"], "--duration-s = 1000 s is invalid: valid range is at "
     "most 62.5 s"),
    (["design", "optimize", "--population", "100000"], "population = 100000 is invalid: valid "
     "range is at most 2.44e+04"),
    (["fem", "static", "--mesh-size-factor", "0.05"], "--mesh-size-factor = 0.05 is invalid: "
     "valid range is >= 0.693"),
    (["fem", "convergence", "--size-factors", "1,0.5,0.05"], "--size-factors = 0.05 is invalid: "
     "valid range is >= 0.693"),
])
def test_too_large_refused_before_allocating(capsys, tmp_path, budget_100mb, args, needle):
    if args[0] == "simulate":
        args = [*args, "--out", str(tmp_path / "x.mat")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err and "of memory, above the budget of 100 MB" in err
    assert len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_huge_duration_refused_on_any_machine(capsys, tmp_path):
    # 1e5 s = 1e9 samples = 160 GB: above half of any workstation's memory today
    assert main(["simulate", "chirp", "--duration-s", "1e5", "--out", str(tmp_path / "x.csv")]) == 2
    assert "1e+09 samples need about 160 GB of memory" in capsys.readouterr().err


@pytest.mark.parametrize(("args", "err"), [
    (["identify", "feedforward", "--x-min-um", "-inf"],
     "error: --x-min-um = -inf um is invalid: valid range is a finite real number\n"),
    (["identify", "feedforward", "--x-min-um", "100", "--x-max-um", "50"],
     "error: --x-min-um = 100 um is invalid: valid range is < 50 um\n"),
    (["control", "pi", "--ts", "0"], "error: --sample-time-s = 0 s is invalid: valid range is "
     "> 0\n"),
    (["design", "optimize", "--min-stroke-um", "1e6"],
     "error: --min-stroke-um = 1e+06 um is invalid: valid range is [0, 540] um (the stack's "
     "free stroke 28.3 um x cot of the smallest arm angle: no design in the bounds reaches "
     "more)\n"),
])
def test_errors_blame_the_flag_in_its_unit(capsys, tmp_path, args, err):
    if args[0] == "identify":
        model = tmp_path / "bw.json"
        model.write_text('{"kind": "bouc_wen", "mass": 0.1, "stiffness": 76700, "damping": 470, '
                         '"d": 1e-6, "alpha": 0.3, "beta": 0.01, "gamma": 0.005, "n": 1, '
                         '"offset": 0, "vaf_percent": 99, "source": "test"}')
        args = [*args, "--model", str(model)]
    assert main(args) == 2
    assert capsys.readouterr().err == err

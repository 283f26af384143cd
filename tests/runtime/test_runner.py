"""The loop runner (`piezostage rt run`): the paced C loop, its sim backend against the
software-in-the-loop simulation, the safety stops, the Comedi backend's build and refusal.

Runs are short (at most 1 s of real time each): the runner paces at the period, so a run of
n samples takes n periods whatever the machine.
"""

import math
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.control import thesis_reference, track
from piezostage.runtime import (
    CFLAGS,
    Controller,
    RunnerSettings,
    comedi_available,
    controller_params,
    run_design,
    write_run_log,
)
from piezostage.stage import amplifier_output

TS = 1e-4
# the twin's amplifier slews 10 V per sample; runs compared with the simulation leave the
# runner's own slew limit out of the way (it would change the commands the twin gets)
NO_SLEW = 1e9
MANY = 10**9  # overruns tolerated where the test is not about them (the machine is shared)


def _stack_voltage(u: np.ndarray, stage) -> np.ndarray:
    """The twin's stack voltage for the commands ``u`` (its amplifier: DAC, range, slew)."""
    pv = stage.packed_parameters()
    out = np.empty_like(u)
    prev = stage.params.voltage_min
    for k, uk in enumerate(u):
        prev = amplifier_output(uk, prev, pv)
        out[k] = prev
    return out


def _ramp(n_up: int, n: int, top: float) -> np.ndarray:
    """0 to ``top`` (m) over ``n_up`` samples, then held, ``n`` samples."""
    return np.minimum(np.arange(n) / n_up, 1.0) * top


@pytest.fixture(scope="module")
def cli_run(export_dir, tmp_path_factory):
    """One 1 s sim run through the CLI (staircase scaled to 1 s, seed 3)."""
    log = tmp_path_factory.mktemp("rt") / "run.csv"
    code = main(["rt", "run", "--backend", "sim", "--design", str(export_dir), "--reference",
                 "staircase", "--duration", "1", "--seed", "3", "--log", str(log),
                 "--slew-v-per-s", str(NO_SLEW), "--max-overruns", str(MANY), "--json"])
    return code, log


def test_one_second_sim_run_logs_10000_rows_and_timing(cli_run):
    code, log = cli_run
    assert code == 0
    text = log.read_text().splitlines()
    header = text.index("t,r,y,u,latency_us,compute_us")
    rows = [ln for ln in text[header + 1:] if not ln.startswith("#")]
    assert len(rows) == 10_000
    assert "# stop = completed" in text
    data = np.loadtxt(log, delimiter=",", comments="#", skiprows=header + 1)
    assert data.shape == (10_000, 6)
    np.testing.assert_allclose(data[:, 0], np.arange(10_000) * TS, rtol=0, atol=1e-12)
    assert np.all(data[:, 4] >= 0) and np.all(data[:, 5] >= 0)  # latency, compute (us)
    assert any(ln.startswith("# latency_us = median ") for ln in text)


def test_cli_json_summary(export_dir, tmp_path, capsys):
    import json

    code = main(["rt", "run", "--design", str(export_dir), "--reference", "sine", "--duration",
                 "0.1", "--log", str(tmp_path / "s.csv"), "--max-overruns", str(MANY),
                 "--json"])
    assert code == 0
    res = json.loads(capsys.readouterr().out)
    assert res["samples"] == 1000 and res["stop"] == "completed"
    assert isinstance(res["overruns"], int)
    lat = res["latency_us"]
    assert set(lat) == {"median", "p99", "p999", "max"}
    assert 0 <= lat["median"] <= lat["p99"] <= lat["p999"] <= lat["max"]


def test_sim_run_equals_software_in_the_loop(cli_run, rt_design, stage):
    """The runner only paces the arithmetic: its sim run is the simulation, sample for sample."""
    _, log = cli_run
    text = log.read_text().splitlines()
    data = np.loadtxt(log, delimiter=",", comments="#",
                      skiprows=text.index("t,r,y,u,latency_us,compute_us") + 1)
    r, y, u = data[:, 1], data[:, 2], data[:, 3]
    sig = thesis_reference("staircase", duration=1.0)
    np.testing.assert_array_equal(r, sig.values)
    sim = track(sig, "pi+ff+zpetc", design=rt_design, stage=stage, seed=3)
    # the twin's amplifier turns the command written into the stack voltage track reports
    stack = _stack_voltage(u, stage)
    assert sim.u.max() > 100.0  # the run goes through the range (not a trivial zero)
    # 1e-9 V: the bound; the arithmetic is the same, so it is met with margin
    assert np.max(np.abs(u - sim.u_command)) <= 1e-9  # the commands
    assert np.max(np.abs(stack - sim.u)) <= 1e-9  # and what the stack received
    # the same measurements (16-bit ADC steps of 0.09 um; equal arithmetic gives equal codes)
    assert np.max(np.abs(y - sim.y)) <= 1e-12
    # and the commands are piezoctl_step's for r_ahead = r[min(k + P, n - 1)]
    ctl = Controller(controller_params(rt_design, "pi+ff+zpetc"))
    p = ctl.preview
    r_ahead = r[np.minimum(np.arange(r.size) + p, r.size - 1)]
    np.testing.assert_allclose(np.clip(ctl.run(r_ahead, y), 0.0, 150.0), u, rtol=0, atol=1e-9)


def test_nan_measurement_goes_to_rest(export_dir, stage):
    n, k_bad = 600, 300
    noise = stage.noise(n, 1)
    noise[k_bad] = np.nan  # the sensor's reading turns NaN at that sample
    s = RunnerSettings(slew_v_per_s=2e4, rest_v=0.0, max_overruns=MANY)
    res = run_design(export_dir, _ramp(200, n, 60e-6), settings=s, stage=stage, noise=noise)
    assert res.stop == "measurement-nan"
    assert "not finite" in res.stop_reason and f"sample {k_bad}" in res.stop_reason
    assert res.samples == k_bad + 1 and math.isnan(res.y[-1])
    assert np.all(np.isfinite(res.y[:-1]))
    du = s.slew_v_per_s * s.period_s
    assert res.u[-2] > 10 * du  # far from rest when it stopped: the ramp has work to do
    assert res.u[-1] == pytest.approx(res.u[-2] - du, abs=1e-12)  # the first step to rest
    assert res.rest_samples == math.ceil(res.u[-1] / du - 1e-12)
    assert res.final_output_v == 0.0
    assert res.info["stage_voltage_final_v"] == 0.0  # the twin received it
    assert res.info["stage_samples"] == res.samples + res.rest_samples


def test_measurement_out_of_range_stops(export_dir, stage):
    s = RunnerSettings(y_max=30e-6, max_overruns=MANY)
    res = run_design(export_dir, _ramp(300, 800, 60e-6), settings=s, stage=stage, seed=2)
    assert res.stop == "measurement-range"
    assert res.y[-1] > 30e-6 and np.all(res.y[:-1] <= 30e-6)
    assert "out of range" in res.stop_reason
    assert res.final_output_v == 0.0 and res.info["stage_voltage_final_v"] == 0.0


def test_voltage_and_slew_limits_hold(export_dir, stage):
    # the staircase's 120 um needs ~130 V: the 60 V limit and 2 V/sample must both act
    s = RunnerSettings(u_max=60.0, slew_v_per_s=2e4, max_overruns=MANY)
    sig = thesis_reference("staircase", duration=0.45)
    res = run_design(export_dir, sig, settings=s, stage=stage, seed=4)
    assert res.stop == "completed" and res.samples == sig.values.size
    du = 2e4 * TS
    assert res.u.max() == 60.0 and res.u.min() >= 0.0
    steps = np.abs(np.diff(np.concatenate([[0.0], res.u])))
    assert steps.max() <= du * (1 + 1e-12)
    assert np.sum(steps >= du * (1 - 1e-12)) > 5  # the slew limit was reached, not idle
    # without the runner's limits the same design commands more than 60 V
    free = run_design(export_dir, sig, settings=RunnerSettings(slew_v_per_s=NO_SLEW,
                                                               max_overruns=MANY),
                      stage=stage, seed=4)
    assert free.u.max() > 100.0


def test_overrun_limit_stops(export_dir, stage):
    # a 1 ns period cannot be kept (reading the clock alone takes longer): every sample
    # overruns
    s = RunnerSettings(period_s=1e-9, max_overruns=5)
    res = run_design(export_dir, np.zeros(1000), settings=s, stage=stage)
    assert res.stop == "overruns"
    assert res.overruns == 6 and res.samples == 6
    assert "too many overruns" in res.stop_reason
    assert any("differs from the design's sample time" in w for w in res.warnings)


def test_sigint_stops_and_restores_the_handler(export_dir, stage):
    run_design(export_dir, np.zeros(10), stage=stage)  # build and load before the timer runs
    before = signal.getsignal(signal.SIGINT)
    timer = threading.Timer(0.6, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        res = run_design(export_dir, _ramp(2000, 20_000, 50e-6),
                         settings=RunnerSettings(max_overruns=MANY), stage=stage)
    finally:
        timer.cancel()
    assert res.stop == "interrupted"
    assert 0 < res.samples < 20_000
    assert res.final_output_v == 0.0 and res.info["stage_voltage_final_v"] == 0.0
    assert signal.getsignal(signal.SIGINT) is before


def test_log_records_the_stop(export_dir, stage, tmp_path):
    noise = stage.noise(200, 0)
    noise[50] = np.inf  # the ADC saturates: a finite reading at its top, far out of range
    res = run_design(export_dir, np.full(200, 10e-6), stage=stage, noise=noise,
                     settings=RunnerSettings(max_overruns=MANY))
    path = write_run_log(tmp_path / "stop.csv", res)
    text = path.read_text().splitlines()
    assert "# stop = measurement-range" in text
    assert any(ln.startswith("# stop_reason = measurement out of range") for ln in text)
    data = np.loadtxt(path, delimiter=",", comments="#",
                      skiprows=text.index("t,r,y,u,latency_us,compute_us") + 1)
    p = stage.params
    top = (p.adc_range - 2 * p.adc_range / 2**p.adc_bits) / p.sensor_sensitivity * p.sensor_gain
    assert data.shape[0] == 51 and data[-1, 2] == pytest.approx(top, rel=1e-12)
    np.testing.assert_array_equal(data[:, 3], res.u)  # 17 digits: exact


def test_settings_refused():
    with pytest.raises(ValueError, match="rest_v"):
        RunnerSettings(u_min=10.0, u_max=100.0, rest_v=5.0)
    with pytest.raises(ValueError, match="u_max"):
        RunnerSettings(u_min=10.0, u_max=10.0)
    with pytest.raises(ValueError, match="slew_v_per_s"):
        RunnerSettings(slew_v_per_s=0.0)
    with pytest.raises(ValueError, match="y_max"):
        RunnerSettings(y_min=1e-6, y_max=-1e-6)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    return err[0]


def test_cli_refuses_a_missing_design(tmp_path, capsys):
    code = main(["rt", "run", "--design", str(tmp_path / "nope"), "--log",
                 str(tmp_path / "l.csv")])
    assert code == 2
    assert "does not exist" in _one_error_line(capsys)
    assert not (tmp_path / "l.csv").exists()


_HAVE_COMEDI = comedi_available()


@pytest.mark.skipif(not _HAVE_COMEDI, reason="libcomedi-dev (<comedilib.h>) not installed")
@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_comedi_backend_compiles_warning_free(cc, tmp_path):
    from shutil import which

    from piezostage.runtime._runner import _C_DIR

    if which(cc) is None:
        pytest.skip(f"{cc} not installed")
    proc = subprocess.run([cc, *CFLAGS, "-c", str(_C_DIR / "rt_comedi.c"), "-o",
                           str(tmp_path / "rt_comedi.o")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("device", ["missing", "/dev/null"])  # absent; not a Comedi device
def test_comedi_without_a_device_fails_cleanly(device, export_dir, tmp_path, capsys):
    dev = str(tmp_path / "comedi0") if device == "missing" else device
    code = main(["rt", "run", "--backend", "comedi", "--design", str(export_dir), "--device",
                 dev, "--amplifier-gain", "50",
                 "--sensor-scale-m-per-v", "3e-4", "--log", str(tmp_path / "l.csv")])
    assert code == 2
    line = _one_error_line(capsys)
    if _HAVE_COMEDI:
        assert "--device" in line and "cannot open Comedi device" in line
    else:
        assert "libcomedi" in line
    assert not (tmp_path / "l.csv").exists()


def test_comedi_needs_the_gain_and_scale(export_dir, tmp_path, capsys):
    code = main(["rt", "run", "--backend", "comedi", "--design", str(export_dir), "--log",
                 str(tmp_path / "l.csv"), "--sensor-scale-m-per-v", "3e-4"])
    assert code == 2
    assert "--amplifier-gain" in _one_error_line(capsys)


_C_MAIN = r"""
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include "runner.h"

/* a first-order stage, 1 um per V, and a sensor that fails on request */
typedef struct { double x; long k; long nan_at; long sigint_at; } plant_t;

static int rd(void *ctx, double *y)
{
    plant_t *p = (plant_t *)ctx;
    if (p->k == p->sigint_at) raise(SIGINT);
    *y = p->k == p->nan_at ? NAN : p->x;
    return 0;
}

static int wr(void *ctx, double u)
{
    plant_t *p = (plant_t *)ctx;
    p->x += 0.05 * (1e-6 * u - p->x);
    p->k++;
    return 0;
}

static double r[2000], lr[2000], ly[2000], lu[2000], lat[2000], comp[2000];

static void run(long nan_at, long sigint_at)
{
    rt_config_t cfg = {1e-5, 0.0, 100.0, 2e5, 0.0, -1e-3, 1e-3, 1000000000LL, 0, 0};
    plant_t p = {0.0, 0, nan_at, sigint_at};
    rt_io_t io = {rd, wr, NULL};
    rt_result_t res;
    long k, bad = 0;
    io.ctx = &p;
    for (k = 0; k < 2000; k++) r[k] = k < 500 ? 1e-7 * k : 5e-5;
    if (rt_run(&cfg, &io, r, 2000, lr, ly, lu, lat, comp, &res) != 0) {
        printf("error\n");
        return;
    }
    for (k = 0; k < res.samples; k++) {
        double prev = k ? lu[k - 1] : 0.0;
        if (!(lu[k] >= 0.0 && lu[k] <= 100.0) || fabs(lu[k] - prev) > 2.0 + 1e-12) bad++;
    }
    printf("%d %lld %lld %.17g %ld %ld\n", res.stop, res.samples, res.rest_samples,
           res.final_output_v, bad, p.k);
}

int main(void)
{
    run(-1, -1);
    run(700, -1);
    run(-1, 300);
    return 0;
}
"""


@pytest.mark.parametrize("cc", ["gcc", pytest.param("clang", marks=pytest.mark.slow)])
def test_runner_c_under_sanitizers(cc, export_dir, tmp_path):
    """runner.c with the exported design and a C stage, under ASan/UBSan: the three ways out
    (completed, NaN measurement, SIGINT), limits held, output brought to rest."""
    from shutil import which

    from piezostage.runtime import compile_c
    from piezostage.runtime._runner import _C_DIR

    if which(cc) is None:
        pytest.skip(f"{cc} not installed")
    main_c = tmp_path / "main.c"
    main_c.write_text(_C_MAIN)
    exe = compile_c([_C_DIR / "runner.c", export_dir / "piezoctl.c",
                     export_dir / "piezoctl_params.c", main_c], tmp_path / "rt", cc=cc,
                    flags=["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"],
                    include_dirs=[export_dir, _C_DIR])
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    rows = [ln.split() for ln in proc.stdout.splitlines()]
    assert len(rows) == 3
    (s0, n0, _, f0, b0, k0), (s1, n1, _, f1, b1, _), (s2, n2, _, f2, b2, _) = rows
    assert (s0, n0, b0) == ("0", "2000", "0")  # completed, every sample, limits held
    assert (s1, n1, b1) == ("2", "701", "0")   # NaN at sample 700: that row is the last
    assert (s2, n2, b2) == ("1", "301", "0")   # SIGINT during sample 300's read
    assert float(f0) == float(f1) == float(f2) == 0.0  # all at rest afterwards
    assert int(k0) >= 2000


def test_sim_refuses_a_twin_at_another_sample_time(export_dir):
    from piezostage.stage import StageParameters, VirtualStage

    slow = VirtualStage(StageParameters(sample_time=2e-4))
    with pytest.raises(ValueError, match=r"design's sample time 0\.0001 s"):
        run_design(export_dir, np.zeros(10), stage=slow)


@pytest.mark.slow
def test_warns_where_sched_fifo_and_mlockall_are_refused(export_dir, tmp_path):
    """Without CAP_SYS_NICE and CAP_IPC_LOCK (and a 64 KiB memlock limit) the run goes on
    under the normal scheduler and says so, on stderr and in the JSON."""
    import json
    import shutil
    import sys

    if shutil.which("setpriv") is None or os.geteuid() != 0:
        pytest.skip("needs root and util-linux's setpriv to drop the capabilities")
    caps = "-sys_nice,-ipc_lock"
    cmd = (f"ulimit -l 64; exec {sys.executable} -m piezostage rt run --design {export_dir} "
           f"--duration 0.05 --log {tmp_path / 'l.csv'} --max-overruns {MANY} --json")
    proc = subprocess.run(["setpriv", f"--inh-caps={caps}", f"--bounding-set={caps}", "bash",
                           "-c", cmd], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert res["samples"] == 500
    err = proc.stderr
    assert "warning: SCHED_FIFO priority 80 not permitted" in err
    assert "warning: mlockall refused" in err
    assert len(res["warnings"]) == 2


def test_cli_ctrl_c_exit_status_and_log(export_dir, tmp_path, capsys):
    import json

    log = tmp_path / "int.csv"
    argv = ["rt", "run", "--design", str(export_dir), "--reference", "sine", "--duration", "3",
            "--log", str(log), "--max-overruns", str(MANY), "--json"]
    main([*argv[:7], "0.01", *argv[8:]])  # warm: build, load, compile before the timer
    capsys.readouterr()
    timer = threading.Timer(0.8, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        code = main(argv)
    finally:
        timer.cancel()
    assert code == 130
    res = json.loads(capsys.readouterr().out)
    assert res["stop"] == "interrupted" and res["samples"] < 30_000
    assert res["final_output_v"] == 0.0
    assert "# stop = interrupted" in log.read_text().splitlines()


def test_cli_refuses_a_design_init_refuses(export_dir, tmp_path, capsys):
    import re
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(export_dir, bad)
    src = (bad / "piezoctl_params.c").read_text()
    (bad / "piezoctl_params.c").write_text(re.sub(r"\.kp = [^,]+,", ".kp = -1.0,", src))
    code = main(["rt", "run", "--design", str(bad), "--log", str(tmp_path / "l.csv")])
    assert code == 2
    assert "piezoctl_init refused the design" in _one_error_line(capsys)
    assert not (tmp_path / "l.csv").exists()


@pytest.mark.slow
@pytest.mark.parametrize("controller,structure", [("pi", "series"), ("pi+zpetc", "series"),
                                                  ("pi+ff", "series"),
                                                  ("pi+ff+zpetc", "parallel")])
def test_sim_run_equals_simulation_every_architecture(controller, structure, stage,
                                                      tmp_path):
    from piezostage.control import design_tracking
    from piezostage.runtime import export_controller

    d = design_tracking(stage, feedforward_structure=structure)
    export_controller(d, controller, tmp_path / "d", stage=stage)
    sig = thesis_reference("sine", duration=1.0)
    res = run_design(tmp_path / "d", sig, stage=stage, seed=5,
                     settings=RunnerSettings(slew_v_per_s=NO_SLEW, max_overruns=MANY))
    sim = track(sig, controller, design=d, stage=stage, seed=5)
    assert res.stop == "completed"
    assert np.max(np.abs(res.u - sim.u_command)) <= 1e-9  # the bound
    assert np.max(np.abs(_stack_voltage(res.u, stage) - sim.u)) <= 1e-9
    assert np.max(np.abs(res.y - sim.y)) <= 1e-12

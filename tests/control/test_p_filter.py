"""The low-pass on the proportional path's measurement (``p_filter_frequency``): the filter
against its closed forms and scipy's Butterworth design, the closed loop the ZPETC inverts
against the loop's own algebra, the C runtime against the Python filter, its init refusals,
and the export's vectors replayed through a separately compiled C main under sanitizers."""

import dataclasses
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from piezostage._errors import ParameterError
from piezostage.cli._main import main
from piezostage.control import (
    LoopSettings,
    TrackingOptions,
    closed_loop,
    design_tracking,
    discrete_plant,
    discretize_pi,
    low_pass,
)
from piezostage.runtime import (
    CONSTANTS,
    Controller,
    compile_c,
    controller_params,
    export_controller,
    ffi,
    field_meanings,
    lib,
)

TS = 1e-4
_MAIN = Path(__file__).parents[1] / "runtime" / "c" / "replay_main.c"


def _response(b, a, f):
    z1 = np.exp(-2j * np.pi * np.asarray(f, dtype=float) * TS)  # z^-1

    def ev(c):
        return np.polyval(np.asarray(c, dtype=float)[::-1], z1)

    return ev(b) / ev(a)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("fc", [20.0, 45.0, 300.0, 2000.0])
def test_low_pass_dc_gain_and_cut_off(order, fc):
    lp = low_pass(fc, order=order, sample_time=TS)
    # closed forms: unit DC gain, half the power at the cut-off (pre-warped Tustin); round-off
    # of a few coefficients of order 1: 1e-12
    assert lp.b.sum() / lp.a.sum() == pytest.approx(1.0, abs=1e-12)
    assert abs(_response(lp.b, lp.a, fc)) ** 2 == pytest.approx(0.5, abs=1e-12)
    # a second derivation: scipy's digital Butterworth (it pre-warps the same way)
    b, a = scipy.signal.butter(order, fc, fs=1.0 / TS)
    np.testing.assert_allclose(lp.b[: order + 1], b, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(lp.a[: order + 1], a, rtol=1e-9, atol=1e-15)
    # the slope above the cut-off: -20 dB per decade per order, asymptotically (a decade
    # above a cut-off far below Nyquist: within 0.1 of the power law)
    if fc <= 45.0:
        g = abs(_response(lp.b, lp.a, 10 * fc))
        assert g == pytest.approx(0.1 ** order, rel=0.1)


def test_low_pass_bad_input():
    with pytest.raises(ParameterError, match="frequency"):
        low_pass(5000.0, sample_time=TS)  # the Nyquist frequency
    with pytest.raises(ParameterError, match="frequency"):
        low_pass(0.0)
    with pytest.raises(ParameterError, match="order"):
        low_pass(50.0, order=3)
    with pytest.raises(ParameterError, match="p_filter_order"):
        TrackingOptions(p_filter_frequency=50.0, p_filter_order=4)
    with pytest.raises(ParameterError, match="p_filter_frequency"):
        TrackingOptions(p_filter_frequency=-1.0)
    with pytest.raises(ParameterError, match="p_filter"):
        discretize_pi(1.0, 1.0, sample_time=TS, p_filter=low_pass(50.0, sample_time=2e-4))


@pytest.fixture(scope="module")
def filtered(stage):
    return design_tracking(stage, p_filter_frequency=45.0)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("with_ff", [False, True])
def test_closed_loop_includes_the_filter(filtered, order, with_ff):
    # second derivation, in the frequency domain: u = C r (+ r / K0) - (kp F + C_I) y, so
    # T = P (C [+ 1/K0]) / (1 + P (kp F + C_I)), evaluated point by point
    d = filtered
    lp = low_pass(45.0, order=order, sample_time=TS)
    pi = discretize_pi(d.pi.kp, d.pi.ki, sample_time=TS, p_filter=lp)
    k0 = d.feedforward_gain if with_ff else None
    num, den = closed_loop(d.plant, pi, feedforward_gain=k0, delay=d.plant_delay)
    f = np.array([0.5, 5.0, 45.0, 100.0, 132.0, 300.0, 2000.0])
    pn, pd = discrete_plant(d.plant, TS, delay=d.plant_delay)
    p = _response(pn, pd, f)
    ci = _response([pi.ki * TS * pi.w1, pi.ki * TS * pi.w0], [1.0, -1.0], f)
    c = pi.kp + ci
    cy = pi.kp * _response(lp.b, lp.a, f) + ci
    t = p * (c + (0.0 if k0 is None else 1.0 / k0)) / (1.0 + p * cy)
    # the polynomial products of a loop of order ~8 lose ~1e-7 of the response's size
    np.testing.assert_allclose(_response(num, den, f), t, rtol=2e-6)
    # and the filter changes the loop (the proportional path's noise gain at the resonance)
    plain = closed_loop(d.plant, discretize_pi(d.pi.kp, d.pi.ki, sample_time=TS),
                        feedforward_gain=k0, delay=d.plant_delay)
    assert not np.allclose(_response(*plain, 132.0), _response(num, den, 132.0), rtol=1e-3)


def test_design_carries_the_filter_to_the_runtime(filtered, stage):
    d = filtered
    lp = d.settings.pi.p_filter
    assert lp.frequency == 45.0 and lp.order == 2
    info = d.info()
    assert info["p_filter_frequency"] == 45.0 and info["p_filter_order"] == 2
    # the ZPETC inverts the loop with the filter: its product with that loop is 1 at DC
    num, den = closed_loop(d.plant, d.settings.pi, feedforward_gain=d.feedforward_gain,
                           delay=d.plant_delay)
    z = d.zpetc_ff
    g = _response(z.num, z.den, 0.0) * _response(num, den, 0.0)
    assert abs(g) == pytest.approx(1.0, abs=1e-6)
    s = controller_params(d, "pi+ff+zpetc").struct
    assert s.p_filter == 1
    np.testing.assert_array_equal([s.p_filter_b[i] for i in range(3)], lp.b)
    np.testing.assert_array_equal([s.p_filter_a[0], s.p_filter_a[1]], lp.a[1:])
    off = controller_params(design_tracking(stage, plant=d.plant, hysteresis=d.hysteresis),
                            "pi").struct
    assert off.p_filter == 0
    meanings = field_meanings()
    for name in ("p_filter", "p_filter_b", "p_filter_a"):
        assert meanings[name][0]


@pytest.mark.parametrize("order", [1, 2])
def test_c_filter_equals_the_python_filter(filtered, order):
    # in its linear range (limits far away, no anti-windup): u = kp (r - F y) + C_I (r - y),
    # F started in its steady state at the first y (lfilter with lfilter_zi)
    lp = low_pass(60.0, order=order, sample_time=TS)
    pi = discretize_pi(filtered.pi.kp, filtered.pi.ki, sample_time=TS, p_filter=lp)
    st = LoopSettings(pi=pi, anti_windup="none", notches=(), u_min=-1e6, u_max=1e6)
    d = dataclasses.replace(filtered, settings=st)
    rng = np.random.default_rng(7)
    y = 3e-6 + 1e-6 * rng.standard_normal(4000)
    r = np.full(4000, 2e-6)
    u = Controller(controller_params(d, "pi")).run(r, y)
    yf = scipy.signal.lfilter(lp.b, lp.a, y, zi=scipy.signal.lfilter_zi(lp.b, lp.a) * y[0])[0]
    ui = scipy.signal.lfilter([pi.ki * TS * pi.w1, pi.ki * TS * pi.w0], [1.0, -1.0], r - y)
    # the integrator's pole at z = 1 accumulates round-off (as in the runtime's PI test):
    # 2e-8 V of a ~1 V command
    np.testing.assert_allclose(u, pi.kp * (r - yf) + ui, rtol=0, atol=2e-8)


_REFUSALS = {
    "unstable pair": (lambda s: s.p_filter_a.__setitem__(1, 1.2), "PIEZOCTL_E_P_FILTER"),
    "pole at z = 1": (lambda s: (s.p_filter_a.__setitem__(0, -1.0),
                                 s.p_filter_a.__setitem__(1, 0.0)), "PIEZOCTL_E_P_FILTER"),
    "not unit DC gain": (lambda s: s.p_filter_b.__setitem__(0, 2 * s.p_filter_b[0]),
                         "PIEZOCTL_E_P_FILTER"),
    "nan coefficient": (lambda s: s.p_filter_b.__setitem__(1, float("nan")),
                        "PIEZOCTL_E_NONFINITE"),
    "unknown switch": (lambda s: setattr(s, "p_filter", 2), "PIEZOCTL_E_P_FILTER"),
}


@pytest.mark.parametrize("case", sorted(_REFUSALS))
def test_init_refuses_a_bad_filter(filtered, case):
    change, code = _REFUSALS[case]
    p = controller_params(filtered, "pi+ff+zpetc")
    change(p.struct)
    c = ffi.new("piezoctl_t *")
    assert lib().piezoctl_init(c, p.struct) == CONSTANTS[code]
    with pytest.raises(ValueError, match="controller parameters"):
        Controller(p)


@pytest.fixture(scope="module")
def filtered_export(tmp_path_factory, filtered, stage):
    out = tmp_path_factory.mktemp("export-p-filter")
    export_controller(filtered, "pi+ff+zpetc", out, stage=stage, seed=0)
    return out


def test_export_lists_and_replays_the_filter(filtered_export, filtered):
    doc = json.loads((filtered_export / "controller.json").read_text())
    text = json.dumps(doc)
    assert "p_filter_b" in text and "p_filter_a" in text
    assert "p_filter = 1" in (filtered_export / "piezoctl_params.c").read_text().replace(
        ".p_filter =", "p_filter =")
    data = np.loadtxt(filtered_export / "vectors.csv", delimiter=",", skiprows=1)
    r, y, u = data[:, 0], data[:, 1], data[:, 2]
    got = Controller(controller_params(filtered, "pi+ff+zpetc")).run(r, y)
    assert np.max(np.abs(got - u)) <= 1e-9  # the runtime tests' replay bound


@pytest.mark.parametrize("cc", [c for c in ("gcc", "clang") if shutil.which(c)])
def test_filter_vectors_replay_under_sanitizers(cc, filtered_export, tmp_path):
    sources = [_MAIN, filtered_export / "piezoctl.c", filtered_export / "piezoctl_params.c"]
    exe = compile_c(sources, tmp_path / "replay", cc=cc, include_dirs=[filtered_export],
                    flags=["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"])
    proc = subprocess.run([str(exe), str(filtered_export / "vectors.csv")],
                          capture_output=True, text=True, check=False, timeout=60,
                          env={"ASAN_OPTIONS": "detect_leaks=1", "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    fields = proc.stdout.split()
    assert float(fields[5]) <= 1e-9


def test_track_json_names_the_filter(capsys):
    assert main(["track", "--controller", "pi", "--reference", "sine", "--duration", "0.5",
                 "--p-filter-hz", "45", "--json"]) == 0
    d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert d["p_filter_frequency"] == 45.0 and d["p_filter_order"] == 2
    assert main(["track", "--controller", "pi", "--p-filter-hz", "6000"]) == 2
    err = capsys.readouterr().err
    assert "--p-filter-hz" in err and "Hz" in err


@pytest.mark.parametrize("argv, needle", [
    (["track", "--design-play-v", "wide"], "--design-play-v"),
    (["track", "--design-play-v", "9"], "--design-play-v"),
    (["track", "--p-filter-order", "3", "--p-filter-hz", "45"], "--p-filter-order"),
    (["identify", "hysteresis", "--data", "x.csv", "--play-v", "-1"], "--play-v"),
])
def test_play_and_filter_flags_one_line_errors(capsys, argv, needle, tmp_path):
    if "--data" in argv:  # a readable triangle record, so that the flag is what fails
        t = np.arange(2000) * 1e-4
        u = 75.0 - 75.0 * np.cos(2 * np.pi * 5 * t)
        f = tmp_path / "tri.csv"
        np.savetxt(f, np.column_stack([t, u, 1e-6 * u]), delimiter=",", header="t,u,y",
                   comments="")
        argv = [str(f) if a == "x.csv" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and needle in err


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("fc", [1.0, 3.0, 10.0, 4000.0])
def test_runtime_takes_every_cut_off_low_pass_designs(filtered, order, fc):
    # from the floor (1e-4 / Ts = 1 Hz) to near Nyquist the runtime's unit-DC-gain check
    # passes: b is built from a's own sum (the check's 1 + a1 + a2 cancels to ~(2 pi f Ts)^2,
    # from k^2 / den the sums differed by 4e-8 of it at 0.1 Hz, refused). The filter is still
    # the pre-warped Butterworth: -3 dB at the cut-off to 1e-9 (the cancellation's rounding)
    lp = low_pass(fc, order=order, sample_time=TS)
    assert lp.b[0] + lp.b[1] + lp.b[2] == 1.0 + lp.a[1] + lp.a[2]
    assert abs(_response(lp.b, lp.a, fc)) ** 2 == pytest.approx(0.5, abs=1e-9)
    p = controller_params(filtered, "pi+ff+zpetc")
    for i in range(3):
        p.struct.p_filter_b[i] = lp.b[i]
    p.struct.p_filter_a[0], p.struct.p_filter_a[1] = lp.a[1], lp.a[2]
    assert lib().piezoctl_check(p.struct) == CONSTANTS["PIEZOCTL_OK"]


def test_cut_off_below_the_floor_is_refused_by_name(stage):
    with pytest.raises(ParameterError, match=r"^frequency = 0\.5 Hz .* \[1, 5000\)"):
        low_pass(0.5, sample_time=TS)
    with pytest.raises(ParameterError, match=r"^p_filter_frequency = 0\.1 Hz"):
        design_tracking(stage, p_filter_frequency=0.1)


@pytest.mark.parametrize("order", [1, 2])
def test_sensitivity_is_one_over_one_plus_the_feedback_loop(filtered, order):
    # S = 1 / (1 + P C_y), C_y = kp F + C_I: evaluated from its pieces on the unit circle (a
    # second derivation of the polynomials); without the filter it is 1 - T (closed_loop). With
    # the filter 1 - T is not S (the ILC's noise floor used 1 - T: 0.69 x the true floor at
    # 45 Hz, Q 120 Hz). Tolerance 1e-6 from 10 Hz up: products of degree-7 polynomials with
    # roots clustered at z = 1 keep about eight digits there (measured 6e-8; 1.2e-5 at 1 Hz,
    # where |S| is 0.09 and adds nothing to the floor); the wrong S is off by > 0.1
    from piezostage.control import ilc_noise_floor, sensitivity

    d = filtered
    lp = low_pass(45.0, order=order, sample_time=TS)
    f = np.linspace(10.0, 4900.0, 400)
    plain = discretize_pi(d.pi.kp, d.pi.ki, sample_time=TS)
    sn, sd = sensitivity(d.plant, plain, delay=d.plant_delay)
    tn, td = closed_loop(d.plant, plain, delay=d.plant_delay)
    np.testing.assert_allclose(_response(sn, sd, f), 1.0 - _response(tn, td, f), atol=1e-6)
    pif = discretize_pi(d.pi.kp, d.pi.ki, sample_time=TS, p_filter=lp)
    sn, sd = sensitivity(d.plant, pif, delay=d.plant_delay)
    pn, pd = discrete_plant(d.plant, TS, delay=d.plant_delay)
    integral = _response([pif.ki * TS * pif.w1, pif.ki * TS * pif.w0], [1.0, -1.0], f)
    c_y = pif.kp * _response(lp.b, lp.a, f) + integral
    expected = 1.0 / (1.0 + _response(pn, pd, f) * c_y)
    np.testing.assert_allclose(_response(sn, sd, f), expected, rtol=1e-6)
    tn, td = closed_loop(d.plant, pif, delay=d.plant_delay)
    assert np.max(np.abs(_response(sn, sd, f) - (1.0 - _response(tn, td, f)))) > 0.1
    # the floor: noise_rms sqrt(mean |Q|^4 |S|^2), with S the one above, not 1 - T
    floor = ilc_noise_floor(d, noise_rms=5e-7, cutoff_frequency=120.0)
    grid = np.linspace(0.0, 0.5 / TS, 4001)
    sos = scipy.signal.butter(2, 120.0, fs=1.0 / TS, output="sos")
    _, hq = scipy.signal.sosfreqz(sos, worN=grid, fs=1.0 / TS)
    sn, sd = sensitivity(d.plant, d.settings.pi, notches=d.settings.notches,
                         delay=d.plant_delay)
    s = _response(sn, sd, grid)
    assert floor == pytest.approx(5e-7 * np.sqrt(np.mean(np.abs(hq) ** 4 * np.abs(s) ** 2)),
                                  rel=1e-3)

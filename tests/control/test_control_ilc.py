"""Iterative learning control (control/_ilc.py) and the learned-feedforward hook of track()
(contract A): the hook's arithmetic, the noise estimates against independent computations,
learning on a shortened sine with a design identified on the twin, the file and the CLI."""

import json

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from piezostage import DataFileError, ParameterError
from piezostage.cli._main import main
from piezostage.control import (
    ilc_adjoint,
    ilc_learning_design,
    ilc_noise_floor,
    ilc_trial_seed,
    input_shaper,
    learn_ilc,
    noise_rms_estimate,
    read_learned,
    thesis_reference,
    track,
    write_learned,
)


def test_learned_is_added_to_the_loop_reference(stage, design):
    ref = thesis_reference("staircase", duration=0.9)
    rng = np.random.default_rng(4)
    ell = 1e-7 * rng.standard_normal(ref.values.size)
    for c in ("pi", "pi+ff+zpetc"):
        base = track(ref, c, design=design, stage=stage, seed=2)
        res = track(ref, c, design=design, stage=stage, seed=2, learned=ell)
        # after the shaper and the ZPETC, exactly (contract A)
        np.testing.assert_array_equal(res.r_loop, base.r_loop + ell)
        np.testing.assert_array_equal(res.r, base.r)
    zero = track(ref, "pi+ff", design=design, stage=stage, seed=2, learned=np.zeros(ref.values.size))
    np.testing.assert_array_equal(zero.y, track(ref, "pi+ff", design=design, stage=stage,
                                                seed=2).y)
    for bad in (ell[:-1], np.full(ref.values.size, np.nan), ell.reshape(-1, 1)):
        with pytest.raises(ParameterError, match="learned"):
            track(ref, "pi", design=design, stage=stage, learned=bad)


def test_noise_estimate_ignores_the_signal():
    # white noise of 0.5 um on a staircase (sparse jumps) plus a 1 Hz sine: the MAD of the
    # first difference gives sigma; its relative standard error for 9e4 samples is ~0.4 %,
    # the tracking signal's own differences (47 nm per sample at most) add < 0.5 %
    rng = np.random.default_rng(7)
    t = np.arange(90_000) * 1e-4
    signal = 30e-6 * np.floor(t) + 1e-6 * np.sin(2 * np.pi * t)
    est = noise_rms_estimate(signal + 0.5e-6 * rng.standard_normal(t.size))
    assert est == pytest.approx(0.5e-6, rel=0.02)


def test_noise_estimate_is_numpys_median_formula():
    # the compiled selection against numpy's definition, value for value: odd and even
    # lengths, ties, sorted and organ-pipe orders (a quickselect's bad cases), inf and NaN
    rng = np.random.default_rng(3)

    def numpy_form(e):
        d = np.diff(e)
        return 1.482602218505602 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0)

    cases = []
    for n in (3, 4, 5, 6, 7, 10, 11, 100, 101, 5000, 5001):
        cases += [rng.standard_normal(n), np.round(3 * rng.standard_normal(n)) / 7,
                  np.cumsum(rng.standard_normal(n)), np.cumsum(np.cumsum(np.ones(n))),
                  np.repeat(rng.standard_normal(n // 3 + 1), 3)[:n], np.zeros(n),
                  np.cumsum(np.concatenate([np.arange(n // 2), np.arange(n - n // 2)[::-1]]))]
    for value in (np.inf, -np.inf, np.nan):
        e = rng.standard_normal(50)
        e[17] = value
        cases.append(e)
    with np.errstate(invalid="ignore"):
        for e in cases:
            expected = numpy_form(e)
            got = noise_rms_estimate(e)
            assert got == expected or (np.isnan(got) and np.isnan(expected))
    with pytest.raises(ParameterError, match="3 samples"):
        noise_rms_estimate(np.ones(2))


def test_white_noise_floor_matches_a_time_domain_simulation(design):
    # independent check of ilc_noise_floor: white noise through S = 1 - T of the design's
    # loop (lfilter of its num/den) and the zero-phase Q (sosfiltfilt)
    z = design.zpetc_pi
    rng = np.random.default_rng(11)
    n = 0.5e-6 * rng.standard_normal(2_000_000)
    s_n = n - scipy.signal.lfilter(z.loop_num, z.loop_den, n)
    sos = scipy.signal.butter(2, 10.0 * 2 * z.sample_time, output="sos")
    sim = np.sqrt(np.mean(scipy.signal.sosfiltfilt(sos, s_n)[10_000:-10_000] ** 2))
    floor = ilc_noise_floor(design, noise_rms=0.5e-6, cutoff_frequency=10.0)
    # 200 s through a ~10 Hz band: ~4000 independent values, RMS known to ~1.1 %; 5 % = 4.5 sd
    assert floor == pytest.approx(sim, rel=0.05)
    # and far below the noise itself: Q keeps ~10 Hz of 5 kHz and S < 1 inside it
    assert floor < 0.03 * 0.5e-6


@pytest.fixture(scope="module")
def short_ilc(stage, identified_design):
    ref = thesis_reference("sine", duration=2.0)
    return ref, learn_ilc(ref, "pi+ff+zpetc", design=identified_design, stage=stage,
                          iterations=4, seed=5, stop_factor=1.0)


def test_ilc_learns_the_repeated_error(short_ilc):
    ref, res = short_ilc
    its = res.iterations
    assert [it.trial for it in its] == list(range(1, len(its) + 1))
    # each trial its own noise seed, derived from the base seed
    assert [it.seed for it in its] == [ilc_trial_seed(5, j) for j in range(1, len(its) + 1)]
    assert len({it.seed for it in its} | {res.repeat_seed}) == len(its) + 1
    assert its[0].learned_rms == 0.0
    # measured on the identified design: true RMS 640 nm -> 200 nm by trial 2 and 3; the
    # measured error falls to its noise floor (sensor noise 0.5 um): VAF 99.977 -> 99.989 %
    assert min(it.rms_error_true for it in its[1:]) < 0.5 * its[0].rms_error_true
    assert res.final.metrics.vaf_percent > its[0].vaf_percent + 0.005
    assert res.learned.shape == ref.values.shape
    assert res.final.seed == its[res.best_trial - 1].seed
    # the noise estimated from the measured error is the twin's 0.5 um (+4 % measured: the
    # error's own sample-to-sample changes and the ADC's quantisation)
    assert res.noise_rms == pytest.approx(0.5e-6, rel=0.08)
    assert 0 < res.white_noise_floor < res.inband_noise_floor < its[0].inband_error


def test_same_seed_same_trials(stage, identified_design, short_ilc):
    ref, res = short_ilc
    again = learn_ilc(ref, "pi+ff+zpetc", design=identified_design, stage=stage,
                      iterations=2, seed=5, stop_factor=1.0)
    for a, b in zip(again.iterations, res.iterations[:2], strict=True):
        np.testing.assert_array_equal(list(a.as_dict().values()), list(b.as_dict().values()))


def test_stop_rule_at_the_noise_floor(stage, identified_design):
    ref = thesis_reference("sine", duration=1.0)
    # a stop factor so large that the first trial is already "at the floor"
    res = learn_ilc(ref, "pi", design=identified_design, stage=stage, iterations=5,
                    stop_factor=1e6)
    assert res.stop_reason == "noise floor"
    assert len(res.iterations) == 1


def test_bad_ilc_settings_are_refused(stage, design):
    ref = thesis_reference("sine", duration=0.5)
    for kw, name in ((dict(gain=2.0), "gain"), (dict(cutoff_frequency=6000.0), "cutoff"),
                     (dict(iterations=0), "iterations"), (dict(stop_factor=0.5), "stop_factor"),
                     (dict(initial=np.zeros(3)), "initial")):
        with pytest.raises(ParameterError, match=name):
            learn_ilc(ref, "pi", design=design, stage=stage, **kw)


def test_learned_file_round_trip_and_checks(short_ilc, identified_design, tmp_path):
    ref, res = short_ilc
    path = write_learned(tmp_path / "l.json", res, design=identified_design,
                         reference_name="sine")
    back = read_learned(path, length=ref.values.size, sample_time=1e-4)
    np.testing.assert_array_equal(back.learned, res.learned)
    assert back.controller == "pi+ff+zpetc" and back.reference == "sine"
    assert back.design["plant_source"].startswith("identified")
    doc = json.loads(path.read_text())
    assert doc["format"] == "piezostage-learned-feedforward" and doc["unit"] == "m"
    assert len(doc["ilc"]["iterations"]) == len(res.iterations)
    with pytest.raises(DataFileError, match="valid range is the reference's 10 samples"):
        read_learned(path, length=10)
    with pytest.raises(DataFileError, match="sample time"):
        read_learned(path, sample_time=2e-4)
    (tmp_path / "x.json").write_text('{"format": "other"}')
    with pytest.raises(DataFileError, match="format"):
        read_learned(tmp_path / "x.json")
    with pytest.raises(DataFileError, match="does not exist"):
        read_learned(tmp_path / "missing.json")


def test_cli_ilc_json_learned_out_and_in(capsys, tmp_path):
    out = tmp_path / "learned.json"
    assert main(["track", "--reference", "sine", "--duration", "1", "--learning", "ilc",
                 "--iterations", "2", "--ilc-cutoff-hz", "8", "--learned-out", str(out),
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["learning"] == "ilc" and doc["ilc_cutoff_frequency"] == 8.0
    assert len(doc["iterations"]) == 2
    assert {"rms_error", "vaf_percent", "rms_error_true"} <= set(doc["iterations"][0])
    assert doc["vaf_percent"] == doc["iterations"][doc["ilc_best_trial"] - 1]["vaf_percent"]
    assert read_learned(out).learned.size == 10_000
    assert main(["track", "--reference", "sine", "--duration", "1", "--learned-in", str(out),
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["learned_in"] == str(out)
    # a file learned on another length is refused with one line
    assert main(["track", "--reference", "sine", "--duration", "2", "--learned-in",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "10000 samples" in err and len(err.splitlines()) == 1


def test_cli_gradient_law(capsys):
    assert main(["track", "--reference", "staircase", "--duration", "0.4", "--learning", "ilc",
                 "--iterations", "3", "--ilc-law", "gradient", "--ilc-hold-ms", "20",
                 "--ilc-gain-schedule", "harmonic", "--ilc-harmonic-from", "2",
                 "--ilc-cutoff-hz", "90", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ilc_law"] == "gradient" and doc["ilc_hold"] == pytest.approx(0.02)
    assert doc["ilc_harmonic_start"] == 2 and len(doc["iterations"]) == 3


@pytest.mark.parametrize("argv, needle", [
    (["--learning", "rl"], "--learning"),
    (["--learning", "ilc", "--ilc-gain", "3"], "--ilc-gain"),
    (["--learning", "ilc", "--ilc-cutoff-hz", "-1"], "--ilc-cutoff-hz"),
    (["--learned-out", "x.json"], "--learned-out"),
    (["--ilc-plot", "x.png"], "--ilc-plot"),
    (["--learning", "ilc", "--ilc-law", "lifted"], "--ilc-law"),
    (["--learning", "ilc", "--ilc-hold-ms", "5"], "--ilc-hold-ms"),
    (["--learning", "ilc", "--ilc-law", "gradient", "--ilc-hold-ms", "-1"], "--ilc-hold-ms"),
    (["--learning", "ilc", "--ilc-harmonic-from", "3"], "--ilc-harmonic-from"),
])
def test_cli_bad_learning_options(capsys, argv, needle):
    assert main(["track", "--reference", "sine", "--duration", "0.5", *argv]) == 2
    assert needle in capsys.readouterr().err


def test_cli_compare_with_ilc(capsys, tmp_path):
    assert main(["compare", "--reference", "sine", "--duration", "0.5", "--learning", "ilc",
                 "--iterations", "2", "--ilc-plot", str(tmp_path / "ilc.png"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (tmp_path / "ilc.png").stat().st_size > 0
    assert [r["controller"] for r in doc["rows"]] == ["pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"]
    for r in doc["rows"]:
        # two trials unless the first was already at the noise floor
        assert len(r["iterations"]) == 2 or r["ilc_stop_reason"] == "noise floor"
        assert r["ilc_trials"] == len(r["iterations"])


def test_plot_ilc(short_ilc):
    from piezostage.plotting import plot_ilc

    fig = plot_ilc(short_ilc[1])
    assert len(fig.axes) == 2


def test_learning_design_keeps_the_models_and_drops_kp(stage, design):
    assert ilc_learning_design(design, stage, feedback="design") is design
    d = ilc_learning_design(design, stage)
    assert d.pi.kp == 0.0 and d.pi.ki == design.pi.ki
    # nothing re-identified: the same models, shaper and structure
    for a, b in ((d.plant.num, design.plant.num), (d.plant.den, design.plant.den)):
        np.testing.assert_array_equal(np.ravel(a[0][0]), np.ravel(b[0][0]))
    assert d.hysteresis == design.hysteresis
    assert d.hysteresis_rest_state == design.hysteresis_rest_state
    assert d.shaper.info() == design.shaper.info()
    assert d.feedforward_structure == design.feedforward_structure
    # its loop (L's): unit gain at DC, and far less of the sensor noise passed above the
    # crossover: |T| at 1 kHz 4.5e-4 against the design PI's 0.027 (measured; T is the
    # noise's path to the position, T/P to the stack voltage)
    f = np.array([0.0, 1000.0])
    t_int, t_des = np.abs(d.zpetc_pi.loop_response(f)), np.abs(design.zpetc_pi.loop_response(f))
    assert t_int[0] == pytest.approx(1.0, abs=1e-9)
    assert t_int[1] < 0.05 * t_des[1]
    with pytest.raises(ParameterError, match="feedback"):
        learn_ilc(thesis_reference("sine", duration=0.5), "pi", design=design, stage=stage,
                  feedback="p-only")


def test_saturated_error_is_not_learned(stage, design):
    # 2 s of the 0-150 um sine, integral feedback: at the minimum (t = 1 s) the amplifier sits
    # at 0 V. The second trial's learned signal, recomputed independently from the first
    # trial's run with the error zeroed where the command is at 0 V and the stage above the
    # reference: Q[0] + L[Q[e_masked]]
    ref = thesis_reference("sine", duration=2.0)
    res = learn_ilc(ref, "pi+ff+zpetc", design=design, stage=stage, iterations=2, seed=3,
                    feedback="integral", stop_factor=1e-9 + 1.0)
    d = res.design
    first = track(ref, "pi+ff+zpetc", design=d, stage=stage, seed=ilc_trial_seed(3, 1))
    e = d.shaper.apply(ref.values) - first.y
    at_rail = (first.u_command <= stage.params.voltage_min) & (e < 0)
    assert 0.005 < at_rail.mean() < 0.2  # measured 4 %
    sos = scipy.signal.butter(2, 10.0 * 2 * stage.params.sample_time, output="sos")
    expect = d.zpetc_ff.apply(scipy.signal.sosfiltfilt(sos, np.where(at_rail, 0.0, e)))
    if res.best_trial == 2:
        # to 1e-11 m (the runs are the same to rounding: the C loop with a zero learned
        # table against none; the learned signal is ~0.5 um)
        np.testing.assert_allclose(res.learned, expect, rtol=0, atol=1e-11)
    # the unmasked update differs (it would push into the rail)
    unmasked = d.zpetc_ff.apply(scipy.signal.sosfiltfilt(sos, e))
    assert np.max(np.abs(unmasked - expect)) > 1e-7
    assert res.info()["ilc_feedback"] == "integral" and res.info()["ilc_mask_saturation"]


def test_zvd_shaper_caps_the_staircase_vaf(design, stage):
    # the design's ZVD shaper (identified 132 Hz, damping 0.086) on the thesis staircase:
    # a stage following the shaped reference exactly, seen through the 0.5 um sensor noise,
    # scores VAF = 1 - (var(r - S r) + sigma^2) / var(r): 99.948 % (measured), below the
    # issue's 99.95 % before any tracking error. The ZV shaper does worse (99.936 %).
    # The zero-phase ZV shaper (shaper_phase="zero") leaves room: 99.957 %.
    r = thesis_reference("staircase").values
    e = r - design.shaper.apply(r)
    cap = 100.0 * (1.0 - (np.var(e) + stage.params.noise_rms**2) / np.var(r))
    assert 99.94 < cap < 99.95
    zero = input_shaper("zv", 2 * np.pi * design.shaper.frequency, design.shaper.damping,
                        phase="zero")
    e = r - zero.apply(r)
    assert 100.0 * (1.0 - (np.var(e) + stage.params.noise_rms**2) / np.var(r)) > 99.955


def test_harmonic_gain_schedule(stage, design):
    # the third trial's learned signal recomputed independently: l_2 = L Q e_1 (gain / 1),
    # l_3 = Q l_2 + (gain / 2) L Q e_2 (PI alone: r_d = r, L = the PI loop's ZPETC)
    ref = thesis_reference("sine", duration=1.0)
    res = learn_ilc(ref, "pi", design=design, stage=stage, iterations=3, seed=7,
                    gain_schedule="harmonic", stop_factor=1e6, mask_saturation=False)
    # no stop at the noise floor with the harmonic gain (stop_factor 1e6 stops at trial 1)
    assert res.stop_reason == "iterations" and len(res.iterations) == 3
    assert res.info()["ilc_gain_schedule"] == "harmonic"
    sos = scipy.signal.butter(2, 10.0 * 2 * stage.params.sample_time, output="sos")
    r = ref.values
    y1 = track(ref, "pi", design=design, stage=stage, seed=ilc_trial_seed(7, 1)).y
    l2 = design.zpetc_pi.apply(scipy.signal.sosfiltfilt(sos, r - y1))
    y2 = track(ref, "pi", design=design, stage=stage, seed=ilc_trial_seed(7, 2), learned=l2).y
    l3 = scipy.signal.sosfiltfilt(sos, l2) + 0.5 * design.zpetc_pi.apply(
        scipy.signal.sosfiltfilt(sos, r - y2))
    its = res.iterations
    # the same runs to rounding (the C loop with a zero table against none): 1e-12 m of RMS
    assert its[1].learned_rms == pytest.approx(np.sqrt(np.mean(l2**2)), abs=1e-12)
    assert its[2].learned_rms == pytest.approx(np.sqrt(np.mean(l3**2)), abs=1e-12)
    # the constant gain's third update differs (gain 1 on e_2)
    l3c = scipy.signal.sosfiltfilt(sos, l2) + design.zpetc_pi.apply(
        scipy.signal.sosfiltfilt(sos, r - y2))
    assert abs(np.sqrt(np.mean(l3c**2)) - its[2].learned_rms) > 1e-9
    with pytest.raises(ParameterError, match="gain_schedule"):
        learn_ilc(ref, "pi", design=design, stage=stage, gain_schedule="1/j")


def test_adjoint_is_the_lifted_transpose(design):
    # ilc_adjoint against the lifted matrix: G's impulse response h (lfilter of a unit
    # impulse) in a lower-triangular Toeplitz matrix T, so G x = T x from rest and G^T = T^T;
    # and the defining identity <G x, y> = <x, G^T y>. Rounding only: the recursion through
    # the lightly damped poles against the Toeplitz sums differs by 1e-11 of the largest value
    z = design.zpetc_ff
    n = 600
    imp = np.zeros(n)
    imp[0] = 1.0
    h = scipy.signal.lfilter(z.loop_num, z.loop_den, imp)
    t = scipy.linalg.toeplitz(h, np.zeros(n))
    rng = np.random.default_rng(3)
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    np.testing.assert_allclose(scipy.signal.lfilter(z.loop_num, z.loop_den, x), t @ x,
                               rtol=0, atol=1e-10 * np.abs(t @ x).max())
    gty = ilc_adjoint(z.loop_num, z.loop_den, y)
    np.testing.assert_allclose(gty, t.T @ y, rtol=0, atol=1e-10 * np.abs(t.T @ y).max())
    gx = scipy.signal.lfilter(z.loop_num, z.loop_den, x)
    assert float(gx @ y) == pytest.approx(float(x @ gty), rel=1e-9)


def test_gradient_law_update(stage, design):
    # the gradient law's updates recomputed independently with the lifted matrix of the
    # identified closed loop (pi+ff+zpetc: the ZPETC's loop, r_d the shaped reference):
    # l_2 = step hold T^T Q[e_1], l_3 = l_2 + step hold T^T Q[e_2], l_4 = l_3 + step (2/3)
    # hold T^T Q[e_3] (harmonic from trial 2: full gain after trials 1 and 2, gain * 2 / j
    # after trial j > 2), step = gain / max|G|^2 on a 20001-point grid, the hold 0 over 20
    # ms before each reference step less the shaper's advance
    ref = thesis_reference("staircase", duration=0.25)
    r = ref.values
    n = r.size
    kw = dict(design=design, stage=stage, seed=5, iterations=4, law="gradient", hold=0.02,
              gain=0.8, gain_schedule="harmonic", harmonic_start=2, cutoff_frequency=120.0,
              mask_saturation=False, check_stroke=False)
    res = learn_ilc(ref, "pi+ff+zpetc", **kw)
    assert res.info()["ilc_law"] == "gradient" and res.hold == 0.02
    z = design.zpetc_ff
    imp = np.zeros(n)
    imp[0] = 1.0
    t = scipy.linalg.toeplitz(scipy.signal.lfilter(z.loop_num, z.loop_den, imp), np.zeros(n))
    _, hf = scipy.signal.freqz(z.loop_num, z.loop_den, worN=np.linspace(0, 5000, 20001), fs=1e4)
    step = 0.8 / np.max(np.abs(hf)) ** 2
    keep = np.ones(n)
    lead = design.shaper.advance_steps
    for k in np.flatnonzero(np.diff(r)) + 1:
        keep[max(k - lead - 200, 0):k - lead] = 0.0
    assert keep.sum() < n  # the record has a step
    sos = scipy.signal.butter(2, 120.0 * 2 * stage.params.sample_time, output="sos")
    r_d = design.shaper.apply(r)
    y1 = track(ref, "pi+ff+zpetc", design=design, stage=stage, check_stroke=False,
               seed=ilc_trial_seed(5, 1)).y
    l2 = step * keep * (t.T @ scipy.signal.sosfiltfilt(sos, r_d - y1))
    y2 = track(ref, "pi+ff+zpetc", design=design, stage=stage, check_stroke=False,
               seed=ilc_trial_seed(5, 2), learned=l2).y
    l3 = l2 + step * 1.0 * keep * (t.T @ scipy.signal.sosfiltfilt(sos, r_d - y2))
    y3 = track(ref, "pi+ff+zpetc", design=design, stage=stage, check_stroke=False,
               seed=ilc_trial_seed(5, 3), learned=l3).y
    l4 = l3 + step * (2.0 / 3.0) * keep * (t.T @ scipy.signal.sosfiltfilt(sos, r_d - y3))
    its = res.iterations
    # the same runs to rounding (1e-12 m of RMS, as the harmonic test above)
    assert its[1].learned_rms == pytest.approx(np.sqrt(np.mean(l2**2)), abs=1e-12)
    assert its[2].learned_rms == pytest.approx(np.sqrt(np.mean(l3**2)), abs=1e-12)
    assert its[3].learned_rms == pytest.approx(np.sqrt(np.mean(l4**2)), abs=1e-12)
    # nothing learned in the hold
    assert np.all(res.learned[keep == 0.0] == 0.0)
    # a smooth reference has no steps (the overshoot metric's jumps): the hold changes nothing
    sine = thesis_reference("sine", duration=0.3)
    kw_s = dict(design=design, stage=stage, seed=5, iterations=2, law="gradient")
    with_hold = learn_ilc(sine, "pi+ff+zpetc", hold=0.02, **kw_s).iterations[1].learned_rms
    assert with_hold == learn_ilc(sine, "pi+ff+zpetc", **kw_s).iterations[1].learned_rms
    assert with_hold > 0.0
    for bad, match in ((dict(law="lifted"), "law"), (dict(hold=-0.01), "hold"),
                       (dict(law="inverse", hold=0.01), "hold"),
                       (dict(harmonic_start=3), "harmonic_start")):
        with pytest.raises(ParameterError, match=match):
            learn_ilc(ref, "pi", design=design, stage=stage, **bad)


def test_final_run_is_its_trial_rerun_with_every_figure(stage, design):
    # the trials are scored without the ringing figure, the best one's measured at the end:
    # the final run is the best trial run again with its learned signal and seed, every
    # figure equal (ringing included), its signals too
    ref = thesis_reference("staircase").values[:30_000]
    res = learn_ilc(ref, "pi+ff", design=design, stage=stage, iterations=2, seed=3)
    again = track(ref, "pi+ff", design=design, stage=stage, seed=res.final.seed,
                  learned=res.learned)
    assert np.isfinite(again.metrics.ringing_percent)
    assert res.final.metrics == again.metrics
    for name in ("r", "r_loop", "u", "y", "y_true", "u_command", "u_ff", "t"):
        np.testing.assert_array_equal(getattr(res.final, name), getattr(again, name))
    unscored = track(ref, "pi+ff", design=design, stage=stage, seed=res.final.seed,
                     learned=res.learned, ringing=False).metrics
    assert np.isnan(unscored.ringing_percent)
    assert unscored.__dict__ | {"ringing_percent": again.metrics.ringing_percent} == \
        again.metrics.__dict__

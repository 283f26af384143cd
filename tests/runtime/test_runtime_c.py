"""The C controller runtime piezoctl: warning-free builds, sanitizers, the exported vectors
replayed through the library and through a separately compiled C main, every init refusal,
re-entrancy, and the C step against the offline Python pipeline (a second derivation)."""

import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from piezostage.control import thesis_reference, track
from piezostage.hysteresis import invert_bouc_wen
from piezostage.runtime import (
    CFLAGS,
    CONSTANTS,
    Controller,
    c_sources,
    compile_c,
    controller_params,
    ffi,
    lib,
    strerror,
)

from .conftest import compilers

_MAIN = Path(__file__).parent / "c" / "replay_main.c"
# replayed commands must match to 1e-9 V (the bound); the same arithmetic in the same
# order gives 0 on one machine, the bound leaves room for another compiler's libm
_REPLAY_TOL = 1e-9


def _vectors(d):
    data = np.loadtxt(d / "vectors.csv", delimiter=",", skiprows=1)
    return data[:, 0], data[:, 1], data[:, 2]


@pytest.mark.parametrize("cc", compilers())
def test_runtime_builds_warning_free(cc, tmp_path):
    h, c = c_sources()
    compile_c([c], tmp_path / "piezoctl.o", cc=cc, flags=["-c"], include_dirs=[h.parent],
              libs=())
    assert "-Werror" in CFLAGS and "-std=c99" in CFLAGS and "-Wpedantic" in CFLAGS


@pytest.mark.parametrize("cc", compilers())
def test_inline_expm1_is_faithful(cc, tmp_path):
    # the inverse's own expm1 (a Taylor polynomial for |x| <= 0.28, libm's beyond) against
    # expm1l, long double (64-bit significand: its error is ~1e-3 of a double ulp), on 2e6
    # points of [-0.32, 0.32] and at the branch's ends. The bound is faithful rounding
    # (< 1 ulp: the truncation is 2e-18 of the result, the evaluation's rounding ~0.25 ulp plus
    # the last addition's 0.5; 0.76 measured, as glibc's expm1)
    h, _ = c_sources()
    exe = compile_c([Path(__file__).parent / "c" / "expm1_main.c"], tmp_path / "em", cc=cc,
                    include_dirs=[h.parent])
    worst, n = subprocess.run([str(exe)], capture_output=True, text=True, check=True,
                              timeout=60).stdout.split()
    assert int(n) > 2_000_000
    assert float(worst) < 1.0


def test_vectors_cover_corners_and_saturation(export_dir, stage):
    r, _, u = _vectors(export_dir)
    assert r.size >= 20_000
    p = stage.params
    assert np.sum(u >= p.voltage_max) > 100 and np.sum(u <= p.voltage_min) > 100
    jumps = np.flatnonzero(np.abs(np.diff(r)) > 10e-6)  # sharp corners: steps of >= 30 um
    assert jumps.size >= 5


def test_vectors_replay_through_the_library(export_dir, rt_design):
    r, y, u = _vectors(export_dir)
    ctl = Controller(controller_params(rt_design, "pi+ff+zpetc"))
    first = ctl.run(r, y)
    assert np.max(np.abs(first - u)) <= _REPLAY_TOL
    ctl.reset()  # reset gives the state after init back: the same run again, bit for bit
    np.testing.assert_array_equal(ctl.run(r, y), first)


@pytest.mark.parametrize("cc", compilers())
def test_vectors_replay_through_a_c_main_with_sanitizers(cc, export_dir, tmp_path):
    # the exported directory compiled with one's own main (as README.txt says), under
    # AddressSanitizer and UndefinedBehaviorSanitizer (any report aborts: -fno-sanitize-recover)
    sources = [_MAIN, export_dir / "piezoctl.c", export_dir / "piezoctl_params.c"]
    exe = compile_c(sources, tmp_path / "replay", cc=cc, include_dirs=[export_dir],
                    flags=["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"])
    proc = subprocess.run([str(exe), str(export_dir / "vectors.csv")], capture_output=True,
                          text=True, check=False, timeout=60,
                          env={"ASAN_OPTIONS": "detect_leaks=1", "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no sanitizer report
    fields = proc.stdout.split()
    assert int(fields[1]) >= 20_000
    assert float(fields[5]) <= _REPLAY_TOL


def _base(design, controller="pi+ff+zpetc"):
    return controller_params(design, controller)


def _code(name):
    return CONSTANTS[name]


_REFUSALS = {
    "nan kp": (lambda s: setattr(s, "kp", float("nan")), "PIEZOCTL_E_NONFINITE"),
    "inf zpetc coefficient": (lambda s: s.zpetc_num.__setitem__(2, float("inf")),
                              "PIEZOCTL_E_NONFINITE"),
    "nan shaper tap": (lambda s: s.shaper_taps.__setitem__(0, float("nan")),
                       "PIEZOCTL_E_NONFINITE"),
    "nan Bouc-Wen beta": (lambda s: setattr(s, "bw_beta", float("nan")), "PIEZOCTL_E_NONFINITE"),
    "limits in the wrong order": (lambda s: (setattr(s, "u_min", 150.0),
                                             setattr(s, "u_max", 0.0)), "PIEZOCTL_E_LIMITS"),
    "equal limits": (lambda s: setattr(s, "u_max", s.u_min), "PIEZOCTL_E_LIMITS"),
    "zero sample time": (lambda s: setattr(s, "sample_time", 0.0), "PIEZOCTL_E_SAMPLE_TIME"),
    "negative kp": (lambda s: setattr(s, "kp", -1.0), "PIEZOCTL_E_GAIN"),
    "unknown anti-windup": (lambda s: setattr(s, "anti_windup", 7), "PIEZOCTL_E_ANTI_WINDUP"),
    "back-calculation gain > 1": (lambda s: setattr(s, "aw_gain", 2.0), "PIEZOCTL_E_ANTI_WINDUP"),
    "three notches": (lambda s: setattr(s, "n_notches", 3), "PIEZOCTL_E_NOTCH_COUNT"),
    "unstable notch": (lambda s: (setattr(s, "n_notches", 1), s.notch_b[0].__setitem__(0, 1.0),
                                  s.notch_a[0].__setitem__(0, -1.9),
                                  s.notch_a[0].__setitem__(1, 1.05)),
                       "PIEZOCTL_E_NOTCH_UNSTABLE"),
    "shaper taps not summing to 1": (lambda s: s.shaper_taps.__setitem__(0, 0.5),
                                     "PIEZOCTL_E_SHAPER"),
    "shaper advance beyond its taps": (lambda s: setattr(s, "shaper_advance", s.n_shaper_taps),
                                       "PIEZOCTL_E_SHAPER"),
    "zpetc den[0] != 1": (lambda s: s.zpetc_den.__setitem__(0, 2.0), "PIEZOCTL_E_ZPETC"),
    "unstable zpetc": (lambda s: (setattr(s, "n_zpetc_den", 2),
                                  s.zpetc_den.__setitem__(1, -1.01)),
                       "PIEZOCTL_E_ZPETC_UNSTABLE"),
    "preview longer than the buffer": (
        lambda s: setattr(s, "zpetc_preview", CONSTANTS["PIEZOCTL_MAX_PREVIEW"]),
        "PIEZOCTL_E_PREVIEW"),
    "unknown feedforward": (lambda s: setattr(s, "feedforward", 5), "PIEZOCTL_E_FEEDFORWARD"),
    "negative alpha": (lambda s: setattr(s, "bw_alpha", -0.1), "PIEZOCTL_E_BOUC_WEN"),
    "unphysical loop": (lambda s: setattr(s, "bw_alpha", 1.2), "PIEZOCTL_E_BOUC_WEN"),
    "Prandtl-Ishlinskii without terms": (
        lambda s: setattr(s, "inverse_kind", 1), "PIEZOCTL_E_PRANDTL_ISHLINSKII"),
    "learned length without a table": (lambda s: setattr(s, "n_learned", 10),
                                       "PIEZOCTL_E_LEARNED"),
}


@pytest.mark.parametrize("case", sorted(_REFUSALS))
def test_init_refuses_bad_parameters(case, rt_design):
    change, code = _REFUSALS[case]
    p = _base(rt_design)
    change(p.struct)
    c = ffi.new("piezoctl_t *")
    assert lib().piezoctl_init(c, p.struct) == _code(code)
    with pytest.raises(ValueError, match="controller parameters"):
        Controller(p)


def test_every_error_code_is_explained():
    texts = [strerror(i) for i in range(CONSTANTS["PIEZOCTL_N_ERRORS"])]
    assert texts[0] == "success"
    assert len(set(texts)) == len(texts)  # one distinct explanation per code
    assert strerror(-1) == strerror(999) == "unknown piezoctl error code"
    assert lib().piezoctl_init(ffi.NULL, ffi.NULL) == _code("PIEZOCTL_E_NULL")
    assert lib().piezoctl_preview(ffi.NULL) == -1


def test_nan_in_learned_table_is_refused(rt_design):
    with pytest.raises(ValueError, match="learned"):
        controller_params(rt_design, "pi", learned=np.array([0.0, np.nan]))
    p = controller_params(rt_design, "pi", learned=np.zeros(4))
    p.learned[1] = np.inf  # the table the struct points to
    assert lib().piezoctl_check(p.struct) == _code("PIEZOCTL_E_NONFINITE")


def test_interleaved_controllers_equal_each_alone(rt_design, stage):
    # two controllers of different architectures in one process, stepped alternately, give
    # what each gives alone: no shared state (no globals)
    res = track(thesis_reference("staircase", duration=0.9), "pi+ff+zpetc", design=rt_design,
                stage=stage, seed=2)
    n = 3000
    y = res.y[:n]
    pa, pb = _base(rt_design, "pi+ff+zpetc"), _base(rt_design, "pi+zpetc")
    ra = res.r[np.minimum(np.arange(n) + pa.preview, res.r.size - 1)]
    rb = res.r[np.minimum(np.arange(n) + pb.preview, res.r.size - 1)]
    alone_a, alone_b = Controller(pa).run(ra, y), Controller(pb).run(rb, y)
    a, b = Controller(pa), Controller(pb)
    inter_a = np.empty(n)
    inter_b = np.empty(n)
    for k in range(n):
        inter_a[k] = a.step(ra[k], y[k])
        inter_b[k] = b.step(rb[k], y[k])
    np.testing.assert_array_equal(inter_a, alone_a)
    np.testing.assert_array_equal(inter_b, alone_b)
    assert not np.array_equal(alone_a, alone_b)


def _reference_without_end_effects(n=6000):
    # constant over the first and last 0.1 s (longer than shaper + ZPETC preview, 34 samples,
    # and the shaper's 77 taps): the offline and the causal filters then see the same history
    t = np.arange(n) * 1e-4
    r = 40e-6 + 30e-6 * np.sin(2 * np.pi * 3.0 * (t - 0.1)) * ((t > 0.1) & (t < 0.5))
    r += 20e-6 * ((t > 0.25) & (t < 0.35))  # a sharp corner too
    return r


def test_c_reference_path_equals_the_offline_filters(rt_design):
    # second derivation: the offline pipeline track() used before the runtime (whole-array
    # InputShaper.apply, then ZPETC.apply through scipy.signal.lfilter) against the runtime's
    # causal per-sample shaper ring and direct-form-I ZPETC, fed r[k + P]
    r = _reference_without_end_effects()
    p = _base(rt_design, "pi+ff+zpetc")
    offline = rt_design.zpetc_ff.apply(rt_design.shaper.apply(r))
    ctl = Controller(p)
    n, P = r.size, p.preview
    r_loop = np.empty(n)
    for k in range(n):
        ctl.step(r[min(k + P, n - 1)], r[k])
        r_loop[k] = ctl.signals()["r_loop"]
    # round-off of two filter forms: the ZPETC's poles sit near z = 1 (its denominator sums to
    # 5e-5), which amplifies round-off about 1e5 times; 5e-14 m is 1.2e-9 of the 40 um signal
    # (measured 1.1e-14 m with the identified design, at the start)
    np.testing.assert_allclose(r_loop, offline, rtol=0, atol=5e-14)


def test_c_parallel_feedforward_equals_the_offline_inverse(rt_design, stage):
    # the parallel inverse's voltage (its own model state following its own output) against
    # the whole-array numba inverse invert_bouc_wen of the same targets, on the controller's
    # forward model (integration="exact": the exact branch solution the runtime uses)
    import dataclasses

    d = dataclasses.replace(rt_design, feedforward_structure="parallel", shaper=None)
    r = _reference_without_end_effects()
    p = _base(d, "pi+ff")
    ctl = Controller(p)
    u_ff = np.empty(r.size)
    for k in range(r.size):
        ctl.step(r[k], r[k])
        u_ff[k] = ctl.signals()["u_ff"]
    bw, pp = d.hysteresis, stage.params
    x_ff = r * d.feedforward_scale + bw.d * pp.voltage_min - d.hysteresis_rest_state
    ref = invert_bouc_wen(x_ff, bw, h0=d.hysteresis_rest_state, u0=pp.voltage_min,
                          play=d.hysteresis_play, u_min=pp.voltage_min, u_max=pp.voltage_max,
                          integration="exact")
    # the same Halley solve in two languages: round-off (1e-12 of the Newton's stop, on 150 V)
    np.testing.assert_allclose(u_ff, ref, rtol=0, atol=1e-9)


def test_c_pi_and_notch_equal_their_transfer_functions(rt_design):
    # in its linear range (limits far away, no anti-windup) the PI followed by a notch is
    # N(z) C(z) on the error: scipy.signal.lfilter of the polynomials
    import dataclasses

    from piezostage.control import LoopSettings, notch

    nt = notch(132.0, damping=0.7, depth=0.12)
    st = LoopSettings(pi=rt_design.settings.pi, anti_windup="none", notches=(nt,),
                      u_min=-1e6, u_max=1e6)
    d = dataclasses.replace(rt_design, settings=st)
    rng = np.random.default_rng(5)
    y = 1e-6 * rng.standard_normal(4000)
    r = np.full(4000, 2e-6)
    u = Controller(_base(d, "pi")).run(r, y)
    pi = st.pi
    ref = scipy.signal.lfilter(np.convolve(pi.num, nt.b), np.convolve(pi.den, nt.a), r - y)
    # the integrator's pole at z = 1 accumulates each form's round-off over the 4000 samples
    # (measured 4e-9 V); 2e-8 V is 4e-10 of the 50 V command
    np.testing.assert_allclose(u, ref, rtol=0, atol=2e-8)


def test_learned_table_is_added_to_the_loop_reference(rt_design, stage):
    # contract A: learned[k] enters r_loop after the shaper and the ZPETC
    ref = thesis_reference("staircase", duration=0.9)
    rng = np.random.default_rng(3)
    learned = 1e-7 * rng.standard_normal(ref.values.size)
    a = track(ref, "pi+ff+zpetc", design=rt_design, stage=stage, seed=4)
    b = track(ref, "pi+ff+zpetc", design=rt_design, stage=stage, seed=4, learned=learned)
    np.testing.assert_allclose(b.r_loop - a.r_loop, learned, rtol=0, atol=1e-18)
    assert not np.array_equal(a.u, b.u)
    with pytest.raises(ValueError, match="learned"):
        track(ref, "pi", design=rt_design, stage=stage, learned=learned[:-1])


def _pi_inverse_numpy(x, inv):
    # independent evaluation of contract B's generic inverse: weighted one-sided dead zones,
    # then weighted play operators from their initial outputs (numpy, per sample)
    rs, ws = np.asarray(inv.deadzone_thresholds), np.asarray(inv.deadzone_weights)
    rp, wp = np.asarray(inv.play_thresholds), np.asarray(inv.play_weights)
    state = np.array(inv.play_initial, dtype=float)
    out = np.empty(x.size)
    for k, xk in enumerate(x - inv.x_offset):
        dz = np.where(rs >= 0, np.maximum(xk - rs, 0.0), np.minimum(xk - rs, 0.0))
        z = float(np.dot(ws, dz))
        state = np.maximum(z - rp, np.minimum(z + rp, state))
        out[k] = inv.u_offset + float(np.dot(wp, state))
    return out


def test_c_prandtl_ishlinskii_inverse_equals_a_numpy_evaluation(rt_design):
    import dataclasses
    from types import SimpleNamespace

    rng = np.random.default_rng(11)
    inv = SimpleNamespace(  # 8 plays, 5 dead zones (thresholds of both signs), offsets
        play_thresholds=np.linspace(0.0, 60e-6, 8), play_weights=rng.uniform(0.2, 1.0, 8) * 1e6,
        play_initial=np.zeros(8), deadzone_thresholds=np.array([-20e-6, 0.0, 10e-6, 30e-6,
                                                                 60e-6]),
        deadzone_weights=np.array([0.3, 1.0, 0.2, 0.15, 0.1]), u_offset=2.0, x_offset=5e-6)
    d = dataclasses.replace(rt_design, feedforward_structure="parallel", shaper=None)
    p = controller_params(d, "pi+ff", inverse=inv)
    t = np.arange(8000) * 1e-4
    x = 60e-6 + 50e-6 * np.sin(2 * np.pi * 2 * t) * np.cos(2 * np.pi * 0.7 * t)  # minor loops
    ctl = Controller(p)
    u_ff = np.empty(x.size)
    for k in range(x.size):
        ctl.step(x[k], x[k])
        u_ff[k] = ctl.signals()["u_ff"]
    # sums of 13 terms of ~100 V in another order: round-off of 1e-13 V
    np.testing.assert_allclose(u_ff, _pi_inverse_numpy(x, inv), rtol=0, atol=1e-10)
    assert np.ptp(u_ff) > 10.0  # the inverse did something



def test_c_prandtl_ishlinskii_target_is_held_to_its_range(rt_design):
    # the target is held to what the model reaches between the voltage limits: the C inverse
    # of x equals the numpy evaluation of np.clip(x, lo, hi), and lo > hi is refused
    import dataclasses
    from types import SimpleNamespace

    inv = SimpleNamespace(play_thresholds=np.array([0.0, 20e-6]), play_weights=np.array([8e5, 3e5]),
                          play_initial=np.zeros(2), deadzone_thresholds=np.array([0.0]),
                          deadzone_weights=np.array([1.0]), u_offset=0.0, x_offset=0.0)
    d = dataclasses.replace(rt_design, feedforward_structure="parallel", shaper=None)
    p = controller_params(d, "pi+ff", inverse=inv)
    lo, hi = 10e-6, 90e-6
    p.struct.pi_x_min, p.struct.pi_x_max = lo, hi
    x = 50e-6 + 60e-6 * np.sin(2 * np.pi * np.arange(4000) / 2000)  # beyond both ends
    ctl = Controller(p)
    u_ff = np.empty(x.size)
    for k in range(x.size):
        ctl.step(x[k], x[k])
        u_ff[k] = ctl.signals()["u_ff"]
    np.testing.assert_allclose(u_ff, _pi_inverse_numpy(np.clip(x, lo, hi), inv), rtol=0,
                               atol=1e-10)  # round-off of sums of ~100 V terms
    p.struct.pi_x_min, p.struct.pi_x_max = hi, lo
    c = ffi.new("piezoctl_t *")
    assert lib().piezoctl_init(c, p.struct) == _code("PIEZOCTL_E_LIMITS")

def test_compile_errors_are_reported(tmp_path):
    bad = tmp_path / "bad.c"
    bad.write_text("int main(void) { int unused; return 0; }\n")  # -Wall -Werror: an error
    with pytest.raises(RuntimeError, match="unused"):
        compile_c([bad], tmp_path / "bad")
    assert not (tmp_path / "bad").exists()
    with pytest.raises(ValueError, match="C compiler"):
        compile_c([bad], tmp_path / "bad", cc="no-such-compiler-piezostage")

"""Signals: shapes, parameters and errors."""

import itertools

import numpy as np
import pytest

from piezostage import ParameterError, signals


def test_log_chirp_instantaneous_frequency():
    s = signals.log_chirp(f0=1.0, f1=100.0, duration=20.0, amplitude=1.0, offset=0.0,
                          sample_time=1e-4)
    x = s.values
    # instantaneous frequency f0 (f1/f0)^(t/T): count zero crossings in a window around t
    crossings = np.flatnonzero(np.diff(np.signbit(x)))
    tc = s.t[crossings]
    T = s.t[-1]
    for t_mid in (5.0, 10.0, 15.0):
        sel = (tc > t_mid - 0.25) & (tc < t_mid + 0.25)
        f_est = (sel.sum() - 1) / 2 / (tc[sel][-1] - tc[sel][0])
        assert f_est == pytest.approx(1.0 * 100.0 ** (t_mid / T), rel=0.03)
    assert np.max(x) <= 1.0 and np.min(x) >= -1.0
    assert abs(x[0]) < 1e-9  # starts at the offset


def test_triangle_shape():
    s = signals.triangle(amplitude=75.0, offset=75.0, duration=4.0, cycles=2, sample_time=1e-3)
    assert s.values[0] == pytest.approx(0.0)
    assert s.values.max() == pytest.approx(150.0, abs=1e-9)
    slopes = np.unique(np.round(np.diff(s.values) / 1e-3, 6))
    assert set(slopes) == {-150.0, 150.0}  # 150 V per second up and down


def test_staircase_levels_and_duration():
    s = signals.staircase(amplitude=120e-6, steps=4, dwell=1.0, sample_time=1e-3)
    assert len(s) == 9000
    levels = s.values[::1000]
    np.testing.assert_allclose(levels, np.array([0, 30, 60, 90, 120, 90, 60, 30, 0]) * 1e-6)


def test_sine_and_step():
    s = signals.sine(frequency=1.0, amplitude=75e-6, offset=75e-6, duration=2.0)
    assert s.values[0] == pytest.approx(0.0, abs=1e-15)
    assert s.values[5000] == pytest.approx(150e-6)
    st = signals.step(amplitude=120.0, step_time=0.1, duration=1.0)
    assert st.values[999] == 0.0 and st.values[1000] == 120.0


def test_multisine_lines_in_band_and_seeded():
    a = signals.multisine(f0=2.0, f1=50.0, duration=2.0, amplitude=10.0, offset=0.0, seed=1)
    b = signals.multisine(f0=2.0, f1=50.0, duration=2.0, amplitude=10.0, offset=0.0, seed=1)
    c = signals.multisine(f0=2.0, f1=50.0, duration=2.0, amplitude=10.0, offset=0.0, seed=2)
    np.testing.assert_array_equal(a.values, b.values)
    assert np.any(a.values != c.values)
    assert np.max(np.abs(a.values)) == pytest.approx(10.0)
    spec = np.abs(np.fft.rfft(a.values))
    f = np.fft.rfftfreq(len(a), a.sample_time)
    excited = f[spec > 1e-6 * spec.max()]
    assert excited.min() >= 2.0 and excited.max() <= 50.0


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: signals.log_chirp(duration=-1.0), "duration"),
        (lambda: signals.log_chirp(f1=6000.0), "f1"),
        (lambda: signals.log_chirp(f0=200.0, f1=150.0), "f0"),
        (lambda: signals.triangle(cycles=0), "cycles"),
        (lambda: signals.staircase(steps=0), "steps"),
        (lambda: signals.sine(frequency=0.0), "frequency"),
        (lambda: signals.step(step_time=5.0, duration=1.0), "step_time"),
        (lambda: signals.multisine(periods=3, duration=1.0), "periods"),
    ],
)
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ParameterError, match=rf"^{name} = "):
        call()


def test_log_chirp_equals_scipy_chirp():
    """The in-place evaluation is scipy.signal.chirp's logarithmic chirp (the reference)."""
    import scipy.signal

    from piezostage.signals import log_chirp

    sig = log_chirp(f0=2.0, f1=120.0, duration=3.0, amplitude=40.0, offset=70.0)
    ref = 70.0 + 40.0 * scipy.signal.chirp(sig.t, f0=2.0, t1=sig.t[-1], f1=120.0,
                                           method="logarithmic", phi=-90.0)
    # both evaluate the same phase in float64: equal to a few ulp of the 2 pi f0 T phase scale
    np.testing.assert_allclose(sig.values, ref, rtol=0, atol=1e-9)


def test_log_chirp_blocks_are_the_whole_records_samples():
    # LogChirp.fill is elementwise: any split gives log_chirp's samples bit for bit (the
    # simulate command makes the chirp chunk by chunk; its files must not depend on that)
    kw = dict(f0=2.0, f1=700.0, duration=3.3, amplitude=3.0, offset=1.0, sample_time=1e-5)
    whole = signals.log_chirp(**kw)
    c = signals.LogChirp(**kw)
    assert c.samples == len(whole) and c.info == whole.info
    np.testing.assert_array_equal(c.times(), whole.t)
    cuts = [0, 1, 7, 80_000, 80_001, 250_000, c.samples]
    for t in (None, c.times()):
        out = np.full(c.samples, np.nan)
        for k0, k1 in itertools.pairwise(cuts):
            c.fill(k0, k1, out[k0:k1], t=t)
        np.testing.assert_array_equal(out, whole.values)
    lo, hi = c.bounds
    # the sweep reaches both extremes to within the sampling: amplitude (1 - cos(pi f1 Ts))
    tol = 3.0 * (1 - np.cos(np.pi * 700.0 * 1e-5))
    assert whole.values.min() == pytest.approx(lo, abs=tol)
    assert whole.values.max() == pytest.approx(hi, abs=tol)


def test_log_chirp_fill_bad_block():
    c = signals.LogChirp(duration=1.0)
    with pytest.raises(ParameterError, match="k0:k1"):
        c.fill(0, 10, np.empty(9))
    with pytest.raises(ParameterError, match="k0:k1"):
        c.fill(0, c.samples + 1, np.empty(c.samples + 1))
    with pytest.raises(ParameterError, match="duration"):
        signals.LogChirp(duration=-1.0)


@pytest.mark.parametrize("duration", [0.5, 26.2143, 26.2144, 30.00017])
def test_sine_is_the_expression_bit_for_bit(duration):
    # sine() computes offset - amplitude cos(2 pi f t) in place, a long record in two halves
    # (one in a helper thread, from 2**18 samples): the same elementwise operations, so the
    # same bits as the plain expression, around the split's threshold and at odd lengths
    s = signals.sine(frequency=1.3, amplitude=75e-6, offset=80e-6, duration=duration)
    assert s.sample_time == 1e-4  # read from the grid, before the time axis is made
    t = np.arange(round(duration / 1e-4)) * 1e-4  # the time axis, made independently
    want = 80e-6 - 75e-6 * np.cos(2 * np.pi * 1.3 * t)
    np.testing.assert_array_equal(s.values.view(np.int64), want.view(np.int64))
    np.testing.assert_array_equal(s.t.view(np.int64), t.view(np.int64))
    assert s.sample_time == 1e-4 and len(s) == t.size


def test_uniform_grid_is_checked():
    from piezostage.signals import Signal, UniformGrid

    np.testing.assert_array_equal(UniformGrid(3, 0.5)(), [0.0, 0.5, 1.0])
    for n in (2.5, -3, True):
        with pytest.raises(ParameterError, match="n ="):
            UniformGrid(n, 1e-4)
    with pytest.raises(ParameterError, match="sample_time"):
        UniformGrid(3, 0.0)
    with pytest.raises(ParameterError, match="as many as values"):
        Signal(UniformGrid(5, 1e-4), np.zeros(3), "x")


@pytest.mark.parametrize("name", ["sine", "staircase"])
def test_thesis_reference_keeps_its_time_axis_unmade(name):
    # a run without --out reads only the values: the time axis (8 bytes per sample) stays a
    # grid until read, and then reads as the sample times
    from piezostage._frozen import DeferredArray
    from piezostage.data import thesis_reference
    from piezostage.signals import UniformGrid

    sig = thesis_reference(name, duration=9.0)
    grid = DeferredArray.stored(sig, "t")
    if name == "sine":
        assert isinstance(grid, UniformGrid) and grid.n == 90_000
    np.testing.assert_array_equal(sig.t, np.arange(90_000) * 1e-4)
    assert sig.unit == "m"

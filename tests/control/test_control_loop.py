"""The compiled closed loop: linear behaviour against the discrete closed-loop transfer
function, determinism, saturation without windup."""

import dataclasses
from types import SimpleNamespace

import control as ct
import numpy as np
import pytest
import scipy.signal

from piezostage._errors import ParameterError
from piezostage.control import (
    LoopSettings,
    closed_loop,
    discretize_pi,
    notch,
    run_closed_loop,
    track,
)
from piezostage.runtime import Controller, controller_params
from piezostage.stage import StageParameters, VirtualStage
from piezostage.stage._kernel import (
    P_ADC_LSB,
    P_ADC_RANGE,
    P_ALPHA,
    P_BETA,
    P_DAC_LSB,
    P_DAC_RANGE,
    P_GAMMA,
    P_MAX_DU,
    P_SENSITIVITY,
    P_SENSOR_GAIN,
    P_VMAX,
    P_VMIN,
)


class _LinearStage:
    """The twin with hysteresis, quantisation, limits and noise switched off in the kernel's
    packed parameters: what remains is x_h = d u into the linear dynamics."""

    def __init__(self, stage):
        self._stage = stage
        self.params = dataclasses.replace(stage.params, noise_rms=0.0)

    def kernel_arrays(self):
        A, B, C, band, pv = self._stage.kernel_arrays()
        pv = pv.copy()
        pv[[P_ALPHA, P_BETA, P_GAMMA]] = 0.0
        pv[[P_DAC_LSB, P_ADC_LSB]] = 1e-15
        pv[[P_DAC_RANGE, P_ADC_RANGE, P_VMAX, P_MAX_DU]] = 1e9
        pv[P_VMIN] = -1e9
        return A, B, C, band, pv

    def initial_state(self):
        x, st = self._stage.initial_state()
        st[1] = 0.0
        return x, st

    def plant(self):
        import control as ct

        d = self._stage.hysteresis.d
        return ct.tf(ct.ss(self._stage.continuous_model) * d)


@pytest.mark.parametrize("method", ["tustin", "zoh"])
@pytest.mark.parametrize("with_notch", [False, True])
def test_loop_is_the_discrete_closed_loop_when_linear(method, with_notch):
    # without the creep chain (its 100 s pole makes a 7th-order transfer function too
    # ill-conditioned to be a reference)
    lin = _LinearStage(VirtualStage(StageParameters(creep_time_constants=())))
    pi = discretize_pi(5.9e5, 6.7e7, method=method)
    notches = (notch(132.0, damping=0.7, depth=0.12),) if with_notch else ()
    settings = LoopSettings(pi=pi, notches=notches, u_min=-1e9, u_max=1e9)
    t = np.arange(5000) * 1e-4
    r = 50e-6 * (t >= 0.01) + 20e-6 * np.sin(2 * np.pi * 7 * t)
    # the PI alone needs only the loop settings of a design
    design = SimpleNamespace(settings=settings, shaper=None, plant_source="test",
                             hysteresis_source="none", pi=SimpleNamespace(method="manual"))
    y_true = run_closed_loop(lin, r, controller_params(design, "pi")).y_true
    # independent: python-control's discrete loop (c2d of the plant by ZOH and of the PI by
    # the same method, the notch biquad on the command) simulated by forced_response
    ts = 1e-4
    loop = ct.c2d(ct.tf([pi.kp, pi.ki], [1, 0]), ts, method) * ct.c2d(lin.plant(), ts, "zoh")
    for nt in notches:
        loop = loop * ct.tf(nt.b, nt.a, ts)  # biquad: ascending z^-1 = descending z
    y_ref = ct.forced_response(ct.feedback(loop, 1), T=t, U=r).outputs
    # C runtime + modal-form kernel vs python-control's transfer functions: measured 1.6e-7
    # of the 70 um signals (c2d round-off, see test_control_discrete); 1e-6 allowed
    np.testing.assert_allclose(y_true, y_ref, rtol=0, atol=1e-6 * 70e-6)
    # the route also agrees with closed_loop (lfilter of its polynomials)
    num, den = closed_loop(lin.plant(), pi, notches=notches)
    np.testing.assert_allclose(y_true, scipy.signal.lfilter(num, den, r), rtol=0,
                               atol=1e-6 * 70e-6)


def test_same_seed_same_numbers(stage, design):
    t = np.arange(3000) * 1e-4
    r = 30e-6 * (t >= 0.05)
    a = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=7)
    b = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=7)
    c = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=8)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.array_equal(a.y, c.y)


def test_blocks_prepared_in_a_helper_thread_give_the_plain_loop(stage, design, monkeypatch):
    # the next block's noise and output pages are prepared in a helper thread while the
    # nogil loop runs: a run over several blocks must equal, bit for bit, the same run with
    # every block prepared in line (a race between the two would show here), and its noise
    # must be the stage's own stream (VirtualStage.noise: y_meas - y_true is the noise up to
    # the sensor's quantisation, half an ADC step)
    import piezostage.control._loop as loop_mod
    from piezostage._prefetch import prefetcher

    n = 2 * loop_mod._BLOCK + 1234  # three blocks, the last a partial one
    t = np.arange(n) * 1e-4
    r = 60e-6 + 30e-6 * np.sin(2 * np.pi * t)
    params = controller_params(design, "pi+ff+zpetc")
    threaded = run_closed_loop(stage, r, params, seed=3)
    monkeypatch.setattr(loop_mod, "prefetcher", lambda threaded: prefetcher(False))
    inline = run_closed_loop(stage, r, params, seed=3)
    for name in ("u", "y_true", "y_meas", "u_command", "r_loop", "u_ff"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(inline, name), name)
    pv = stage.packed_parameters()
    lsb = pv[P_ADC_LSB] / pv[P_SENSITIVITY] * pv[P_SENSOR_GAIN]  # one ADC step, in m
    noise = stage.noise(n, seed=3)
    assert np.max(np.abs(threaded.y_meas - threaded.y_true - noise)) <= 0.5 * lsb * (1 + 1e-9)


def _recovery(stage, design, anti_windup):
    d = dataclasses.replace(design, settings=dataclasses.replace(design.settings,
                                                                 anti_windup=anti_windup))
    t = np.arange(12000) * 1e-4
    # 0.5 s at 200 um, beyond the 153 um stroke, then back to 60 um at t = 0.6 s
    r = np.where(t < 0.1, 0.0, np.where(t < 0.6, 200e-6, 60e-6))
    res = track(r, "pi", design=d, stage=stage, seed=1, check_stroke=False)
    e = np.abs(res.r - res.y_true)[6000:]
    late = np.flatnonzero(e > 1e-6)
    return res, (late[-1] + 1) * 1e-4 if late.size else 0.0


def test_saturation_without_windup(stage, design):
    res, rec = _recovery(stage, design, "back-calculation")
    # the amplifier saturates at 150 V while the reference is out of reach
    assert res.u[5000:5990].min() == pytest.approx(150.0, abs=0.1)
    # stated recovery: within 1 um of the reference 0.12 s after it returns in range, about
    # the loop's own settling time for a 140 um step (0.08 s); measured 0.077 s
    assert rec < 0.12
    _, rec_clamp = _recovery(stage, design, "clamping")
    assert rec_clamp < 0.12
    # without anti-windup the integrator has wound up for 0.5 s: recovery takes > 0.2 s
    _, rec_none = _recovery(stage, design, "none")
    assert rec_none > 0.2


@pytest.mark.parametrize("tracking_time", [5e-3, None])
def test_integrator_stays_bounded_at_the_rail(tracking_time):
    # the C controller alone, held at a constant error e = 100 um with its command on the
    # 150 V rail: closed forms of the unlimited output v = kp e + integrator
    kp, ki, ts, e = 5.9e5, 6.7e7, 1e-4, 100e-6
    pi = discretize_pi(kp, ki, sample_time=ts)

    def unlimited(anti_windup, n=3000):
        settings = LoopSettings(pi=pi, anti_windup=anti_windup, tracking_time=tracking_time)
        design = SimpleNamespace(settings=settings, shaper=None, plant_source="test",
                                 hysteresis_source="none", pi=SimpleNamespace(method="manual"))
        ctl = Controller(controller_params(design, "pi"))
        u, v = np.empty(n), np.empty(n)
        for k in range(n):
            u[k] = ctl.step(200e-6, 100e-6)
            v[k] = ctl.signals()["u_unlimited"]
        assert np.all(u[200:] == 150.0)  # on the rail after 135 samples of integration
        return v

    step = ki * ts * e  # one sample of integration at constant e: 0.67 V
    # back-calculation, i += (Ts / Tt) (u_sat - v): the fixed point is v = u_max + ki Tt e
    # (Tt = kp / ki by default: u_max + kp e = 209 V), reached as (1 - Ts/Tt)^k: after 3000
    # samples to round-off (rel 1e-12)
    tt = tracking_time if tracking_time is not None else kp / ki
    v = unlimited("back-calculation")
    assert v[-1] == pytest.approx(150.0 + ki * tt * e, rel=1e-12)
    # clamping: the integrator stops at the first sample whose output leaves the rail, so v
    # stays there, within one integration step above 150 V (the Tustin integrator holds
    # ki Ts e (k - 1/2) after k samples: v crosses at the first such value above 150 - kp e)
    v = unlimited("clamping")
    k = np.ceil((150.0 - kp * e) / step + 0.5)
    assert np.all(v[200:] == v[-1])
    assert v[-1] == pytest.approx(kp * e + step * (k - 0.5), rel=1e-12)
    assert 150.0 < v[-1] <= 150.0 + step
    # none: the integrator winds up without bound, one step per sample (rel 1e-9: sums of
    # 3000 terms)
    v = unlimited("none")
    np.testing.assert_allclose(np.diff(v[1:]), step, rtol=1e-9)
    assert v[-1] > 2000.0


@pytest.mark.parametrize("controller", ["pi", "pi+ff+zpetc"])
def test_outputs_only_gives_the_same_positions_and_figures(stage, design, controller):
    # `track` without --out keeps only y_true and scores y_meas block by block: the same run
    # (same noise, same controller) must give the same y_true and every metric, bit for bit,
    # over several blocks (a jump, then a sine across the block boundary)
    import piezostage.control._loop as loop_mod

    n = loop_mod._BLOCK + 9000
    t = np.arange(n) * 1e-4
    r = np.where(t < 2.0, 30e-6, 90e-6) + 20e-6 * np.sin(2 * np.pi * t) * (t > 4.0)
    full = track(r, controller, design=design, stage=stage, seed=5)
    lean = track(r, controller, design=design, stage=stage, seed=5, outputs_only=True)
    np.testing.assert_array_equal(lean.y_true, full.y_true)
    assert lean.metrics.as_dict() == pytest.approx(full.metrics.as_dict(), rel=0, abs=0,
                                                   nan_ok=True)
    assert lean.u is None and lean.u_command is None and lean.r_loop is None and lean.y is None
    assert lean.u_ff is None


@pytest.mark.parametrize("controller", ["pi", "pi+ff+zpetc"])
def test_outputs_only_scores_a_smooth_reference_block_by_block(stage, design, controller):
    # a reference without steps: the true position too is scored block by block and not
    # kept; every figure equals the full run's bit for bit, and the streamed settled score
    # (the divergence check) equals settled_error on the kept y_true. Over several blocks, so
    # a sink that scored the measured position as the true one (one shared buffer) fails
    import piezostage.control._loop as loop_mod
    from piezostage.metrics import SettledScore, settled_error

    n = 2 * loop_mod._BLOCK + 9000
    t = np.arange(n) * 1e-4
    r = 76e-6 - 60e-6 * np.cos(2 * np.pi * t)
    full = track(r, controller, design=design, stage=stage, seed=5)
    score = SettledScore(r, band=6e-6)
    lean = track(r, controller, design=design, stage=stage, seed=5, outputs_only=True,
                 y_true_sink=score.add)
    assert lean.y_true is None and lean.y is None
    assert lean.metrics.as_dict() == pytest.approx(full.metrics.as_dict(), rel=0, abs=0,
                                                   nan_ok=True)
    assert full.metrics.rms_error_true != full.metrics.rms_error  # they tell the two apart
    assert score.result() == settled_error(r, full.y_true, band=6e-6)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_reference_is_refused(stage, design, bad):
    # the finiteness check is one compiled pass (no record-long temporary): still a refusal
    r = np.full(100, 30e-6)
    r[57] = bad
    with pytest.raises(ParameterError, match="reference"):
        track(r, "pi", design=design, stage=stage)
    with pytest.raises(ParameterError, match="reference"):
        run_closed_loop(stage, r, controller_params(design, "pi"))


def test_a_constant_reference_is_refused_before_the_run(stage, design):
    # VAF divides by the reference's variance: a constant one gave -1.7e28 % (its mean's
    # rounding left a variance of ~1e-40); refused with the reference named
    with pytest.raises(ParameterError, match="reference = 'constant at 3e-05 m'"):
        track(np.full(1000, 30e-6), "pi", design=design, stage=stage)
    from piezostage.metrics import tracking_metrics

    r = np.full(100, 30e-6)
    with pytest.raises(ParameterError, match="constant reference"):
        tracking_metrics(1e-4, r, r, r)


def test_short_records_score_without_ringing(stage, design):
    # ringing needs the band-pass's padding (15 samples): NaN below it, not scipy's error
    m = track(np.array([0.0, 30e-6, 30e-6]), "pi", design=design, stage=stage).metrics
    assert np.isnan(m.ringing_percent) and np.isfinite(m.vaf_percent)


def test_plotting_a_run_without_its_true_position_is_refused(stage, design):
    from piezostage.plotting import plot_tracking

    lean = track(np.linspace(0.0, 30e-6, 500), "pi", design=design, stage=stage,
                 outputs_only=True)
    assert lean.y_true is None
    with pytest.raises(ParameterError, match="y_true None"):
        plot_tracking([lean])

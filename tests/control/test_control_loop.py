"""The compiled closed loop: linear behaviour against the discrete closed-loop transfer
function, determinism, saturation without windup."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.signal

from piezostage.control import (
    LoopSettings,
    closed_loop,
    discretize_pi,
    notch,
    run_closed_loop,
    track,
)
from piezostage.runtime import controller_params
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
    num, den = closed_loop(lin.plant(), pi, notches=notches)
    y_ref = scipy.signal.lfilter(num, den, r)
    # modal-form kernel vs transfer-function route: ~1e-5 relative (c2d round-off, see
    # test_control_discrete), against signals of 70 um
    np.testing.assert_allclose(y_true, y_ref, atol=1e-5 * 70e-6)


def test_same_seed_same_numbers(stage, design):
    t = np.arange(3000) * 1e-4
    r = 30e-6 * (t >= 0.05)
    a = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=7)
    b = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=7)
    c = track(r, "pi+ff+zpetc", design=design, stage=stage, seed=8)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.array_equal(a.y, c.y)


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

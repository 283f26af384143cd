"""The controller's Bouc-Wen model (integration="exact", n = 1): the exact solution of Eq. (3.3)
on each branch against a fine-step integration of the ODE, and the inverse built on it against
that same forward model (piezoctl.c's bw_exact/bw_inverse are the same arithmetic, compared in
tests/runtime/test_runtime_c.py and tests/control/test_control_series.py)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from piezostage._errors import ParameterError
from piezostage.hysteresis import BoucWenParameters, bouc_wen_response, invert_bouc_wen

# the identified model of the default design (beta < gamma: h crosses 0 on both branches) and
# one with beta > gamma (the rising branch from h < 0 heads for a positive fixed point)
MODELS = [
    BoucWenParameters(d=1.14e-6, alpha=0.647, beta=0.01296, gamma=0.06551),
    BoucWenParameters(d=1.5e-7, alpha=0.2, beta=0.05, gamma=0.01),
]


def _ode(p, h0, du):
    # Eq. (3.3) in the input variable, dh/du = alpha d - beta s h - gamma |h| (n = 1),
    # integrated by DOP853 with a terminal event at h = 0 (the right-hand side has a kink
    # there) and restarted on the other side
    s = np.sign(du)

    def rhs(_u, h):
        return [p.alpha * p.d - p.beta * s * h[0] - p.gamma * abs(h[0])]

    def zero(_u, h):
        return h[0]

    zero.terminal = True
    kw = dict(method="DOP853", rtol=1e-13, atol=1e-13 * p.saturation)
    sol = solve_ivp(rhs, (0.0, du), [h0], events=zero, **kw)
    if sol.status == 1 and sol.t_events[0].size and abs(sol.t_events[0][0]) < abs(du):
        u0 = sol.t_events[0][0]
        sol = solve_ivp(rhs, (u0, du), [s * 1e-30], **kw)  # just past 0, on the new branch
    return sol.y[0, -1]


@pytest.mark.parametrize("p", MODELS)
def test_exact_branch_solution_equals_a_fine_ode_integration(p):
    hs = p.saturation
    rng = np.random.default_rng(3)
    worst = 0.0
    crossed = 0
    for _ in range(200):
        h0 = rng.uniform(-0.95, 0.95) * hs
        du = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-2.0, 2.3)  # 0.01 to 200 V
        # one move of du from (h0, u = 0): the controller's model, exact for n = 1
        _, h = bouc_wen_response(np.array([du]), p, h0=h0, integration="exact")
        crossed += np.sign(h[0]) != np.sign(h0)
        worst = max(worst, abs(h[0] - _ode(p, h0, du)))
    assert crossed >= 20  # the split at h = 0 is exercised
    # closed form vs ODE: the integrator's tolerance (1e-13 of h_sat per unit step, a few
    # hundred steps) dominates; 1e-10 h_sat is 1e-15 m for the identified model (measured
    # 1e-14 and 4e-13 h_sat for the two models)
    assert worst <= 1e-10 * hs


@pytest.mark.parametrize("p", MODELS)
def test_exact_and_heun_agree_to_the_heun_error(p):
    # two discretisations of one model: over a 0-150-0 V cycle Heun's sub-steps of 0.25 V
    # stay within its O(du_max^2 (beta + gamma)^2) error of the exact solution (bound 1e-3
    # h_sat; measured 1.6e-5 and 3.9e-6 h_sat), and are not identical to it
    u = np.concatenate([np.linspace(0.0, 150.0, 1501), np.linspace(150.0, 0.0, 1501)])
    x_exact, _ = bouc_wen_response(u, p, integration="exact")
    x_heun, _ = bouc_wen_response(u, p)
    diff = np.max(np.abs(x_exact - x_heun))
    assert 0.0 < diff <= 1e-3 * p.saturation


def test_inverse_then_forward_returns_the_target_under_dither():
    # the controller's inverse against the controller's forward model (integration="exact"
    # in both): a sine with the PI's dither (0.5 um rms) through h = 0 on both branches
    p = MODELS[0]
    rng = np.random.default_rng(7)
    t = np.arange(20_000) * 1e-4
    x = 60e-6 * (1.0 - np.cos(2.0 * np.pi * t)) + 5e-7 * rng.standard_normal(t.size)
    x = np.maximum(x, 0.0)
    h0 = -0.9 * p.saturation
    u = invert_bouc_wen(x, p, h0=h0, u_min=0.0, u_max=150.0, integration="exact")
    xf, h = bouc_wen_response(u, p, h0=h0, integration="exact")
    inside = (u > 0.0) & (u < 150.0)
    assert inside.mean() > 0.9 and np.any(h > 0.0) and np.any(h < 0.0)
    # Halley's stop at 1e-12 (1 + |u|) V: 1e-16 m (measured 1.5e-18 m); atol 1e-14 m is 1e-10
    # of the 120 um target
    np.testing.assert_allclose(xf[inside], x[inside], rtol=0, atol=1e-14)


def test_integration_is_checked():
    with pytest.raises(ParameterError, match="integration"):
        bouc_wen_response(np.zeros(3), MODELS[0], integration="euler")

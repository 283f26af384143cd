"""The Bouc-Wen sub-steps in closed form (n = 1) against the sub-step loop, and the inverse
built on them (numba: invert_bouc_wen's inverse of the Heun model; the C runtime inverts the
exact branch solution instead, tested in test_bouc_wen_exact.py)."""

import numpy as np
import pytest

from piezostage.hysteresis import (
    BoucWenParameters,
    bouc_wen_response,
    bw_increment,
    invert_bouc_wen,
)
from piezostage.hysteresis._bouc_wen import _substep_count, _substeps

DU_MAX = 0.25  # V, the operator's sub-step (BOUC_WEN_DU_MAX)
EPS = np.finfo(float).eps
# the identified model of the default design (beta < gamma: h crosses 0 on both branches) and
# one with beta > gamma (the rising branch from h < 0 heads for a positive fixed point)
MODELS = [
    BoucWenParameters(d=1.14e-6, alpha=0.647, beta=0.01296, gamma=0.06551),
    BoucWenParameters(d=1.5e-7, alpha=0.2, beta=0.05, gamma=0.01),
]


@pytest.mark.parametrize("p", MODELS)
def test_closed_form_equals_the_sub_step_loop(p):
    hs = p.saturation
    n_closed = n_loop = 0
    for m in range(1, 51):
        for s in (1.0, -1.0):
            du = s * DU_MAX * (m - 0.5)
            assert _substep_count(du, 1.0 / DU_MAX) == m
            for h0 in np.linspace(-hs, hs, 21):
                closed, hm, _, _ = _substeps(h0, du, m, 1.0 / m, p.d, p.alpha, p.beta, p.gamma)
                ref = bw_increment(h0, du, p.d, p.alpha, p.beta, p.gamma, 1.0, DU_MAX)
                # the loop rounds h once per sub-step, the closed form a few times: m eps
                # h_sat, twice over (measured 2.7e-15 h_sat at m = 50)
                assert abs(hm - ref) <= 2.0 * m * EPS * hs, (m, s, h0)
                n_closed += closed
                n_loop += not closed
    # both paths exercised: moves that keep the sign of h and moves across h = 0
    assert n_closed > 500 and n_loop > 100


@pytest.mark.parametrize("p", MODELS)
def test_derivatives_equal_finite_differences(p):
    # at fixed m, central differences of h_m(du) (their error: O(delta^2 h''') and round-off
    # eps h / delta, below 1e-8 relative for the first, 1e-4 for the second derivative)
    hs = p.saturation
    delta = 1e-4
    for m in (1, 2, 3, 7, 20):
        for s in (1.0, -1.0):
            du = s * DU_MAX * (m - 0.5)
            for h0 in (-0.9 * hs, -0.05 * hs, 0.0, 0.3 * hs, 0.9 * hs):
                def hm(u, h0=h0, m=m):
                    return _substeps(h0, u, m, 1.0 / m, p.d, p.alpha, p.beta, p.gamma)[1]
                closed, _, dh, d2h = _substeps(h0, du, m, 1.0 / m, p.d, p.alpha, p.beta, p.gamma)
                if closed != _substeps(h0, du + delta, m, 1.0 / m, p.d, p.alpha, p.beta,
                                       p.gamma)[0] or closed != _substeps(
                                           h0, du - delta, m, 1.0 / m, p.d, p.alpha, p.beta,
                                           p.gamma)[0]:
                    continue  # a crossing of h = 0 between the three points: h_m'' jumps
                fd1 = (hm(du + delta) - hm(du - delta)) / (2 * delta)
                assert dh == pytest.approx(fd1, rel=1e-7, abs=1e-12 * p.d)
                if closed:
                    fd2 = (hm(du + delta) - 2 * hm(du) + hm(du - delta)) / delta**2
                    assert d2h == pytest.approx(fd2, rel=1e-4, abs=1e-9 * p.d)


def test_inverse_then_forward_returns_the_target_under_dither():
    # a 1 Hz sine with a dither like the PI's noise: the inverse's voltage moves by 0.8 V per
    # sample (median), several sub-steps, across h = 0 and back
    p = MODELS[0]
    rng = np.random.default_rng(1)
    n = 20_000
    t = np.arange(n) * 1e-4
    x = 20e-6 * (1 - np.cos(2 * np.pi * t)) + 0.4e-6 * rng.standard_normal(n)
    u = invert_bouc_wen(x, p, u_min=0.0, u_max=150.0)
    x_h, h = bouc_wen_response(u, p)
    du = np.diff(np.r_[0.0, u])
    assert np.median(np.abs(du)) > 2 * DU_MAX
    res = np.abs(x_h - x)
    inside = (u > 0.0) & (u < 150.0)
    # where a root exists: the Newton's stop, 1e-12 (1 + |u|) V of voltage, times d
    # (1.7e-16 m at 150 V); the forward's own round-off is smaller
    ok = res <= 1e-12 * (1.0 + 150.0) * p.d
    assert inside.mean() > 0.9
    bad = np.nonzero(inside & ~ok)[0]
    # elsewhere the target falls in the jump of the discretised operator at a sub-step
    # boundary (m sub-steps on one side, m + 1 on the other: no root); the answer is within it
    assert bad.size <= 5
    for k in bad:
        m = _substep_count(du[k], 1.0 / DU_MAX)
        edge = np.sign(du[k]) * DU_MAX * round(abs(du[k]) / DU_MAX)
        assert abs(abs(du[k]) - abs(edge)) < 1e-3  # next to a boundary
        h0 = h[k - 1] if k > 0 else 0.0
        below = bw_increment(h0, edge, p.d, p.alpha, p.beta, p.gamma, 1.0, DU_MAX)
        above = bw_increment(h0, np.nextafter(edge, 2 * edge), p.d, p.alpha, p.beta, p.gamma,
                             1.0, DU_MAX)
        assert m in (round(abs(du[k]) / DU_MAX), round(abs(du[k]) / DU_MAX) + 1)
        # the residual: the jump, plus the slope (< d) times the distance from the boundary
        assert res[k] <= abs(above - below) + abs(du[k] - edge) * p.d


@pytest.mark.parametrize("h0_frac", [-0.5, 0.0, 0.5])
def test_target_beyond_the_bound_gives_a_voltage_past_it(h0_frac):
    # the anti-windup must see by how much the amplifier's range falls short: a target beyond
    # what the bound reaches gives bound + (x_d - x_h(bound)) / d, whether the first guess of
    # the solve (the one-sub-step root, corrected to third order) lies past the bound or not
    from piezostage.hysteresis._bouc_wen import inverse_voltage

    p = MODELS[0]
    h0 = h0_frac * p.saturation
    q, hi = 100.0, 103.0  # 3 V to the bound: 12 sub-steps
    x_bound = p.d * hi - bw_increment(h0, hi - q, p.d, p.alpha, p.beta, p.gamma, 1.0, DU_MAX)
    for extra in (1e-9, 1e-7, 1e-6):  # m beyond x_h(bound)
        u, h_after = inverse_voltage(x_bound + extra, h0, q, p.d, p.alpha, p.beta, p.gamma,
                                     1.0, DU_MAX, 0.0, 0.0, hi)
        # the same sums as the bound's own evaluation: round-off of 103 V
        assert u == pytest.approx(hi + extra / p.d, rel=0, abs=1e-12)
        assert np.isnan(h_after)  # past the bound: the caller limits it and steps the model
    # just inside the bound: a root, and the state after it
    u, h_after = inverse_voltage(x_bound - 1e-9, h0, q, p.d, p.alpha, p.beta, p.gamma, 1.0,
                                 DU_MAX, 0.0, 0.0, hi)
    assert q < u < hi
    h_fwd = bw_increment(h0, u - q, p.d, p.alpha, p.beta, p.gamma, 1.0, DU_MAX)
    assert abs(p.d * u - h_fwd - (x_bound - 1e-9)) <= 1e-12 * (1 + hi) * p.d
    # the inverse's state after its voltage: the solver's precision, not round-off
    assert h_after == pytest.approx(h_fwd, rel=0, abs=1e-12 * (1 + hi) * p.d)

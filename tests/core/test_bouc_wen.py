"""Bouc-Wen operator: closed-form branches, rate independence, inverse, batch, physicality."""

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.hysteresis import (
    BoucWenParameters,
    bouc_wen_batch,
    bouc_wen_response,
    invert_bouc_wen,
    loop_width,
    play,
)

P = BoucWenParameters(d=1e-6, alpha=0.6, beta=0.02, gamma=0.05)


def test_rising_branch_matches_closed_form():
    # n = 1, du > 0, h >= 0: dh/du = alpha d - (beta + gamma) h, so
    # h(u) = h_inf (1 - exp(-(beta + gamma) u)) from the virgin state
    u = np.linspace(0.0, 150.0, 3001)  # 0.05 V steps
    _, h = bouc_wen_response(u, P)
    h_inf = P.alpha * P.d / (P.beta + P.gamma)
    exact = h_inf * (1.0 - np.exp(-(P.beta + P.gamma) * u))
    # Heun's local error O(du^3 (beta+gamma)^3) summed over 3000 steps: far below 1e-6 relative
    np.testing.assert_allclose(h, exact, rtol=1e-6, atol=1e-6 * h_inf)
    assert h[-1] == pytest.approx(P.saturation, rel=1e-4)


def test_falling_branch_matches_closed_form():
    # from saturation (h = h_sat > 0) going down (s = -1): dh/du = alpha d - (gamma - beta) h
    # while h > 0, so with w = u0 - u: h = c + (h0 - c) exp((gamma - beta) w),
    # c = alpha d / (gamma - beta)
    up = np.linspace(0.0, 150.0, 3001)
    down = np.linspace(150.0, 140.0, 201)[1:]
    _, h = bouc_wen_response(np.concatenate([up, down]), P)
    h0 = h[up.size - 1]
    c = P.alpha * P.d / (P.gamma - P.beta)
    exact = c + (h0 - c) * np.exp((P.gamma - P.beta) * (150.0 - down))
    assert np.all(exact > 0)
    np.testing.assert_allclose(h[up.size:], exact, rtol=1e-6)


def test_rate_independent_and_substep_converged():
    # the same voltage path sampled 10x finer gives the same loop (rate independence of the
    # operator and convergence of the sub-stepping): agreement to 1e-4 of the output range
    coarse = np.concatenate([np.linspace(0, 150, 301), np.linspace(150, 0, 301)[1:]])
    fine = np.concatenate([np.linspace(0, 150, 3001), np.linspace(150, 0, 3001)[1:]])
    xc, _ = bouc_wen_response(coarse, P, du_max=0.5)
    xf, _ = bouc_wen_response(fine, P, du_max=0.01)
    assert np.max(np.abs(xc - xf[::10])) < 1e-4 * np.ptp(xf)


def test_loop_is_counter_clockwise_and_bounded():
    tri = np.concatenate([np.linspace(0, 150, 1501), np.linspace(150, 0, 1501)[1:]])
    u = np.concatenate([tri, tri[1:]])
    x, h = bouc_wen_response(u, P)
    second = slice(tri.size - 1, None)
    up = x[tri.size - 1: tri.size - 1 + 1501]
    down = x[tri.size - 1 + 1500:][::-1]
    assert np.all(up[1:-1] < down[1:-1])  # rising branch below the falling one
    assert np.max(np.abs(h)) <= P.saturation * (1 + 1e-9)
    w = loop_width(u[second], x[second])
    assert 0.05 < w < 0.20
    assert np.all(np.diff(up) > 0) and np.all(np.diff(down) > 0)  # monotonic: physical


def test_inverse_round_trip():
    t = np.linspace(0, 2, 4001)
    x_des = 70e-6 + 60e-6 * np.sin(2 * np.pi * 1.5 * t) * np.exp(-0.3 * t)
    u = invert_bouc_wen(x_des, P, u0=0.0, h0=0.0)
    x, _ = bouc_wen_response(u, P)
    # Newton to 1e-12 V on the exact increment: the round trip is exact to round-off
    np.testing.assert_allclose(x, x_des, atol=1e-12)


def test_play_holds_the_state_inside_its_band():
    # the play (backlash) operator by its definition: output moves only once the input leaves
    # the band of half-width r around it
    assert play(10.0, 10.9, 1.0) == 10.0
    assert play(10.0, 11.5, 1.0) == pytest.approx(10.5, abs=1e-15)
    assert play(10.0, 8.5, 1.0) == pytest.approx(9.5, abs=1e-15)
    # a 1 V play ahead of the state: after a reversal at 100 V the state holds for 2 V, so
    # the output falls with slope d exactly; then the falling branch is the plain operator's,
    # shifted by 2 V
    r = 1.0
    up = np.linspace(0.0, 100.0, 2001)
    down = np.linspace(100.0, 60.0, 801)[1:]
    x, h = bouc_wen_response(np.concatenate([up, down]), P, play=r)
    k = up.size - 1
    inside = down >= 100.0 - 2 * r
    np.testing.assert_allclose(h[k + 1: k + 1 + inside.sum()], h[k], rtol=0, atol=0)
    np.testing.assert_allclose(np.diff(x[k: k + 1 + inside.sum()]), P.d * np.diff(
        np.concatenate([[100.0], down[inside]])), rtol=1e-12)
    # the plain operator driven by the play's output gives the same states
    q, qs = 0.0, []
    for v in np.concatenate([up, down]):
        q = play(q, v, r)
        qs.append(q)
    _, h_plain = bouc_wen_response(np.array(qs), P)
    np.testing.assert_allclose(h, h_plain, rtol=1e-12, atol=1e-18)


def test_inverse_with_play_round_trip_and_bounds():
    t = np.linspace(0, 2, 4001)
    x_des = 70e-6 + 60e-6 * np.sin(2 * np.pi * 1.5 * t) * np.exp(-0.3 * t)
    u = invert_bouc_wen(x_des, P, u0=0.0, play=1.0)
    x, _ = bouc_wen_response(u, P, play=1.0)
    np.testing.assert_allclose(x, x_des, atol=1e-12)
    # a target far beyond what the amplifier reaches gives its bound at once (no integration
    # of the state over an unbounded increment)
    far = invert_bouc_wen(np.array([0.0, 1.0, -1.0]), P, u_min=0.0, u_max=150.0, play=1.0)
    np.testing.assert_array_equal(far, [0.0, 150.0, 0.0])
    with pytest.raises(ParameterError, match="play"):
        invert_bouc_wen(x_des, P, play=-1.0)


def test_batch_matches_single():
    u = np.concatenate([np.linspace(0, 150, 1001), np.linspace(150, 20, 800)])
    sets = [P, P.replace(alpha=0.3), P.replace(beta=0.05, gamma=0.01, d=2e-6)]
    out = bouc_wen_batch(u, np.array([p.as_array() for p in sets]))
    for row, p in zip(out, sets, strict=True):
        np.testing.assert_array_equal(row, bouc_wen_response(u, p)[0])


def test_thesis_table_3_2_alpha_is_unphysical():
    # |alpha| = 1.2 with beta = 0.02, gamma = 0.05: the output would fall while u rises
    bad = BoucWenParameters(d=1e-6, alpha=1.2, beta=0.02, gamma=0.05)
    assert bad.physical_problems()
    # the error names the parameter and its limit (no repr of the parameter set)
    with pytest.raises(ParameterError, match=r"^alpha = 1\.2 is invalid: valid range is < 1 "):
        invert_bouc_wen(np.zeros(3), bad)
    neg = BoucWenParameters(d=1e-6, alpha=-1.2, beta=0.02, gamma=0.05)
    assert any("alpha" in s for s in neg.physical_problems())
    assert neg.physical_problem() == ("alpha", -1.2, "> 0 (a physical loop: bounded, "
                                      "counter-clockwise)")
    assert BoucWenParameters(d=1e-6, alpha=0.3, beta=0.02, gamma=0.05).physical_problem() is None


def test_bad_parameters():
    with pytest.raises(ParameterError, match="d = "):
        BoucWenParameters(d=-1.0, alpha=0.5, beta=0.1, gamma=0.1)
    with pytest.raises(ParameterError, match="n = "):
        BoucWenParameters(d=1.0, alpha=0.5, beta=0.1, gamma=0.1, n=0.5)
    with pytest.raises(ParameterError, match="u"):
        bouc_wen_response(np.array([0.0, np.nan]), P)

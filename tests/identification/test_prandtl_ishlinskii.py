"""Prandtl-Ishlinskii operators, their exact inverse and the constrained least-squares fit."""

import json

import numpy as np
import pytest

from piezostage._errors import DataFileError, ParameterError
from piezostage.hysteresis import (
    PrandtlIshlinskii,
    PrandtlIshlinskiiInverse,
    dead_zone,
    play_operators,
)
from piezostage.identification import (
    PrandtlIshlinskiiModel,
    identify_prandtl_ishlinskii,
    load_model,
    save_model,
)

R = np.linspace(0.0, 3.0, 8)


def _history_state(r, seed):
    """Play outputs a random input history leaves (a reachable, consistent state)."""
    rng = np.random.default_rng(seed)
    hist = np.abs(np.cumsum(rng.normal(0, 0.3, 400))) % 6.0
    return play_operators(hist, r, np.zeros(r.size))[-1]


def _operator(modified, seed=0):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.0, 1.0, R.size) * 1e-6
    w[0] = 2e-6
    kw = {}
    if modified:
        # saturating and asymmetric: slopes 1, 0.7, 0.8, 0.6, 0.85 of S on its segments
        kw = dict(deadzone_thresholds=np.linspace(0.0, 10e-6, 5),
                  deadzone_weights=np.array([1.0, -0.3, 0.1, -0.2, 0.25]))
    return PrandtlIshlinskii(thresholds=R, weights=w, initial=_history_state(R, seed),
                             u_offset=0.5, y_offset=-1e-4, **kw)


def test_play_operator_closed_form_on_a_triangle():
    # from the relaxed state at 0: rising F = max(v - r, 0); after the peak V, falling
    # F = min(V - r, v + r) (for V >= 2 r, else the output stays at max(V - r, 0))
    v = np.concatenate([np.linspace(0, 4, 401), np.linspace(4, 0, 401)[1:]])
    F = play_operators(v, R, np.zeros(R.size))
    up = v[:401, None]
    np.testing.assert_allclose(F[:401], np.maximum(up - R, 0.0), atol=1e-15)
    down = v[401:, None]
    np.testing.assert_allclose(F[401:], np.minimum(np.maximum(4.0 - R, 0.0), down + R),
                               atol=1e-15)


def test_dead_zone_closed_form():
    x = np.linspace(-2, 2, 9)
    z = dead_zone(x, [0.5, -1.0])
    np.testing.assert_array_equal(z[:, 0], np.maximum(x - 0.5, 0))
    np.testing.assert_array_equal(z[:, 1], np.minimum(x + 1.0, 0))


@pytest.mark.parametrize("modified", [False, True])
def test_inverse_composed_with_model_is_identity(modified):
    op = _operator(modified)
    inv = op.inverse()
    rng = np.random.default_rng(1)
    # arbitrary voltages (a random walk over 0.5 .. 6.5 V, steps of any size)
    u = 0.5 + np.abs(np.cumsum(rng.normal(0, 0.4, 5000))) % 6.0
    # exact analytic inverse: identity to round-off (1e-12 V on a 6 V span)
    np.testing.assert_allclose(inv.apply(op.response(u)), u, atol=1e-12)
    # and the other way: any target the operator can reach (from its rest output upwards)
    y = op.response(u)
    x = y.min() + np.ptp(y) * rng.uniform(0, 1, 3000)
    x[0] = y[0]
    np.testing.assert_allclose(op.response(inv.apply(x)), x, atol=1e-12 * np.ptp(y))


def test_inverse_generic_form_against_independent_evaluation():
    op = _operator(True, seed=3)
    inv = op.inverse()
    x = np.linspace(inv.x_offset, inv.x_offset + 40e-6, 50)
    x = np.concatenate([x, x[::-1], x[:25]])
    # contracts.md B, evaluated with plain Python floats
    state = list(inv.play_initial)
    ref = []
    for xk in x:
        xi = xk - inv.x_offset
        z = sum(w * (max(xi - r, 0.0) if r >= 0 else min(xi - r, 0.0))
                for w, r in zip(inv.deadzone_weights, inv.deadzone_thresholds, strict=True))
        acc = 0.0
        for j, (rp, wp) in enumerate(zip(inv.play_thresholds, inv.play_weights, strict=True)):
            state[j] = min(max(state[j], z - rp), z + rp)
            acc += wp * state[j]
        ref.append(inv.u_offset + acc)
    np.testing.assert_allclose(inv.apply(x), ref, rtol=0, atol=1e-12)
    st = inv.initial_state()
    stepped = [inv.step(xk, st) for xk in x]
    np.testing.assert_allclose(stepped, ref, rtol=0, atol=1e-12)
    assert inv.play_weights[0] > 0 and np.all(inv.play_thresholds >= 0)
    assert inv.play_thresholds.size <= 32 and inv.deadzone_thresholds.size <= 32


def test_nnls_recovers_a_classical_operator_exactly():
    # truth on the grid the fit uses (i / 16 of the span), some weights exactly zero
    rng = np.random.default_rng(4)
    t = np.arange(4000) * 1e-3
    u = 2.0 + 2.0 * np.sin(2 * np.pi * t) * np.minimum(1.0, 0.3 + t / 3)
    u[0] = u.min()
    v = u - u.min()
    r = np.arange(16) * v.max() / 16
    w = rng.uniform(0, 1, 16) * 1e-6
    w[[3, 7, 11]] = 0.0
    true = PrandtlIshlinskii(thresholds=r, weights=w, initial=np.zeros(16), u_offset=u.min(),
                             y_offset=5e-6)
    y = true.response(u)
    res = identify_prandtl_ishlinskii(u=u, y=y, sample_time=1e-3, initial_state="virgin")
    op = res.model.operator
    assert np.all(op.weights >= 0)
    # noiseless and convex: the unique optimum is the truth (to the solver's round-off)
    np.testing.assert_allclose(op.weights, w, atol=1e-6 * w.max())
    assert res.vaf_percent > 100 - 1e-8


def test_modified_fit_on_a_saturating_operator(stage):
    # a twin sine record (Bouc-Wen with play): weights stay non-negative, S invertible, and
    # the modified operator's inverse is still exact on the fitted model
    from piezostage import signals

    sig = signals.sine(frequency=2.0, amplitude=70.0, offset=75.0, duration=1.0,
                       sample_time=1e-4)
    r = stage.simulate(sig.values, seed=5)
    u, y = r.u[::5], r.y[::5]
    res = identify_prandtl_ishlinskii(u=u, y=y, sample_time=5e-4, n_deadzone=6)
    op = res.model.operator
    assert op.modified and np.all(op.weights >= 0)
    assert np.all(np.cumsum(op.deadzone_weights) > 0)
    assert res.vaf_percent > 99.8  # the twin's loop is smooth and 10 nm-noisy
    np.testing.assert_allclose(op.inverse().apply(res.y_model), u, atol=1e-9 * np.ptp(u))


def test_model_file_round_trip(tmp_path):
    m = PrandtlIshlinskiiModel(operator=_operator(True), vaf_percent=99.9, source="t",
                               initial_state="virgin", rest_voltage=0.5)
    path = save_model(tmp_path / "pi.json", m)
    doc = json.loads(path.read_text())
    assert doc["kind"] == "prandtl_ishlinskii" and doc["initial_state"] == "virgin"
    back = load_model(path)
    assert isinstance(back, PrandtlIshlinskiiModel)
    u = np.linspace(0.5, 6, 300)
    np.testing.assert_array_equal(back.simulate(u), m.simulate(u))
    assert back.rest_voltage == 0.5 and back.vaf_percent == 99.9
    doc["weights"][0] = -1.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(DataFileError, match="weights"):
        load_model(bad)


@pytest.mark.parametrize("kw, word", [
    (dict(thresholds=[0.5, 1.0], weights=[1, 1], initial=[0, 0]), "thresholds"),
    (dict(thresholds=[0.0, 1.0], weights=[1, -2], initial=[0, 0]), "weights"),
    (dict(thresholds=np.arange(33.0), weights=np.ones(33), initial=np.zeros(33)), "thresholds"),
    (dict(thresholds=[0.0], weights=[1.0], initial=[0.0], deadzone_thresholds=[0.0, 1.0],
          deadzone_weights=[1.0, -1.5]), "deadzone_weights"),
])
def test_bad_operators_refused(kw, word):
    with pytest.raises(ParameterError, match=word):
        PrandtlIshlinskii(**kw)


def test_bad_fit_settings():
    u = np.sin(np.linspace(0, 6, 200))
    with pytest.raises(ParameterError, match="n_play"):
        identify_prandtl_ishlinskii(u=u, y=u, sample_time=1e-3, n_play=40)
    with pytest.raises(ParameterError, match="n_deadzone"):
        identify_prandtl_ishlinskii(u=u, y=u, sample_time=1e-3, n_deadzone=1)
    with pytest.raises(ParameterError, match="initial_state"):
        identify_prandtl_ishlinskii(u=u, y=u, sample_time=1e-3, initial_state="rest")
    with pytest.raises(ParameterError, match="rises and falls"):
        identify_prandtl_ishlinskii(u=np.linspace(0, 1, 200), y=u, sample_time=1e-3)
    with pytest.raises(ParameterError, match="play_thresholds"):
        PrandtlIshlinskiiInverse(play_thresholds=[-1.0], play_weights=[1.0], play_initial=[0.0],
                                 deadzone_thresholds=[0.0], deadzone_weights=[1.0])

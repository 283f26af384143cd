"""Bouc-Wen structure model (Eq. 3.2-3.3) and its GA identification (thesis 3.4)."""

import control as ct
import numpy as np
import pytest

from piezostage import signals
from piezostage._errors import ParameterError
from piezostage.hysteresis import (
    BoucWenParameters,
    bouc_wen_from_generalised,
    bouc_wen_response,
    bouc_wen_structure_batch,
    bouc_wen_structure_response,
)
from piezostage.identification import (
    TABLE_3_1,
    identify_bouc_wen,
    simulate_bouc_wen_model,
    structure_from_transfer_function,
)
from piezostage.metrics import vaf

TS = 1e-4
BW = BoucWenParameters(d=1.06e-6, alpha=0.6, beta=0.02, gamma=0.05)


@pytest.mark.parametrize("play", [0.0, 2.0])
def test_structure_response_matches_independent_simulation(play):
    # second derivation: the operator alone (core, with the same play), then python-control's
    # ZOH discretisation
    u = signals.triangle(duration=0.4, cycles=2).values
    x, h = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS, play=play)
    xh, h_ref = bouc_wen_response(u, BW, u0=u[0], play=play)
    sysd = ct.c2d(ct.tf([TABLE_3_1["stiffness"]],
                        [TABLE_3_1["mass"], TABLE_3_1["damping"], TABLE_3_1["stiffness"]]),
                  TS, method="zoh")
    resp = ct.forced_response(sysd, U=xh)
    # same arithmetic up to the discretisation route: 1e-9 of the 160 um range
    np.testing.assert_allclose(h, h_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(x, np.asarray(resp.outputs).ravel(), rtol=0, atol=1e-9 * 160e-6)


def test_batch_equals_single_and_structure_rows():
    u = signals.triangle(duration=0.2, cycles=1).values
    P = np.array([BW.as_array(), BW.replace(alpha=0.4).as_array()])
    S = np.array([[0.1, 76.7e3, 470.0], [0.2, 50e3, 30.0]])
    out = bouc_wen_structure_batch(u, P, S, sample_time=TS)
    for i in range(2):
        x, _ = bouc_wen_structure_response(
            u, BoucWenParameters(*P[i]), mass=S[i, 0], stiffness=S[i, 1], damping=S[i, 2],
            sample_time=TS)
        np.testing.assert_array_equal(out[i], x)  # same compiled arithmetic: bit-identical
    with pytest.raises(ParameterError, match="structure"):
        bouc_wen_structure_batch(u, P, np.ones((3, 3)), sample_time=TS)


def test_quasi_static_limit_is_the_operator():
    # a very slow ramp: the structure follows x_h with lag b/k, so x -> d u - h
    u = np.linspace(0, 150, 200_000)
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS)
    xh, _ = bouc_wen_response(u, BW)
    lag = TABLE_3_1["damping"] / TABLE_3_1["stiffness"]
    slope = np.gradient(xh, TS)
    # steady ramp response of 1/(m/k s^2 + b/k s + 1): x = x_h - lag * dx_h/dt (+ transient)
    tail = slice(50_000, None)
    np.testing.assert_allclose(x[tail], (xh - lag * slope)[tail], atol=2e-3 * 160e-6)


def test_generalised_form_rising_branch_closed_form():
    # (replaces alpha == A / d, the conversion's own formula) the generalised form dh/du = A -
    # beta |du| h - gamma du |h| for n = 1 on a virgin rising branch (h >= 0) is the linear
    # ODE dh/du = A - (beta + gamma) h: h = A / (beta + gamma) (1 - exp(-(beta + gamma) u))
    A, beta, gamma = 0.6 * 1.06e-6, 0.02, 0.05
    p = bouc_wen_from_generalised(A=A, beta=beta, gamma=gamma, n=1.0, d=1.06e-6)
    u = np.linspace(0.0, 150.0, 601)
    _, h = bouc_wen_response(u, p)
    exact = A / (beta + gamma) * (1 - np.exp(-(beta + gamma) * u))
    # Heun with 0.25 V steps: global error ~ (0.25 * 0.07)^2 / 12 = 3e-5 of h_sat (8.6 um)
    np.testing.assert_allclose(h, exact, rtol=0, atol=1e-4 * A / (beta + gamma))


def test_structure_from_second_order_model_is_exact():
    m, k, b = 0.1, 76.7e3, 470.0
    s = structure_from_transfer_function(ct.tf([1.3e-6 * k], [m, b, k]), mass=m)
    assert s["stiffness"] == pytest.approx(k, rel=1e-10)
    assert s["damping"] == pytest.approx(b, rel=1e-10)


def test_ga_on_virtual_stage_triangle(identified, triangle_record, stage):
    res = identified
    # issue 5: VAF >= 99.7 % (thesis 99.76 %)
    assert res.vaf_percent >= 99.7
    assert res.history.size == 20
    assert np.all(np.diff(res.history) <= 0)  # elitist GA: the best never gets worse
    assert res.evaluations >= 200 * 20
    assert res.physical_problems == []
    true = stage.hysteresis
    m = res.model
    # the stage's own Bouc-Wen is recovered to several %: creep (1 %/decade), the 3rd-order
    # dynamics and the twin's 1 V play ahead of the state are not in the model (measured:
    # alpha 0.641 against 0.6)
    assert m.alpha == pytest.approx(true.alpha, rel=0.10)
    assert m.beta + m.gamma == pytest.approx(true.beta + true.gamma, rel=0.15)  # 0.0777
    assert m.d == pytest.approx(true.d, rel=0.03)
    # held-out amplitude (20 .. 110 V, 3 cycles) predicted with VAF >= 99 %
    held = stage.simulate(signals.triangle(amplitude=45, offset=65, duration=3.0,
                                           cycles=3).values, seed=7)
    assert vaf(held.y, simulate_bouc_wen_model(m, held.u, sample_time=TS)) >= 99.0


def test_same_seed_same_parameters(identified, triangle_record):
    r = triangle_record
    again = identify_bouc_wen(u=r.u, y=r.y, sample_time=TS, seed=0)
    assert again.model == identified.model
    np.testing.assert_array_equal(again.history, identified.history)
    # and the seed matters (small GA, no refinement, so the difference shows)
    small = dict(u=r.u, y=r.y, sample_time=TS, population=40, generations=4, refine=False)
    a, b = identify_bouc_wen(**small, seed=5), identify_bouc_wen(**small, seed=6)
    assert not np.array_equal(a.ga_best, b.ga_best)


def test_recovers_known_model_without_noise():
    # data made by the model itself: the refined fit must find the generating parameters
    u = signals.triangle(duration=1.0, cycles=1).values
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS)
    y = x + 3e-6
    res = identify_bouc_wen(u=u, y=y, sample_time=TS, seed=2, population=60, generations=8,
                            initial_state="virgin")
    m = res.model
    assert res.vaf_percent > 99.999
    # tolerance 1 %: the objective is flat along alpha / (beta + gamma) to ~1e-6
    assert m.alpha == pytest.approx(BW.alpha, rel=0.01)
    assert m.beta == pytest.approx(BW.beta, rel=0.01)
    assert m.gamma == pytest.approx(BW.gamma, rel=0.01)
    assert m.d == pytest.approx(BW.d, rel=0.005)
    assert m.offset == pytest.approx(3e-6, abs=0.02e-6)


def test_fixed_d_and_offset():
    u = signals.triangle(duration=2.0, cycles=1).values
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS)
    res = identify_bouc_wen(u=u, y=x, sample_time=TS, seed=2, population=60, generations=8,
                            d=BW.d, offset=0.0)
    assert res.model.d == BW.d
    assert res.model.offset == 0.0


@pytest.mark.parametrize("kwargs, word", [
    (dict(u=np.linspace(0, 1, 50), y=np.linspace(0, 1, 50)), "samples"),
    (dict(u=np.linspace(0, 150, 500), y=np.linspace(0, 1e-4, 500)), "rises and falls"),
    (dict(u=signals.triangle(duration=0.1).values, y=np.zeros(1000)), "constant"),
])
def test_bad_records(kwargs, word):
    with pytest.raises(ParameterError, match=word):
        identify_bouc_wen(**kwargs, sample_time=TS, population=10, generations=2)


def test_bad_settings(triangle_record):
    r = triangle_record
    with pytest.raises(ParameterError, match="population"):
        identify_bouc_wen(u=r.u, y=r.y, sample_time=TS, population=2)
    with pytest.raises(ParameterError, match="bounds"):
        identify_bouc_wen(u=r.u, y=r.y, sample_time=TS, bounds=(1.0, -1.0))
    with pytest.raises(ParameterError, match="damping"):
        identify_bouc_wen(u=r.u, y=r.y, sample_time=TS, damping=-1.0)


def test_recovers_an_exercised_model():
    # data of an actuator cycled over 0-150 V and back before the record (the virtual stage's
    # rest state): the default initial state must find the generating parameters
    from piezostage.hysteresis import exercised_state

    u = signals.triangle(duration=1.0, cycles=1).values
    h0 = exercised_state(BW, u_min=0.0, u_max=150.0)
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS, h0=h0)
    res = identify_bouc_wen(u=u, y=x, sample_time=TS, seed=2, population=60, generations=8)
    m = res.model
    assert res.vaf_percent > 99.999
    assert m.alpha == pytest.approx(BW.alpha, rel=0.01)  # as for the virgin case above
    assert m.d == pytest.approx(BW.d, rel=0.005)
    assert m.rest_state == pytest.approx(h0, rel=0.01)


def test_generalised_exponent_n2():
    # n = 2: the GA works on w = h / d and converts beta, gamma back (units m^-1 V^-1)
    p = BoucWenParameters(d=1.06e-6, alpha=0.6, beta=0.002 / 1.06e-6, gamma=0.004 / 1.06e-6,
                          n=2.0)
    u = signals.triangle(duration=1.0, cycles=1).values
    x, _ = bouc_wen_structure_response(u, p, **TABLE_3_1, sample_time=TS)
    res = identify_bouc_wen(u=u, y=x, sample_time=TS, n=2.0, seed=1, population=60,
                            generations=8, initial_state="virgin")
    # noiseless self-generated data: 0.1 % (the refinement's tolerance is far tighter)
    assert res.model.beta == pytest.approx(p.beta, rel=1e-3)
    assert res.model.gamma == pytest.approx(p.gamma, rel=1e-3)
    assert res.model.d == pytest.approx(p.d, rel=1e-3)


def test_structure_moment_match_is_third_order_accurate(stage):
    # the matched 2nd-order structure agrees with G / G(0) up to s^2: the error is O(w^3)
    g = stage.nominal_model
    s = structure_from_transfer_function(g, mass=0.1)
    g0 = float(np.real(ct.dcgain(g)))
    h2 = ct.tf([s["stiffness"]], [s["mass"], s["damping"], s["stiffness"]])
    err = [abs(g(1j * w) / g0 - h2(1j * w)) for w in (1.0, 10.0)]
    # a tenfold frequency gives a ~1000-fold error (cubic); 500..2000 allows the s^4 term
    assert 500 < err[1] / err[0] < 2000
    with pytest.raises(ParameterError, match="linear model"):
        structure_from_transfer_function(ct.tf([1.0, 1.0], [1.0]))


@pytest.mark.parametrize("play", [0.0, 1.5])
def test_recovers_a_known_play(play):
    # data made by the model with a play of known half-width ahead of its state (and known
    # alpha, beta, gamma, d, offset), 0.5 um of seeded sensor noise: play="fit" finds them.
    # Tolerances: 0.15 V on the play (noise-limited: measured errors 0.06-0.11 V for plays of
    # 0, 1, 1.5 and 2.5 V on this 2-cycle record; noise-free below 0.001 V), 5 % on the shape
    # parameters (beta off by 3.5 % measured at 1.5 V) and 0.5 % on d (0.03 % measured)
    u = signals.triangle(duration=2.0, cycles=2).values
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS, play=play)
    y = x + 3e-6 + 0.5e-6 * np.random.default_rng(4).standard_normal(u.size)
    res = identify_bouc_wen(u=u, y=y, sample_time=TS, seed=2, population=60, generations=8,
                            play="fit")
    m = res.model
    assert m.play == pytest.approx(play, abs=0.15)
    assert res.settings["play"] == "fit"
    assert m.alpha == pytest.approx(BW.alpha, rel=0.05)
    assert m.beta == pytest.approx(BW.beta, rel=0.05)
    assert m.gamma == pytest.approx(BW.gamma, rel=0.05)
    assert m.d == pytest.approx(BW.d, rel=0.005)
    # the model simulates with its play: the fit's own output is the one reported
    np.testing.assert_allclose(simulate_bouc_wen_model(m, u, sample_time=TS), res.y_model)


def test_play_fixed_and_bad_values():
    u = signals.triangle(duration=1.0, cycles=1).values
    x, _ = bouc_wen_structure_response(u, BW, **TABLE_3_1, sample_time=TS, play=1.0)
    res = identify_bouc_wen(u=u, y=x, sample_time=TS, seed=2, population=60, generations=8,
                            play=1.0, initial_state="virgin")
    assert res.model.play == 1.0
    # the fixed play's lanes kernel equals the per-individual one (the same model)
    assert res.vaf_percent > 99.999
    for bad, word in ((-1.0, "play"), ("wide", "play")):
        with pytest.raises(ParameterError, match=word):
            identify_bouc_wen(u=u, y=x, sample_time=TS, population=10, generations=2,
                              play=bad)
    with pytest.raises(ParameterError, match="play_bounds"):
        identify_bouc_wen(u=u, y=x, sample_time=TS, population=10, generations=2,
                          play="fit", play_bounds=(2.0, 1.0))
    # a search range with a fixed play would be silently unused: refused
    with pytest.raises(ParameterError, match=r"play_bounds.*fixed play"):
        identify_bouc_wen(u=u, y=x, sample_time=TS, population=10, generations=2,
                          play=1.0, play_bounds=(0.0, 2.0))


@pytest.mark.slow
def test_same_numbers_compiled_or_loaded_from_numbas_cache(tmp_path):
    # same seed, same numbers whether the GA's kernels are compiled in the process (a first
    # run) or loaded from numba's cache (every later run): with all fast-math flags on the
    # lanes kernel the quick hysteresis identification's alpha was 0.6470755 compiled and
    # 0.6470716 loaded. Two fresh processes on one empty cache folder; bit for bit
    import os
    import subprocess
    import sys

    code = ("from piezostage.control import identify_hysteresis_on_stage; "
            "from piezostage.stage import VirtualStage; "
            "m = identify_hysteresis_on_stage(VirtualStage(), seed=0, quick=True)"
            ".identification.model; print(m.alpha.hex(), m.beta.hex(), m.gamma.hex(), "
            "m.d.hex(), m.rest_state.hex())")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "PIEZOSTAGE_CACHE_DIR": "off"}
    runs = [subprocess.run([sys.executable, "-c", code], env=env, check=True,
                           capture_output=True, text=True).stdout for _ in range(2)]
    assert any((tmp_path / "numba").rglob("*.nbi"))  # the second run loaded the cache
    assert runs[0] == runs[1]

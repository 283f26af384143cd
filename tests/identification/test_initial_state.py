"""Initial state of a hysteresis record: records that start at rest, mid-range or after
cycling identify without bias (issue 12, point 3)."""

import numpy as np
import pytest

from piezostage import signals
from piezostage.data import Record
from piezostage.hysteresis import bouc_wen_response, exercised_state
from piezostage.identification import (
    TABLE_3_1,
    BoucWenModel,
    identify_bouc_wen,
    identify_prandtl_ishlinskii,
    load_model,
    save_model,
    simulate_bouc_wen_model,
    validate_model,
)

TS = 1e-3  # quasi-static 1 Hz tests: 1 kHz keeps the structure's 6 ms lag and costs little
LO, HI, MID = 0.0, 150.0, 75.0


@pytest.fixture(scope="module")
def truth(stage):
    bw = stage.hysteresis
    return BoucWenModel(**TABLE_3_1, d=bw.d, alpha=bw.alpha, beta=bw.beta, gamma=bw.gamma,
                        offset=3e-6)


def _synthetic(truth, case, seed):
    """A Bouc-Wen record (the model itself plus 10 nm noise) whose first sample is at rest
    after exercise (1 Hz triangle from 0 V), virgin at mid-range (sine from 75 V up) or after
    an irregular cycling history (cosine from 150 V down)."""
    t = np.arange(3000) * TS
    bw = truth.hysteresis
    h_ex = exercised_state(bw, u_min=LO, u_max=HI)
    if case == "rest":
        u, h0 = LO + (HI - LO) * (1 - np.abs(1 - 2 * (t % 1.0))), h_ex
    elif case == "mid-range":
        u, h0 = MID + 75.0 * np.sin(2 * np.pi * t), 0.0
    else:
        _, h = bouc_wen_response(np.array([HI, LO, 110.0, 40.0, HI]), bw, h0=h_ex, u0=LO)
        u, h0 = MID + 75.0 * np.cos(2 * np.pi * t), float(h[-1])
    rng = np.random.default_rng(seed)
    y = simulate_bouc_wen_model(truth, u, sample_time=TS, h0=h0) + rng.normal(0, 10e-9, u.size)
    return Record(t=t, u=u, y=y)


def _check_unbiased(truth, case):
    rec = _synthetic(truth, case, seed=1)
    res = identify_bouc_wen(rec, seed=0, population=40, generations=8)
    assert res.model.initial_state == "fit"
    # the initial state is one more unknown, not a bias: d within 0.2 % (10 nm noise on a
    # 170 um stroke: the estimate's spread is ~1e-4), the output offset within 0.1 um
    assert res.model.d == pytest.approx(truth.d, rel=2e-3)
    assert res.model.offset == pytest.approx(truth.offset, abs=1e-7)
    return res


def test_mid_range_virgin_record_identifies_without_bias(truth):
    res = _check_unbiased(truth, "mid-range")
    # assuming an exercised start instead biases the fit (the complaint), more than
    # the tolerance above: the test can tell the two apart
    rec = _synthetic(truth, "mid-range", seed=1)
    wrong = identify_bouc_wen(rec, seed=0, population=40, generations=8,
                              initial_state="exercised")
    assert abs(wrong.model.d / truth.d - 1) > 2.5e-3
    assert res.vaf_percent > wrong.vaf_percent


@pytest.mark.slow
@pytest.mark.parametrize("case", ["rest", "after cycling"])
def test_rest_and_cycled_records_identify_without_bias(truth, case):
    _check_unbiased(truth, case)


def _twin_records(stage):
    """Twin records whose first sample is: at rest (the twin's exercised rest state at 0 V),
    mid-range (after a ramp from 0 to 75 V), after cycling (3.5 cycles of 0-150 V, ending at
    150 V). The prefix is simulated and cut off: the record starts wherever it left the stage."""
    ts = stage.params.sample_time
    t = np.arange(20000) * ts
    k = np.arange(35000)
    cases = {
        "rest": (np.zeros(0), signals.triangle(duration=2.0, cycles=2).values),
        "mid-range": (np.linspace(LO, MID, 5000), MID + 75.0 * np.sin(2 * np.pi * t)),
        "after cycling": (MID - 75.0 * np.cos(2 * np.pi * k * ts), MID + 75.0 * np.cos(
            2 * np.pi * t)),
    }
    out = {}
    for name, (pre, body) in cases.items():
        r = stage.simulate(np.concatenate([pre, body]), seed=2)
        n = pre.size
        u, y = r.u[n::10], r.y[n::10]
        out[name] = Record(t=np.arange(u.size) * ts * 10, u=u, y=y)
    val = stage.simulate(signals.triangle(duration=2.0, cycles=2).values, seed=9)
    out["validation"] = Record(t=val.t[::10], u=val.u[::10], y=val.y[::10])
    return out


@pytest.fixture(scope="module")
def twin_records(stage):
    return _twin_records(stage)


def test_prandtl_ishlinskii_on_twin_records_from_any_state(twin_records, tmp_path):
    val_rec = twin_records["validation"]
    stroke = np.ptp(val_rec.y)
    for case in ("rest", "mid-range", "after cycling"):
        res = identify_prandtl_ishlinskii(twin_records[case])
        model = res.model
        path = save_model(tmp_path / f"{case}.json", model)
        assert load_model(path).initial_state == "fit"
        val = validate_model(load_model(path), twin_records["validation"])
        # the twin is Bouc-Wen with a play, not PI: 99.9 % leaves room for that model error
        # and is far above the 99.2 % of a biased start (issue 12)
        assert val.vaf_percent > 99.9, case
        assert val.initial_state["initial_state"] == "fit"
        # no bias in gain or offset: the largest error on the full-stroke validation loop is
        # below 3 % of the stroke (measured: 2.4 % at most, the PI-vs-twin model error; a 14 %
        # gain error, the biased d, gives ~7 %)
        assert val.max_error < 0.03 * stroke, case
        assert np.all(model.operator.weights >= 0)


@pytest.mark.slow
def test_bouc_wen_on_twin_records_from_any_state(twin_records):
    ds = {}
    for case in ("rest", "mid-range", "after cycling"):
        res = identify_bouc_wen(twin_records[case], seed=0, population=100, generations=10)
        val = validate_model(res.model, twin_records["validation"])
        assert val.vaf_percent > 99.9, case
        ds[case] = res.model.d
    # d from the three records within 2 % (the twin's play and creep are not in the model;
    # the biased fit of the issue was 14 % off)
    for case, d in ds.items():
        assert d == pytest.approx(ds["rest"], rel=0.02), (case, ds)


def test_validation_states(truth):
    rec = _synthetic(truth, "after cycling", seed=3)
    fitted = validate_model(truth.replace(initial_state="fit"), rec)
    # the state fitted with the true parameters reproduces the record to the noise
    assert fitted.vaf_percent > 99.999
    for mode in ("virgin", "exercised"):
        other = validate_model(truth, rec, initial_state=mode)
        assert other.initial_state["initial_state"] == mode
        assert other.vaf_percent < fitted.vaf_percent


def test_state_at_and_feedforward_use_the_stored_state(truth):
    from piezostage.identification import hysteresis_feedforward

    h_ex = exercised_state(truth.hysteresis, u_min=LO, u_max=HI)
    m = truth.replace(rest_state=h_ex, rest_voltage=LO, initial_state="fit")
    assert m.state_at(LO) == h_ex
    _, h = bouc_wen_response(np.array([60.0]), truth.hysteresis, h0=h_ex, u0=LO)
    assert m.state_at(60.0) == pytest.approx(float(h[-1]), rel=1e-12)
    x = 60e-6 + 30e-6 * np.sin(np.linspace(0, 4 * np.pi, 2000))  # inside the 0-150 V reach
    u = hysteresis_feedforward(m, x, sample_time=TS, dynamics=False)
    # the hysteresis operator from the stored state follows the target (the command is
    # advanced by one sample), to the inverse's Newton tolerance: 2e-11 m, set by the first
    # step from rest at 0 V to ~50 V (200 Heun sub-steps)
    xh, _ = bouc_wen_response(u, truth.hysteresis, h0=h_ex, u0=LO)
    np.testing.assert_allclose(xh[:-2] + m.offset, x[1:-1], rtol=0, atol=2e-11)

"""Identification on data measured by others on real hardware (../shared/data, see its README
and PROVENANCE.md files). The tests skip, saying why, where the folder is absent."""

import json
from pathlib import Path

import numpy as np
import pytest

from piezostage.cli._main import main
from piezostage.data import read_record
from piezostage.identification import (
    estimate_frf,
    fit_transfer_function,
    identify_bouc_wen,
    identify_prandtl_ishlinskii,
    validate_model,
)

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
P885 = DATA / "piezo-p885-micromanipulator"
TWOMASS = DATA / "twomass-motorbench-multisine" / "MultisineTypeA.mat"

needs_p885 = pytest.mark.skipif(not (P885 / "Model_Vi_Do.dat").is_file(),
                                reason=f"measured P-885 data not found at {P885}")
needs_twomass = pytest.mark.skipif(not TWOMASS.is_file(),
                                   reason=f"measured two-mass data not found at {TWOMASS}")

# PROVENANCE.md: col 1 input V, col 5 capacitive sensor um, 200 Hz; the upstream scripts pair
# the Test file's sensor sample with the input one sample earlier
COLUMNS = {"u": "1", "y": "5:um"}


@pytest.fixture(scope="module")
def p885():
    fit = read_record(P885 / "Model_Vi_Do.dat", columns=COLUMNS, sample_time=0.005)
    val = read_record(P885 / "Test_Vi_Do_Di.dat", columns=COLUMNS, sample_time=0.005,
                      lag_samples=1)
    return fit, val


@needs_p885
def test_p885_prandtl_ishlinskii_validates_on_the_minor_loops(p885):
    fit, val = p885
    res = identify_prandtl_ishlinskii(fit)  # 16 play operators, initial state fitted
    assert np.all(res.model.operator.weights >= 0)
    v = validate_model(res.model, val)
    # issue 12: >= 99.7 % on the nested minor loops (measured 99.745 %; a plain 16-operator
    # least-squares PI from the relaxed state gets 99.60 %)
    assert v.vaf_percent >= 99.7
    # the exact inverse of the identified model reproduces the measured input from the
    # model's own output (the feedforward would command this voltage)
    u_back = res.model.inverse().apply(res.y_model)
    np.testing.assert_allclose(u_back, fit.u, atol=1e-9)


@needs_p885
def test_p885_bouc_wen_validates_on_the_minor_loops(p885):
    fit, val = p885
    # a GA of 100 x 10 reaches the same optimum as the thesis's 200 x 20 on this record
    # (VAF equal to 1e-3 points): half the test time
    res = identify_bouc_wen(fit, population=100, generations=10, seed=0)
    v = validate_model(res.model, val)
    assert v.vaf_percent >= 99.7  # issue 12 (measured 99.81 %)
    assert v.initial_state["initial_state"] == "fit"


@needs_p885
def test_p885_cli_column_map(tmp_path, capsys):
    out = tmp_path / "pi.json"
    assert main(["identify", "hysteresis", "--model", "prandtl-ishlinskii", "--data",
                 str(P885 / "Model_Vi_Do.dat"), "--columns", "u=1,y=5:um", "--sample-time-s",
                 "0.005", "--out", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["model"] == "prandtl-ishlinskii" and res["vaf_percent"] > 99.9
    assert main(["identify", "validate", "--model", str(out), "--data",
                 str(P885 / "Test_Vi_Do_Di.dat"), "--columns", "u=1,y=5:um",
                 "--sample-time-s", "0.005", "--lag-samples", "1", "--json"]) == 0
    val = json.loads(capsys.readouterr().out)
    assert val["vaf_percent"] >= 99.7 and val["initial_state"]["initial_state"] == "fit"


@needs_twomass
def test_two_mass_multisine_antiresonance_and_resonance():
    rec = read_record(TWOMASS, columns={"t": "time:us", "u": "iq_adx", "y": "theta_mx"})
    assert len(rec) == 50000 and rec.sample_time == pytest.approx(4e-4, rel=1e-9)
    # 20 periods of 1 s: drop the first (transient), average the other 19; the designed
    # band is 11-250 Hz on a 1 Hz grid
    frf = estimate_frf(rec, periods=20, drop_periods=1, f_min=11.0, f_max=250.0)
    assert frf.method == "periodic" and len(frf) == 239
    assert np.mean(frf.coherence) > 0.99
    # the motor side: rigid body (2 poles) and one antiresonance/resonance pair: 4 poles,
    # 2 zeros, relative weighting (Bode fit), delay estimated; the input is the drive's
    # measured current, not a ZOH command (no half-sample delay assumed)
    fit = fit_transfer_function(frf, 4, n_zeros=2, weighting="relative", delay="auto",
                                zoh=False)
    zf = fit.zero_frequencies / (2 * np.pi)
    pf = fit.natural_frequencies / (2 * np.pi)
    anti = zf[np.argmin(fit.zero_damping_ratios)]
    reson = pf[np.argmin(fit.damping_ratios)]
    # PROVENANCE.md: antiresonance near 55 Hz, resonance near 70 Hz (motor side), its FRF's
    # peak is at 77 Hz; fitted: 54.1 Hz and 76.3 Hz, both lightly damped (< 5 %)
    assert 50.0 <= anti <= 60.0
    assert 70.0 <= reson <= 80.0
    assert fit.zero_damping_ratios.min() < 0.05 and fit.damping_ratios.min() < 0.05

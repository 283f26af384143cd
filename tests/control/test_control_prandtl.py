"""Prandtl-Ishlinskii feedforward (issue 12): a Prandtl-Ishlinskii model file in
track/compare, its exact analytic inverse in place of the Bouc-Wen inverse, from the model's
state at rest; parallel structure (series is refused with a clear error)."""

import json

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.cli._main import main
from piezostage.control import (
    design_tracking,
    identify_hysteresis_on_stage,
    thesis_reference,
    track,
)
from piezostage.identification import identify_prandtl_ishlinskii, save_model


@pytest.fixture(scope="module")
def pi_model(stage):
    # the triangle test of the default design, identified by the convex least-squares fit
    rec = identify_hysteresis_on_stage(stage, seed=0, quick=True).record
    return identify_prandtl_ishlinskii(rec, n_play=16).model


def test_analytic_inverse_is_the_feedforward(stage, pi_model):
    d = design_tracking(stage, hysteresis=pi_model, feedforward_structure="parallel")
    assert d.hysteresis_kind == "prandtl-ishlinskii" and d.hysteresis is None
    assert d.info()["hysteresis_kind"] == "prandtl-ishlinskii"
    ref = thesis_reference("sine", duration=2.0)
    res = track(ref, "pi+ff", design=d, stage=stage, seed=1)
    # an independent check of the inverse: the model's own forward response to the voltage
    # gives back the target. The target is held to what the model reaches between 0 and
    # 150 V (the sine's top, 150 um, asks for more than the identified small-signal gain
    # gives at 150 V), so the amplifier never clips the inverse's voltage
    lo, hi = d.hysteresis_output_range
    x = np.clip(res.r_loop * d.feedforward_scale + d.hysteresis_rest_output, lo, hi)
    assert np.mean((x == lo) | (x == hi)) < 0.2
    y = pi_model.simulate(res.u_ff)  # from its rest state: the record started at 0 V
    np.testing.assert_allclose(y, x, rtol=0, atol=1e-12)  # exact inverse, round-off only


def test_prandtl_ishlinskii_feedforward_cuts_the_sine_error(stage, pi_model):
    d = design_tracking(stage, hysteresis=pi_model, feedforward_structure="parallel")
    ref = thesis_reference("sine")
    m = {c: track(ref, c, design=d, stage=stage, seed=1).metrics for c in ("pi", "pi+ff")}
    # measured 4.59 um against 0.70 um
    assert m["pi+ff"].rms_error < m["pi"].rms_error / 3
    with pytest.raises(ParameterError, match="parallel"):
        design_tracking(stage, hysteresis=pi_model)  # series (the default) is Bouc-Wen only


def test_cli_accepts_a_prandtl_ishlinskii_file(capsys, tmp_path, pi_model):
    path = save_model(tmp_path / "pi.json", pi_model)
    assert main(["track", "--controller", "pi+ff", "--reference", "sine", "--duration", "1",
                 "--hysteresis-model", str(path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["hysteresis_kind"] == "prandtl-ishlinskii"
    assert d["feedforward_structure"] == "parallel"  # --ff-structure auto
    assert d["hysteresis_source"] == f"model file {path}"
    assert d["design_from"] == "plant: identified, hysteresis: user model"
    assert main(["track", "--hysteresis-model", str(path), "--ff-structure", "series"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "--ff-structure" in err and "parallel" in err

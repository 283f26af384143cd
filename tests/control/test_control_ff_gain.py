"""The feedforward's static gain (``feedforward_gain_from``, ``--ff-gain-from``): matched to
the design plant's small-signal DC gain (``"plant"``, the default) or the hysteresis model's
own (``"hysteresis"``, scale 1). Checked on a stage that *is* the design's models, where the
consistent design must track (docs/control.md, "Bouc-Wen feedforward")."""

import dataclasses

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    FEEDFORWARD_GAIN_SOURCES,
    design_models,
    design_tracking,
    ilc_learning_design,
    thesis_reference,
    track,
)
from piezostage.hysteresis import bouc_wen_response
from piezostage.runtime import controller_params
from piezostage.stage import VirtualStage


@pytest.fixture(scope="module")
def models(stage):
    return design_models(stage, seed=0)


@pytest.fixture(scope="module")
def model_stage(stage, models):
    # the twin's DAC, amplifier and sensor with the identified plant's shape and the
    # identified Bouc-Wen model as the actuator (its output d u - h is the position:
    # VirtualStage.from_model), sensor noise off: the design models are the truth here
    return VirtualStage.from_model(models.plant, hysteresis=models.hysteresis,
                                   params=stage.params.replace(noise_rms=0.0))


@pytest.fixture(scope="module")
def hysteresis_design(stage, design):
    return design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                           hysteresis_rest_state=design.hysteresis_rest_state,
                           feedforward_gain_from="hysteresis")


def test_scale_and_series_gain(stage, design, hysteresis_design):
    assert FEEDFORWARD_GAIN_SOURCES == ("plant", "hysteresis")
    p = stage.params
    k0 = design.feedforward_gain
    # "plant" (default): the inverse's voltage over the full range is r / K0, i.e. c is the
    # model's rise over 0-150 V from rest divided by K0 * 150 V (recomputed here: 1.0705)
    ramp = np.linspace(p.voltage_min, p.voltage_max, 2001)
    xh, _ = bouc_wen_response(ramp, design.hysteresis, h0=design.hysteresis_rest_state,
                              u0=p.voltage_min)
    assert design.feedforward_gain_from == "plant"
    assert design.feedforward_scale == pytest.approx((xh[-1] - xh[0]) / (k0 * 150.0),
                                                     rel=1e-12)
    assert 1.05 < design.feedforward_scale < 1.09
    # "hysteresis": c = 1 and the series path's gain is K0 itself, so the PI sees the design
    # plant (the C runtime's parameters)
    h = hysteresis_design
    assert h.feedforward_scale == 1.0 and h.info()["feedforward_gain_from"] == "hysteresis"
    s = controller_params(h, "pi+ff+zpetc").struct
    assert s.ff_scale == 1.0 and s.series_gain == pytest.approx(k0, rel=1e-15)
    # nothing else of the design changes
    assert h.pi.kp == design.pi.kp and h.pi.ki == design.pi.ki
    np.testing.assert_array_equal(h.zpetc_ff.num, design.zpetc_ff.num)
    # the ILC's integral redesign keeps the rule
    assert ilc_learning_design(h, stage).feedforward_scale == 1.0
    with pytest.raises(ParameterError, match="feedforward_gain_from"):
        design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                        feedforward_gain_from="stroke")


def test_consistent_gain_tracks_on_the_models_own_stage(design, hysteresis_design,
                                                         model_stage):
    # on a stage made of the design's own models the series loop with c = 1 is the loop the
    # ZPETC inverts, so the 1 Hz sine is followed to the quantisation level; with c = 1.0705
    # the feedforward drives the stage 7 % too far and the PI must take it back. Measured
    # (true RMS error, noise off): 8.9 nm against 319 nm
    ref = thesis_reference("sine")
    consistent = track(ref, "pi+ff+zpetc", design=hysteresis_design, stage=model_stage).metrics
    plant = track(ref, "pi+ff+zpetc", design=design, stage=model_stage).metrics
    assert consistent.rms_error_true < 30e-9
    assert plant.rms_error_true > 200e-9


def test_consistent_gain_halves_the_staircase_overshoot(stage, design, hysteresis_design):
    # on the twin (noise on, seed 0), behind the default ZVD shaper: PI+FF 6.2 % -> 2.9 %,
    # PI+FF+ZPETC 3.0 % -> 2.2 % (measured); the VAF moves by -0.002 / -0.007 points
    ref = thesis_reference("staircase")
    for ctl in ("pi+ff", "pi+ff+zpetc"):
        a = track(ref, ctl, design=design, stage=stage, seed=0).metrics
        b = track(ref, ctl, design=hysteresis_design, stage=stage, seed=0).metrics
        assert b.overshoot_percent < 0.8 * a.overshoot_percent
        assert abs(b.vaf_percent - a.vaf_percent) < 0.02


def test_the_same_run_with_the_scale_replaced(stage, design, hysteresis_design):
    # the rule only sets feedforward_scale: the design with the scale replaced by hand runs
    # the same loop to the last bit
    ref = thesis_reference("staircase", duration=2.0)
    by_hand = dataclasses.replace(design, feedforward_scale=1.0,
                                  feedforward_gain_from="hysteresis")
    a = track(ref, "pi+ff+zpetc", design=hysteresis_design, stage=stage, seed=3)
    b = track(ref, "pi+ff+zpetc", design=by_hand, stage=stage, seed=3)
    np.testing.assert_array_equal(a.u, b.u)

"""The Bouc-Wen inverse in series with the PI (the default feedforward structure): the
compiled in-loop inverse against the offline one, and what it changes on the staircase (docs/control.md, "Feedforward structure")."""

import dataclasses

import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    DiscretePI,
    LoopSettings,
    design_tracking,
    run_closed_loop,
    thesis_reference,
    track,
)
from piezostage.hysteresis import bouc_wen_response, invert_bouc_wen
from piezostage.runtime import controller_params


def _x_target(design, stage, r):
    bw, p = design.hysteresis, stage.params
    return r * design.feedforward_scale + bw.d * p.voltage_min - design.hysteresis_rest_state


def test_in_loop_inverse_is_the_offline_inverse(stage, design):
    # with the PI switched off the C runtime's series inverse commands the voltage whose
    # forward response is the target, and (a second implementation of the same solve, in
    # another language) exactly the offline numba inverse: equal to round-off, play and
    # clamping included
    p = stage.params
    r = thesis_reference("sine", duration=1.0).values
    x_ff = _x_target(design, stage, r)
    off = DiscretePI(kp=0.0, ki=0.0, sample_time=p.sample_time, method="tustin", w1=0.5, w0=0.5)
    settings = LoopSettings(pi=off, anti_windup="none", tracking_time=1.0,
                            u_min=p.voltage_min, u_max=p.voltage_max)
    bare = dataclasses.replace(design, settings=settings, shaper=None)
    run = run_closed_loop(stage, r, controller_params(bare, "pi+ff"), seed=0)
    u_series = run.u
    # independent of both inverses: the forward Bouc-Wen operator driven by the C runtime's
    # commands (the controller's forward model, integration="exact": the exact branch
    # solution the runtime inverts, not the twin's Heun sub-steps) gives back the target wherever the command is inside the amplifier's range
    # (84 % of the sine; measured 5e-20 m: the Newton solve to round-off; atol 1e-15 m,
    # 1e-11 of the 150 um target), and the command sits on a rail only where the target is
    # beyond what the rail's voltage gives (the sine's foot under the rest position, its top
    # above the identified model's reach at 150 V)
    uc = run.u_command
    x_fwd, _ = bouc_wen_response(uc, design.hysteresis, h0=design.hysteresis_rest_state,
                                 u0=p.voltage_min, play=design.hysteresis_play,
                                 du_max=controller_params(bare, "pi+ff").struct.bw_du_max,
                                 integration="exact")
    inside = (uc > p.voltage_min) & (uc < p.voltage_max)
    assert inside.mean() > 0.8
    np.testing.assert_allclose(x_fwd[inside], x_ff[inside], rtol=0, atol=1e-15)
    low, high = uc == p.voltage_min, uc == p.voltage_max
    assert np.all(low | high | inside)
    assert np.all(x_ff[low] < x_fwd[low] + 1e-15) and np.all(x_ff[high] > x_fwd[high] - 1e-15)
    u_offline = invert_bouc_wen(x_ff, design.hysteresis, h0=design.hysteresis_rest_state,
                                u0=p.voltage_min, play=design.hysteresis_play,
                                u_min=p.voltage_min, u_max=p.voltage_max,
                                integration="exact")
    # the stage's 16-bit DAC and slew limit sit after the command: compare through them
    # by running the offline voltages open loop through the same amplifier model
    np.testing.assert_allclose(u_series, stage.simulate(u_offline, seed=0).u, atol=1e-9)


def test_series_removes_the_reversal_dip(stage, design):
    # parallel: the integrator still holds the rising branch's correction at the reversal
    # (120 -> 90 um) and the stage dips below 90 um (seed 1, identified design: 11.3 % of
    # the step); series: the inverse's state follows the command (5.1-5.5 %, seeds 0-4)
    parallel = dataclasses.replace(design, feedforward_structure="parallel")
    ref = thesis_reference("staircase")
    ms = track(ref, "pi+ff", design=design, stage=stage, seed=1).metrics
    mp = track(ref, "pi+ff", design=parallel, stage=stage, seed=1).metrics
    assert mp.overshoot_percent > 8
    assert ms.overshoot_percent < 0.7 * mp.overshoot_percent
    # (settling is not compared: with the identified plain operator both settle at the PI
    # loop's pace after the reversals, 99-106 ms)


def test_bad_structure_is_refused(stage):
    with pytest.raises(ParameterError, match="feedforward_structure"):
        design_tracking(stage, feedforward_structure="cascade")
    for bad in (-1.0, float("nan"), 20.0):  # the play is a half-width, at most 10 % of 150 V
        with pytest.raises(ParameterError, match="hysteresis_play"):
            design_tracking(stage, hysteresis=stage.hysteresis, hysteresis_play=bad)


def test_cli_reports_structure_and_ringing(capsys):
    import json

    from piezostage.cli._main import main

    assert main(["track", "--reference", "staircase", "--duration", "2.7", "--controller",
                 "pi+ff", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feedforward_structure"] == "series"
    assert out["hysteresis_play"] == 0.0  # the identified plain operator has no play
    assert out["shaper"]["kind"] == "zvd"  # "auto" on the 132 Hz pair
    assert 0.0 < out["ringing_percent"] < 10.0  # measured 2.9 %
    assert main(["compare", "--ff-structure", "cascade"]) == 2
    assert "--ff-structure" in capsys.readouterr().err

"""TrackingResult.u_ff in series is computed when first read: the same array as the
controller model's inverse of the feedforward target, and it survives copies and pickling."""

import dataclasses
import pickle

import numpy as np
import pytest

from piezostage.control import thesis_reference, track
from piezostage.hysteresis import invert_bouc_wen
from piezostage.runtime import controller_params


def test_series_u_ff_is_deferred_and_is_the_inverse_of_the_target(stage, design):
    ref = thesis_reference("sine", duration=0.3)
    res = track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=0)
    assert callable(res.__dict__["_deferred_u_ff"])  # not computed by the run
    s = controller_params(design, "pi+ff+zpetc").struct
    # the target the series inverse sees with the PI output set to 0 (LoopRun.u_ff's
    # definition), inverted on the controller's model (integration="exact")
    x_ff = s.ff_scale * res.r_loop + s.ff_offset
    p = stage.params
    expected = invert_bouc_wen(x_ff, design.hysteresis, h0=s.bw_h0, u0=s.bw_q0,
                               u_min=p.voltage_min, u_max=p.voltage_max, du_max=s.bw_du_max,
                               play=s.bw_play, integration="exact")
    copy = dataclasses.replace(res, seed=5)
    restored = pickle.loads(pickle.dumps(res))
    u_ff = res.u_ff
    assert isinstance(u_ff, np.ndarray) and res.u_ff is u_ff  # computed once, then kept
    np.testing.assert_array_equal(u_ff, expected)  # the same function on the same inputs
    np.testing.assert_array_equal(copy.u_ff, expected)
    np.testing.assert_array_equal(restored.u_ff, expected)
    assert not callable(track(ref, "pi", design=design, stage=stage).__dict__["_deferred_u_ff"])


def test_time_axis_is_deferred_and_gives_the_same_metrics(stage, design):
    # the run's t is filled only when read: k Ts exactly (an independent arange), and the
    # metrics computed from Ts alone equal those from the whole time axis, bit for bit
    # (tracking_metrics uses t[1] - t[0] = Ts - 0 exactly)
    from piezostage._errors import ParameterError
    from piezostage.metrics import tracking_metrics

    ref = thesis_reference("staircase", duration=0.6)
    res = track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=1)
    assert callable(res.__dict__["_deferred_t"])
    ts = stage.params.sample_time
    np.testing.assert_array_equal(res.t, np.arange(res.r.size) * ts)
    lead = design.shaper.advance_steps if design.shaper is not None else 0
    kw = dict(lead_steps=lead, resonance_frequency=design.resonance_frequency)
    from_axis = tracking_metrics(res.t, res.r, res.y, res.y_true, **kw)
    from_ts = tracking_metrics(ts, res.r, res.y, res.y_true, **kw)
    assert from_axis == from_ts == res.metrics
    for bad in (0.0, -1e-4, float("nan")):
        with pytest.raises(ParameterError, match=r"^t = .* s is invalid"):
            tracking_metrics(bad, res.r, res.y, res.y_true)

"""Fixtures of the control tests: the default tracking design (spec PI, both ZPETC filters,
ZVD shaper, series inverse), designed like every default from models identified on the
virtual stage (chirp -> 3rd-order fit, triangle -> Bouc-Wen GA, seed 0), and the thesis's
literal structure (no shaper, the inverse's voltage added in parallel); built once per
session (the identification and the PI search take seconds)."""

import numpy as np
import pytest

from piezostage.control import TrackingOptions, design_tracking


@pytest.fixture(scope="session")
def mode(stage):
    """The twin's lightly damped pole pair (omega_n [rad/s], zeta): the shapers' test mode."""
    from piezostage.control import lightly_damped_pair

    return lightly_damped_pair(stage.nominal_model)


@pytest.fixture(scope="session")
def design(stage):
    d = design_tracking(stage)
    assert d.design_from == "identified"
    return d


@pytest.fixture(scope="session")
def literal_design(stage):
    return design_tracking(stage, TrackingOptions(shaper="none", feedforward_structure="parallel"))


@pytest.fixture(scope="session")
def identified_design(stage):
    """The tracking design from models identified on the twin, as a user would on hardware
    (contract C): a 30 s log chirp (1-150 Hz) -> FFT FRF -> 3rd-order transfer function, and
    the triangle test -> Bouc-Wen by GA (identified_hysteresis). About 6 s."""
    from piezostage import signals
    from piezostage.control import identified_hysteresis
    from piezostage.data import Record
    from piezostage.identification import estimate_frf, fit_transfer_function

    resp = stage.simulate(signals.log_chirp(duration=30.0).values, seed=0)
    frf = estimate_frf(Record(t=resp.t, u=resp.u, y=resp.y), method="fft", f_min=1.0,
                       f_max=150.0)
    fit = fit_transfer_function(frf, 3)
    hyst, source = identified_hysteresis(stage, seed=0)
    return design_tracking(stage, plant=fit.model, plant_source="identified 3rd-order fit "
                           "(30 s chirp)", hysteresis=hyst, hysteresis_source=source)


def assert_settles_at(t, y, settling_time, band=0.02):
    """The settling time as its definition, on an independent response: inside the band from
    ``settling_time`` on, outside it one sample before. Not compared as a number: the spec
    search ends where a ripple peak of the approach touches the band's edge (measured 1e-8
    inside it), so a response 6e-7 away (python-control's against ours) can read a settling
    time one ripple period (6 ms) later; 1e-6 on the response is that agreement."""
    k = int(round(settling_time / (t[1] - t[0])))
    assert np.max(np.abs(1.0 - y[k:])) <= band + 1e-6
    assert abs(1.0 - y[k - 1]) > band - 1e-6


def assert_rises_at(t, y, rise_time, limits=(0.1, 0.9), tol=1e-6):
    """The 10-90 % rise time as its definition, on an independent response (as
    :func:`assert_settles_at`): between the first crossings of the limits read ``tol`` lower
    and higher on the response, one sample either way. Not compared as a number: a ringing peak
    of the rise can touch the upper limit (python-control's response 4e-7 above 0.9 at 33.7 ms
    where ours, 4.5e-7 lower, stays below until 39.4 ms: 5.7 ms apart on one processor's
    identified plant), and 1e-6 on the response is the two simulations' agreement."""
    ts = t[1] - t[0]

    def first(level):
        return t[np.argmax(y >= level)]

    (lo, hi) = limits
    shortest = first(hi - tol) - first(lo + tol)
    longest = first(hi + tol) - first(lo - tol)
    assert shortest - 1.5 * ts <= rise_time <= longest + 1.5 * ts

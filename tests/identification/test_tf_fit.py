"""Transfer-function fitting on known plants (with noise) and on the virtual stage."""

import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage.identification import (
    FrequencyResponse,
    estimate_frf,
    fit_orders,
    fit_transfer_function,
    select_order,
)

F = np.geomspace(1.0, 300.0, 600)
W1, W2 = 2 * np.pi * 40, 2 * np.pi * 120


def _noisy(frf, rel, seed):
    rng = np.random.default_rng(seed)
    n = rng.standard_normal(frf.response.size) + 1j * rng.standard_normal(frf.response.size)
    return FrequencyResponse(frequency=frf.frequency,
                             response=frf.response * (1 + rel / np.sqrt(2) * n),
                             coherence=frf.coherence, method="fft", sample_time=float("nan"))


def _match(found, true, tol):
    """Every true root has a found root within tol * |root| (one-to-one, sorted pairing)."""
    found = sorted(found, key=lambda r: (abs(r), r.imag))
    true = sorted(true, key=lambda r: (abs(r), r.imag))
    assert len(found) == len(true)
    for a, b in zip(found, true, strict=True):
        assert abs(a - b) <= tol * abs(b), (a, b)


def test_third_order_eq31_with_noise(analytic_frf):
    num, den = [0.39, 108.6, 4.9e5], [1.0, 635.8, 7.6e5, 3.4e8]
    frf = _noisy(analytic_frf(num, den, F), 0.01, 0)
    fit = fit_transfer_function(frf, 3, delay=0.0)
    # 1 % complex noise on 600 points: roots within 1 % (a 2-parameter shift would cost far
    # more than the noise floor of the cost function)
    _match(fit.poles, np.roots(den), 0.01)
    _match(fit.zeros, np.roots(num), 0.01)
    assert abs(fit.phase_offset) < np.radians(0.5)
    assert fit.fit_percent > 98.5  # 100 (1 - noise / signal) = 99 % for 1 % noise


def test_fourth_order_two_resonances(analytic_frf):
    # two resonances (40 Hz, zeta 0.05; 120 Hz, zeta 0.02) and an anti-resonance at 80 Hz
    den = np.polymul([1, 2 * 0.05 * W1, W1**2], [1, 2 * 0.02 * W2, W2**2])
    wz = 2 * np.pi * 80
    num = 3e-6 * W1**2 * W2**2 / wz**2 * np.array([1, 2 * 0.03 * wz, wz**2])
    frf = _noisy(analytic_frf(num, den, F), 0.02, 1)
    fit = fit_transfer_function(frf, 4, n_zeros=2, delay=0.0, weighting="relative")
    _match(fit.poles, np.roots(den), 0.02)  # 2 % noise: roots within 2 %
    _match(fit.zeros, np.roots(num), 0.02)
    lower = fit_transfer_function(frf, 2, n_zeros=0, delay=0.0, weighting="relative")
    assert lower.fit_percent < fit.fit_percent - 20


def test_non_minimum_phase_zero(analytic_frf):
    # G = (1 - s / z) w^2 / (s^2 + 2 zeta w s + w^2), zero at +2 pi 60 rad/s
    z = 2 * np.pi * 60
    num = np.array([-1 / z, 1.0]) * W1**2
    den = [1, 2 * 0.1 * W1, W1**2]
    frf = _noisy(analytic_frf(num, den, F), 0.01, 2)
    fit = fit_transfer_function(frf, 2, n_zeros=1, delay=0.0, weighting="relative",
                                fit_phase_offset=False)
    _match(fit.zeros, [z + 0j], 0.01)
    _match(fit.poles, np.roots(den), 0.01)
    forced = fit_transfer_function(frf, 2, n_zeros=1, delay=0.0, weighting="relative",
                                   fit_phase_offset=False, min_phase=True)
    assert np.all(forced.zeros.real < 0)
    # a minimum-phase zero has the right |G| but 180 deg of phase missing at high frequency
    assert forced.fit_percent < fit.fit_percent - 20


def test_time_unit_invariance(analytic_frf):
    num, den = [0.39, 108.6, 4.9e5], [1.0, 635.8, 7.6e5, 3.4e8]
    frf = _noisy(analytic_frf(num, den, F), 0.01, 3)
    fit_s = fit_transfer_function(frf, 3, delay=0.0)
    # the same data with time in ms: frequencies (in 1/ms) are 1000 x smaller
    frf_ms = FrequencyResponse(frequency=frf.frequency / 1000, response=frf.response,
                               coherence=frf.coherence, method="fft", sample_time=float("nan"))
    fit_ms = fit_transfer_function(frf_ms, 3, delay=0.0)
    # the axis is normalised by its geometric mean, so the fits are the same problem:
    # identical to round-off (1e-6 relative covers the optimiser's stopping tolerance)
    assert fit_ms.fit_percent == pytest.approx(fit_s.fit_percent, rel=1e-6)
    np.testing.assert_allclose(np.sort_complex(fit_ms.poles * 1000), np.sort_complex(fit_s.poles),
                               rtol=1e-6)
    assert fit_ms.dc_gain == pytest.approx(fit_s.dc_gain, rel=1e-6)


def test_stable_and_dc_gain_constraints(analytic_frf):
    # an unstable plant: unconstrained fit finds the RHP pole, --stable moves it left
    den = [1, -2 * 0.05 * W1, W1**2]
    frf = analytic_frf([W1**2], den, F)
    free = fit_transfer_function(frf, 2, n_zeros=0, delay=0.0, stable=False,
                                 fit_phase_offset=False, weighting="relative")
    assert np.all(free.poles.real > 0)
    assert free.fit_percent > 99.9
    stable = fit_transfer_function(frf, 2, n_zeros=0, delay=0.0, stable=True,
                                   fit_phase_offset=False, weighting="relative")
    assert np.all(stable.poles.real < 0)
    num, den = [0.39, 108.6, 4.9e5], [1.0, 635.8, 7.6e5, 3.4e8]
    frf = _noisy(analytic_frf(num, den, F), 0.02, 4)
    fixed = fit_transfer_function(frf, 3, delay=0.0, dc_gain=1.5e-3)
    assert fixed.dc_gain == pytest.approx(1.5e-3, rel=1e-12)


def test_virtual_stage_third_order_recovers_eq31(chirp_record, stage):
    r = chirp_record
    frf = estimate_frf(u=r.u, y=r.y, sample_time=1e-4, method="fft", f_min=1.0, f_max=150.0)
    # the twin's hysteresis adds a constant phase lag to the chirp FRF that no rational model
    # holds: the (off by default) constant-phase term takes it, else the real pole comes out low
    fits = fit_orders(frf, (2, 3, 4), fit_phase_offset=True)
    third = fits[1]
    assert third.plant.phase_lag == pytest.approx(-third.phase_offset) and third.plant.phase_lag > 0
    true = stage.shape_model
    # issue 5: the 3rd-order fit recovers the stage's poles and zeros within 3 %
    _match(third.poles, true.poles(), 0.03)
    _match(third.zeros, true.zeros(), 0.03)
    # and the 2nd-order fit is visibly worse (Fig. 3.6)
    assert fits[0].fit_percent < third.fit_percent - 10
    assert select_order(fits) == 3


@pytest.mark.parametrize("order", [0, 9, -1])
def test_orders_out_of_range(order, analytic_frf):
    frf = analytic_frf([1.0], [1.0, 1.0], F)
    with pytest.raises(ParameterError, match="order"):
        fit_transfer_function(frf, order)


def test_bad_weighting_and_too_few_points(analytic_frf):
    frf = analytic_frf([1.0], [1.0, 1.0], F)
    with pytest.raises(ParameterError, match="weighting"):
        fit_transfer_function(frf, 2, weighting=np.ones(3))
    with pytest.raises(ParameterError, match="weighting"):
        fit_transfer_function(frf, 2, weighting="pem")
    short = analytic_frf([1.0], [1.0, 1.0], F[:5])
    with pytest.raises(ParameterError, match="points"):
        fit_transfer_function(short, 3)


@pytest.mark.slow
def test_full_300s_chirp_thesis_procedure(stage):
    # the thesis's record: 1-150 Hz in 300 s, 3e6 samples, full-point FFT (44 701 lines)
    from piezostage import signals

    r = stage.simulate(signals.log_chirp(duration=300.0).values, seed=11)
    frf = estimate_frf(u=r.u, y=r.y, sample_time=1e-4, method="fft", f_min=1.0, f_max=150.0)
    assert len(frf) > 44_000
    # the hysteresis's constant phase lag fitted beside the model (off by default)
    fits = fit_orders(frf, (2, 3, 4), fit_phase_offset=True)
    # 7.5x the test record: the 3rd-order roots within 0.5 % (measured: 0.1 %)
    _match(fits[1].poles, stage.shape_model.poles(), 0.005)
    _match(fits[1].zeros, stage.shape_model.zeros(), 0.005)
    assert select_order(fits) == 3

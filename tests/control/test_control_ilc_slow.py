"""The issue's ILC targets on the virtual stage, with the default design (models identified on
the twin: no twin truth in the design), marked slow. Where a target is not met the test asserts what is measured
and the comment says why (docs/control.md, "Iterative learning control")."""

import itertools

import numpy as np
import pytest

from piezostage.control import (
    design_models,
    design_tracking,
    learn_ilc,
    sine_band,
    thesis_reference,
    track,
)
from piezostage.stage import StageParameters, VirtualStage

pytestmark = pytest.mark.slow


def _shifted_resonance(den, factor):
    # the stage's complex pole pair moved by `factor` (same damping), the real pole kept
    roots = np.roots(den)
    pair = roots[np.abs(roots.imag) > 0] * factor
    real = roots[np.abs(roots.imag) == 0]
    return tuple(float(c) for c in np.real(np.poly(np.concatenate([real, pair]))))


@pytest.fixture(scope="module")
def sine_ilc(stage, design):
    return learn_ilc(thesis_reference("sine"), "pi+ff+zpetc", design=design, stage=stage,
                     iterations=10, seed=0)


@pytest.fixture(scope="module")
def sine_integral(stage, design):
    # the learning configuration for the sine target: the servo on, its proportional path
    # off (ilc_learning_design), Q at 20 Hz (the play's reversals need the harmonics up to
    # 20 Hz: at 10 Hz 72 nm off the rail; at 40 Hz more noise is learned, 52 nm), the error
    # at the 0 V rail masked (the default)
    return learn_ilc(thesis_reference("sine"), "pi+ff+zpetc", design=design, stage=stage,
                     iterations=10, seed=0, feedback="integral", cutoff_frequency=20.0)


def test_sine_reaches_the_measured_vaf_target(sine_ilc, sine_integral):
    # target: VAF >= 99.988 % measured within 10 trials (the sensor's 0.5 um alone caps it
    # at 99.991 %). Measured: design PI 99.980 % -> 99.9897 % at trial 2; integral feedback
    # 99.9865 % -> 99.9901 % at trial 2
    for res in (sine_ilc, sine_integral):
        its = res.iterations
        assert len(its) <= 10
        assert max(it.vaf_percent for it in its) >= 99.988
        assert its[0].vaf_percent < 99.988


def test_sine_true_error_with_the_design_pi(sine_ilc):
    its = sine_ilc.iterations
    # with the design's PI (kp and ki) the true error stops at ~180 nm: the proportional
    # path puts the sensor noise on the stack at every frequency, and the hysteresis and play
    # turn it into wander that differs from trial to trial. Measured: 567 nm -> 181-201 nm
    # from trial 2 on; in-band floor 82 nm (integral feedback: 23 nm)
    best_true = min(it.rms_error_true for it in its)
    assert best_true < 0.4 * its[0].rms_error_true
    assert best_true > 120e-9
    assert sine_ilc.inband_noise_floor > 50e-9


def test_sine_with_integral_feedback(sine_integral, stage):
    res = sine_integral
    f = res.final
    e = f.r - f.y_true
    rail = f.u_command <= stage.params.voltage_min
    # the in-band noise floor with the proportional path off: 23 nm measured (82 nm with it)
    assert res.inband_noise_floor < 40e-9
    # true RMS <= 50 nm over the whole record: NOT met, 173 nm. The sine's bottom (0 um) is
    # out of reach: the amplifier sits at 0 V for 4.4 % of the record with the stage 0.8 um
    # RMS above the reference (test_sine_bottom_is_out_of_reach). Off the rail the true RMS
    # is 47.9 nm (seeds 0, 1, 2: 47.9, 50.2, 48.5 nm), where the reference is >= 5 um 40.5 nm
    # (seeds 0-2: 40.5-42.1 nm)
    assert 0.02 < rail.mean() < 0.08
    assert float(np.sqrt(np.mean(e[rail] ** 2))) > 0.5e-6
    assert float(np.sqrt(np.mean(e**2))) > 120e-9
    assert float(np.sqrt(np.mean(e[~rail] ** 2))) < 55e-9  # seed 1 measured 50.2 nm
    assert float(np.sqrt(np.mean(e[f.r >= 5e-6] ** 2))) < 50e-9


def test_sine_bottom_is_out_of_reach(sine_integral, stage):
    # the lowest voltage the amplifier gives, 0 V, held from 0.1 s before to 0.1 s after each
    # of the sine's minima (t = 1, 2, 3, 4 s) in the learned run's command: the stage is still
    # 0.72-1.15 um above 0 um at the minima (measured), the creep charged by the 75 um mean
    # position holding it up. No admissible command reaches the reference there.
    uc = sine_integral.final.u_command.copy()
    ts = stage.params.sample_time
    bottoms = [round(t / ts) for t in (1.0, 2.0, 3.0, 4.0)]
    half = round(0.1 / ts)
    for k in bottoms:
        uc[k - half:k + half] = stage.params.voltage_min
    y = stage.simulate(uc, seed=1).y_true
    assert min(y[k] for k in bottoms) > 0.5e-6


def test_inside_the_stroke(stage, design):
    # the same 1 Hz sine 5 um inside both ends of the stroke (5 to 145 um: the command never
    # sits at a rail), learnt as in sine_integral: the true error falls below 50 nm after the
    # first 0.1 s (the 5 um start jump from rest, which no loop follows). Measured 42.9 nm
    # (seed 0), VAF 99.9887 %
    from piezostage.signals import sine

    ref = sine(frequency=1.0, amplitude=70e-6, offset=75e-6, duration=5.0).values
    res = learn_ilc(ref, "pi+ff+zpetc", design=design, stage=stage, iterations=10, seed=0,
                    feedback="integral", cutoff_frequency=20.0)
    assert not np.any(res.final.u_command <= stage.params.voltage_min)
    e_true = (res.final.r - res.final.y_true)[1_000:]
    assert np.sqrt(np.mean(e_true**2)) < 50e-9
    # the sensor noise alone caps this 140 um p-p sine's VAF at 99.9898 %; 99.985 % leaves
    # room for 0.3 um of true error
    assert res.final.metrics.vaf_percent > 99.985


@pytest.mark.parametrize("which", ["design", "integral"])
def test_sine_convergence(sine_ilc, sine_integral, which):
    res = sine_ilc if which == "design" else sine_integral
    its = res.iterations
    n = res.final.r.size
    # the measured RMS never grows by more than the noise: the in-band floor (the measured
    # non-repeatable error) added in quadrature, plus 3 standard deviations of the difference
    # of two RMS of independent white noise over n samples (sigma / sqrt(n), 2.3 nm here)
    chance = 3.0 * res.noise_rms / np.sqrt(n)
    for a, b in itertools.pairwise(its):
        assert b.rms_error <= np.hypot(a.rms_error, res.inband_noise_floor) + chance


def test_staircase(stage, design):
    res = learn_ilc(thesis_reference("staircase"), "pi+ff", design=design, stage=stage,
                    iterations=10, seed=0)
    its = res.iterations
    # behind the default (centroid-advanced ZVD) shaper the VAF cannot reach 99.95 %
    # (test_control_ilc.py::test_zvd_shaper_caps_the_staircase_vaf). Measured: 99.938 % /
    # 5.8 % without learning, 99.938-99.941 % / 5.9-6.7 % with it
    assert max(it.vaf_percent for it in its) >= its[0].vaf_percent - 0.002
    assert max(it.overshoot_percent for it in its) < 8.0


@pytest.fixture(scope="module")
def zero_phase_design(stage, design):
    # the same identified models, the zero-phase ZV shaper (docs/control.md, "Input shaping")
    # and the feedforward's gain from the hysteresis model (scale 1: the identified model's
    # output is the position; "Bouc-Wen feedforward")
    return design_tracking(stage, plant=design.plant, hysteresis=design.hysteresis,
                           hysteresis_rest_state=design.hysteresis_rest_state, shaper="zv",
                           shaper_phase="zero", feedforward_gain_from="hysteresis")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_staircase_behind_the_zero_phase_shaper(stage, zero_phase_design, seed):
    # target VAF >= 99.95 % with overshoot <= 1 %: the VAF is met, the overshoot NOT.
    # PI+FF+ZPETC, Q at 120 Hz (the shaped corner's content reaches the resonance; at 60 Hz
    # 99.952 %). Measured (seeds 0, 1, 2): first trial 99.9484 / 99.9485 / 99.9486 %,
    # overshoot 2.6 / 1.8 / 1.9 %; learned 99.9540 / 99.9535 / 99.9528 % (margin 0.003-0.004
    # points), overshoot 2.3 / 2.9 / 1.8 % (the plant-matched scale c = 1.0705: 99.9536-99.9540
    # %, 2.8-3.0 %). The overshoot stays above the noise floor of its metric
    # (test_staircase_overshoot_floors)
    res = learn_ilc(thesis_reference("staircase"), "pi+ff+zpetc", design=zero_phase_design,
                    stage=stage, iterations=10, seed=seed, cutoff_frequency=120.0)
    m = res.final.metrics
    assert m.vaf_percent >= 99.95
    assert res.iterations[0].vaf_percent < m.vaf_percent
    assert 1.0 < m.overshoot_percent < 3.5


def _worst_level_percent(r, y, lead):
    # the overshoot metric's own loop (metrics.tracking_metrics) on a deviation y from r:
    # the largest excursion past each level in the step's direction, percent of the step
    jumps = np.flatnonzero(np.diff(r)) + 1
    bounds = [*jumps, r.size]
    worst = 0.0
    for a, b in itertools.pairwise(bounds):
        b = b - lead if b < r.size else b
        step = r[a] - r[a - 1]
        worst = max(worst, 100.0 * float(np.max(np.sign(step) * (y[a:b] - r[a:b]))) / abs(step))
    return worst


def test_staircase_overshoot_floors(stage, zero_phase_design):
    # why the 1 % overshoot is out of reach on the twin with the design PI, measured without
    # learning (PI+FF+ZPETC behind the zero-phase ZV shaper, c = 1):
    ref = thesis_reference("staircase")
    r, lead = ref.values, zero_phase_design.shaper.advance_steps
    d = zero_phase_design
    # (1) the noise alone: the design PI's kp puts the 0.5 um sensor noise on the stack and the
    # true position wanders 83 nm RMS in a dwell; its largest excursion past a level over the
    # record (the run of one seed less the mean of ten) is 1.02-1.46 % of the 30 um step
    # (median 1.13 %), whatever the deterministic response
    ys = np.array([track(ref, "pi+ff+zpetc", design=d, stage=stage, seed=s).y_true
                   for s in range(10)])
    mean = ys.mean(axis=0)
    noise_only = [_worst_level_percent(r, r + y - mean, lead) for y in ys]
    assert min(noise_only) > 0.9
    assert np.median(noise_only) > 1.0
    # (2) the deterministic part, noise off (the same design): 1.36 % (at the 120 -> 90 um
    # reversal, 9.5 ms after the corner), from the identified models' errors: on a stage
    # made of the design's own models (noise off) it is 0.81 % at most, the slew limit and
    # the 0 V rail where the ZPETC's voltage swings at the corners
    quiet = VirtualStage(stage.params.replace(noise_rms=0.0))
    det = track(ref, "pi+ff+zpetc", design=d, stage=quiet, seed=0).metrics.overshoot_percent
    assert 1.0 < det < 2.0
    models = design_models(stage, seed=0)
    own = VirtualStage.from_model(models.plant, hysteresis=models.hysteresis,
                                  params=stage.params.replace(noise_rms=0.0))
    own_os = track(ref, "pi+ff+zpetc", design=d, stage=own, seed=0).metrics.overshoot_percent
    assert 0.3 < own_os < 1.0


def test_sine_centred_in_the_reachable_band(stage, design):
    # target: true RMS <= 50 nm within 10 trials. The 150 um p-p sine centred in the band a
    # full-range 1 Hz sine reaches (sine_band: 1.35-152.01 um over 5 s, centre 76.68 um):
    # the command never sits at a rail. Learnt with the integral feedback and the harmonic
    # gain (the learned noise averages out); Q at 60 Hz. Measured (seeds 0, 1, 2): best
    # trial 46.6 / 48.3 / 46.5 nm over the whole record, 34-35 nm after the first second (the
    # first 0.1 s holds the 1.68 um start from rest: 350-410 nm there with the constant gain);
    # VAF 99.991 %. The constant gain (Q 20 Hz): 65-72 nm at the trial it picks (57-101 nm
    # trial to trial)
    band = sine_band(stage, periods=5, seed=0)
    ref = thesis_reference("sine", offset=band.centre)
    res = learn_ilc(ref, "pi+ff+zpetc", design=design, stage=stage, iterations=10, seed=0,
                    feedback="integral", cutoff_frequency=60.0, gain_schedule="harmonic")
    f = res.final
    p = stage.params
    assert np.all((f.u_command > p.voltage_min) & (f.u_command < p.voltage_max))
    assert len(res.iterations) <= 10
    assert f.metrics.rms_error_true <= 50e-9
    assert f.metrics.vaf_percent >= 99.988
    # the harmonic gain settles: every trial from the fourth on at most 51 nm (measured);
    # 57 nm leaves 6 nm (two standard deviations of seed-to-seed spread, about 3 nm)
    assert max(it.rms_error_true for it in res.iterations[3:]) < 57e-9


def _unlike_design(change: str) -> StageParameters:
    # the twin with its resonance moved +-20 % or its Bouc-Wen alpha, beta, gamma +-30 %
    p0 = StageParameters()
    sign = 1.0 if "+" in change else -1.0
    if change.startswith("resonance"):
        return p0.replace(plant_den=_shifted_resonance(p0.plant_den, 1.0 + 0.2 * sign))
    k = 1.0 + 0.3 * sign
    return p0.replace(bw_alpha=p0.bw_alpha * k, bw_beta=p0.bw_beta * k,
                      bw_gamma=p0.bw_gamma * k)


@pytest.mark.parametrize("change", ["resonance+20%", "resonance-20%", "hysteresis+30%",
                                    "hysteresis-30%"])
@pytest.mark.parametrize("controller", ["pi", "pi+ff+zpetc", "pi+ff+zpetc integral"])
def test_stable_with_a_stage_unlike_the_design(design, change, controller):
    params = _unlike_design(change)
    controller, _, feedback = controller.partition(" ")
    extra = dict(feedback="integral", cutoff_frequency=20.0) if feedback else {}
    res = learn_ilc(thesis_reference("sine"), controller, design=design,
                    stage=VirtualStage(params), iterations=10, seed=0, **extra)
    its = res.iterations
    # the design (L, Q) is the nominal identified one. Measured: every learning trial below
    # the first (true RMS: pi 4.56 um -> 0.19-0.43 um; pi+ff+zpetc 0.54-0.93 um -> 0.16-0.84
    # um; the resonance at -20 % is the worst, its shaper tuned 20 % off)
    for it in its[1:]:
        assert it.rms_error_true < its[0].rms_error_true
        assert it.max_error_true < 10e-6
    assert max(it.vaf_percent for it in its) > 99.96


def test_staircase_floors_with_the_fitted_play_and_the_p_filter(stage):
    # the two changes of issue 13's overshoot work (docs/control.md, "Staircase"): the
    # design's Bouc-Wen with a fitted play (2.15 V on this triangle test; the twin's is 1 V,
    # its creep and 3rd-order dynamics are not in the model) and a 45 Hz 2nd-order low-pass
    # on the proportional path's measurement. Measured, no learning: the noise's part falls
    # from 1.02-1.46 % to 0.47-0.59 % (median 0.52 %), but the deterministic part rises from
    # 1.36 % to 2.88 % (the fitted play is wider than the twin's: the inverse crosses 4.3 V of
    # play band at each reversal where the stage has 2 V), so the 1 % is still not met
    d = design_tracking(stage, shaper="zv", shaper_phase="zero",
                        feedforward_gain_from="hysteresis", design_play="fit",
                        p_filter_frequency=45.0)
    assert 1.5 < d.hysteresis_play < 3.0
    ref = thesis_reference("staircase")
    r, lead = ref.values, d.shaper.advance_steps
    ys = np.array([track(ref, "pi+ff+zpetc", design=d, stage=stage, seed=s).y_true
                   for s in range(10)])
    mean = ys.mean(axis=0)
    noise_only = [_worst_level_percent(r, r + y - mean, lead) for y in ys]
    assert max(noise_only) < 0.7
    assert np.median(noise_only) < 0.6
    quiet = VirtualStage(stage.params.replace(noise_rms=0.0))
    det = track(ref, "pi+ff+zpetc", design=d, stage=quiet, seed=0).metrics.overshoot_percent
    assert 2.0 < det < 3.5


@pytest.fixture(scope="module")
def stair_design(stage):
    # issue 13's staircase configuration, from models identified on the twin: the zero-phase
    # ZV shaper, c = 1, the Bouc-Wen with its play fitted (2.15 V), the 45 Hz P filter
    return design_tracking(stage, shaper="zv", shaper_phase="zero",
                           feedforward_gain_from="hysteresis", design_play="fit",
                           p_filter_frequency=45.0)


_GRADIENT = dict(law="gradient", hold=0.03, gain_schedule="harmonic", harmonic_start=10,
                 cutoff_frequency=90.0, iterations=30)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_staircase_targets_with_the_gradient_law(stage, stair_design, seed):
    # target VAF >= 99.95 % with overshoot <= 1 %: met with the gradient law (adjoint of the
    # identified loop, Q 90 Hz on the error, 30 ms hold before each step, gain 1 for 10
    # trials then 10 / j). Measured (seeds 0, 1, 2): first trial 99.9481 / 99.9484 / 99.9486
    # %, 2.78 / 3.03 / 2.80 %; best trial (29, 30, 29) 99.9546 / 99.9546 / 99.9547 %, 0.72 /
    # 0.85 / 0.65 %; trials 21-30: overshoot 0.63-0.93 %, VAF >= 99.9540 %
    res = learn_ilc(thesis_reference("staircase"), "pi+ff+zpetc", design=stair_design,
                    stage=stage, seed=seed, **_GRADIENT)
    m = res.final.metrics
    assert m.vaf_percent >= 99.95
    assert m.overshoot_percent <= 1.0
    late = res.iterations[20:]
    assert min(it.vaf_percent for it in late) >= 99.95
    assert max(it.overshoot_percent for it in late) < 1.0


@pytest.mark.parametrize("change", ["resonance+20%", "resonance-20%", "hysteresis+30%",
                                    "hysteresis-30%"])
def test_gradient_law_stable_with_a_stage_unlike_the_design(stair_design, change):
    # the design is the nominal identified one. Measured (seed 0, 30 trials): RMS growth
    # between trials at most 4.9 nm (the noise: the in-band floor is ~80 nm), the VAF of
    # every later trial above the first's: resonance +20 % 99.9479 -> 99.9564 % (overshoot
    # 3.3 -> 3.7-4.4 %: the shaper is tuned 20 % off), -20 % 99.9481 -> 99.9531 % (9.7 ->
    # 3.9 %), hysteresis +30 % 99.9474 -> 99.9550 % (5.5 -> 1.5 %), -30 % 99.9461 ->
    # 99.9541 % (5.6 -> 0.7 %). Without Q on the error (the plain adjoint) the -20 % case
    # diverges: VAF 98.3 % at trial 30
    params = _unlike_design(change)
    res = learn_ilc(thesis_reference("staircase"), "pi+ff+zpetc", design=stair_design,
                    stage=VirtualStage(params), seed=0, **_GRADIENT)
    its = res.iterations
    # growth bound: 3 sd of the trial-to-trial spread of the RMS of independent noise
    # (~2 nm) plus the in-band floor's share; 15 nm is three times the largest measured
    for a, b in itertools.pairwise(its):
        assert b.rms_error - a.rms_error < 15e-9
    for it in its[1:]:
        assert it.vaf_percent > its[0].vaf_percent
        assert it.max_error_true < 40e-6


@pytest.mark.parametrize("change", ["resonance+20%", "resonance-20%", "hysteresis+30%",
                                    "hysteresis-30%"])
def test_gradient_law_converges_on_the_sine_with_a_stage_unlike_the_design(design, change):
    # the gradient law on the 1 Hz sine with the default design (Q 20 Hz), 10 trials: the
    # in-band error it acts on falls at every trial, noise on (measured: by 8-57 nm per
    # trial, e.g. resonance -20 % 536 -> 334 nm), and noise off the true RMS falls at every
    # trial (resonance -20 % 344 -> 251 nm). With noise the true RMS of the -20 % stage is
    # not monotone (845 -> 794 nm, 901 nm at trial 3): the sensor noise excites the moved
    # resonance, 915-978 nm over seeds 0-5 without learning; the law is slow on the sine
    # (its step is 1 / max|G|^2; the inverse law is the sine's)
    params = _unlike_design(change)
    kw = dict(design=design, iterations=10, seed=0, law="gradient", cutoff_frequency=20.0)
    ref = thesis_reference("sine")
    noisy = learn_ilc(ref, "pi+ff+zpetc", stage=VirtualStage(params), **kw).iterations
    quiet = learn_ilc(ref, "pi+ff+zpetc", stage=VirtualStage(params.replace(noise_rms=0.0)),
                      **kw).iterations
    for a, b in itertools.pairwise(noisy):
        assert b.inband_error < a.inband_error
    for a, b in itertools.pairwise(quiet):
        assert b.rms_error_true < a.rms_error_true
    assert noisy[-1].inband_error < 0.75 * noisy[0].inband_error

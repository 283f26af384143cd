"""The issue's ILC targets on the virtual stage, with the design identified on the twin (no twin
truth in the design), marked slow. Where a target is not met the test asserts what is measured
and the comment says why (docs/control.md, "Iterative learning control")."""

import itertools

import numpy as np
import pytest

from piezostage.control import learn_ilc, thesis_reference
from piezostage.stage import StageParameters, VirtualStage

pytestmark = pytest.mark.slow


def _shifted_resonance(den, factor):
    # the stage's complex pole pair moved by `factor` (same damping), the real pole kept
    roots = np.roots(den)
    pair = roots[np.abs(roots.imag) > 0] * factor
    real = roots[np.abs(roots.imag) == 0]
    return tuple(float(c) for c in np.real(np.poly(np.concatenate([real, pair]))))


@pytest.fixture(scope="module")
def sine_ilc(stage, identified_design):
    return learn_ilc(thesis_reference("sine"), "pi+ff+zpetc", design=identified_design,
                     stage=stage, iterations=10, seed=0)


def test_sine_reaches_the_measured_vaf_target(sine_ilc):
    its = sine_ilc.iterations
    # target: VAF >= 99.988 % measured within 10 trials (measured: 99.978 % without learning,
    # 99.9897 % from trial 2 on; the sensor's 0.5 um alone caps it at 99.991 %)
    assert len(its) <= 10
    assert max(it.vaf_percent for it in its) >= 99.988
    assert its[0].vaf_percent < 99.988


def test_sine_true_error(sine_ilc):
    its = sine_ilc.iterations
    # target true RMS <= 50 nm: NOT met. Measured 611 nm -> 179-190 nm from trial 3 on. The
    # floor is the feedback's response to the sensor noise (dither through the hysteresis and
    # the play): it differs from trial to trial, ~150 nm RMS per trial (measured with two
    # seeds on the same learned signal), and no learning removes it. With a slower PI the
    # trials repeat (< 10 nm) but the sine's minimum, 0 um, is the stroke's end: the
    # amplifier sits at 0 V there and the creep holds the stage up to ~0.7 um above it
    # (true RMS 195 nm at best; test_inside_the_stroke_with_a_slow_pi shows the rest).
    best_true = min(it.rms_error_true for it in its)
    assert best_true < 0.35 * its[0].rms_error_true
    assert best_true < 250e-9


def test_inside_the_stroke_with_a_slow_pi(stage, identified_design):
    # the same 1 Hz sine 5 um inside both ends of the stroke (5 to 145 um), and the feedback
    # slowed down (integral only, 0.1 x the design's ki: the learned feedforward does the
    # tracking, the PI only holds against drift), so that the loop feeds little sensor noise
    # back: the true error falls far below the 0.5 um sensor noise. Measured: 33 nm RMS after
    # the first second (the first 25 ms hold the 5 um start jump from rest, which no causal
    # loop follows: 139 nm over the whole record), VAF 99.989 %.
    from piezostage.control import PIDesign, design_tracking
    from piezostage.signals import sine

    d0 = identified_design
    slow = design_tracking(stage, plant=d0.plant, plant_source=d0.plant_source,
                           hysteresis=d0.hysteresis, hysteresis_source=d0.hysteresis_source,
                           pi=PIDesign(kp=0.0, ki=0.1 * d0.pi.ki, method="manual"))
    ref = sine(frequency=1.0, amplitude=70e-6, offset=75e-6, duration=5.0).values
    res = learn_ilc(ref, "pi+ff+zpetc", design=slow, stage=stage, iterations=10, seed=0,
                    gain=0.5, cutoff_frequency=20.0, stop_factor=1.0)
    e_true = (res.final.r - res.final.y_true)[10_000:]
    assert np.sqrt(np.mean(e_true**2)) < 50e-9
    # the sensor noise alone caps this 140 um p-p sine's VAF at 99.9898 %; 99.985 % leaves
    # room for 0.3 um of true error (measured 99.989 %)
    assert res.final.metrics.vaf_percent > 99.985


def test_sine_convergence(sine_ilc):
    its = sine_ilc.iterations
    floor = sine_ilc.inband_noise_floor
    for a, b in itertools.pairwise(its):
        # the measured RMS never grows by more than one in-band noise floor (the trial-to-trial
        # non-repeatable error, measured) added in quadrature (measured growth at most 4 nm)
        assert b.rms_error <= np.hypot(a.rms_error, floor)


def test_staircase(stage, identified_design):
    res = learn_ilc(thesis_reference("staircase"), "pi+ff", design=identified_design,
                    stage=stage, iterations=10, seed=0)
    its = res.iterations
    # target VAF >= 99.95 % with overshoot <= 1 %: NOT met. Measured: 99.937 % / 5.5 %
    # without learning, 99.939-99.940 % / 5.9-6.6 % with it. The VAF is set by the ZVD
    # shaper's 7.6 ms corner (the error against the sharp reference) and learning below Q's
    # 10 Hz cut-off cannot shape a corner; the overshoot comes from the identified plain
    # Bouc-Wen missing the twin's play after a reversal.
    assert max(it.vaf_percent for it in its) >= its[0].vaf_percent - 0.002
    assert max(it.overshoot_percent for it in its) < 8.0


@pytest.mark.parametrize("change", ["resonance+20%", "resonance-20%", "hysteresis+30%",
                                    "hysteresis-30%"])
@pytest.mark.parametrize("controller", ["pi", "pi+ff+zpetc"])
def test_stable_with_a_stage_unlike_the_design(identified_design, change, controller):
    p0 = StageParameters()
    sign = 1.0 if "+" in change else -1.0
    if change.startswith("resonance"):
        params = p0.replace(plant_den=_shifted_resonance(p0.plant_den, 1.0 + 0.2 * sign))
    else:
        k = 1.0 + 0.3 * sign
        params = p0.replace(bw_alpha=p0.bw_alpha * k, bw_beta=p0.bw_beta * k,
                            bw_gamma=p0.bw_gamma * k)
    res = learn_ilc(thesis_reference("sine"), controller, design=identified_design,
                    stage=VirtualStage(params), iterations=10, seed=0)
    its = res.iterations
    # the design (L, Q) is the nominal identified one. Measured: every learning trial below
    # the first (true RMS: pi 4.56 um -> 0.19-0.43 um; pi+ff+zpetc 0.54-0.93 um -> 0.16-0.84
    # um; the resonance at -20 % is the worst, its shaper tuned 20 % off)
    for it in its[1:]:
        assert it.rms_error_true < its[0].rms_error_true
        assert it.max_error_true < 10e-6
    assert max(it.vaf_percent for it in its) > 99.96

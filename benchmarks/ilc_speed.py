"""Wall time per ILC trial against one ``track`` run, in the same process.

Runs ``learn_ilc`` on the 1 Hz sine (thesis Fig. 3.29, 5 s at 10 kHz) with PI+FF+ZPETC for a
fixed number of trials (stop rule off) and divides its wall time by the runs it made (the
trials plus the repeated first trial of the noise floor); the baseline is one plain ``track``
call of the same reference and design measured in the same run. The difference per trial is the
learning update (two zero-phase Butterworth passes, one ZPETC filtering) and the figures.
Compilation is excluded (a warm-up first). The design is the default one (its models do not
change the timing). The same for the gradient law (``law="gradient"``: one zero-phase Q pass
and one adjoint pass of the loop model per update instead of two Q passes and a ZPETC).

Run: ``python benchmarks/ilc_speed.py``
"""

from __future__ import annotations

from _timing import best_of

from piezostage.control import design_tracking, learn_ilc, thesis_reference, track
from piezostage.stage import VirtualStage

TRIALS = 10
REPEATS = 5


def main() -> None:
    stage = VirtualStage()
    design = design_tracking(stage)
    ref = thesis_reference("sine")
    track(thesis_reference("sine", duration=0.1), "pi+ff+zpetc", design=design, stage=stage)

    t_track = best_of(lambda: track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=1),
                      REPEATS)
    result = {}

    dur = ref.values.size * stage.params.sample_time
    print(f"  baseline: one track() {t_track:7.3f} s wall  -> {dur / t_track:6.0f} x real time")
    for law in ("inverse", "gradient"):
        def learn(law=law):
            result["r"] = learn_ilc(ref, "pi+ff+zpetc", design=design, stage=stage,
                                    iterations=TRIALS, stop_factor=1.0, seed=1, law=law)

        t_ilc = best_of(learn, REPEATS)
        runs = len(result["r"].iterations) + 1
        per_trial = t_ilc / runs
        print(f"ILC ({law} law) on the 1 Hz sine ({dur:g} s at 10 kHz), PI+FF+ZPETC, {runs} "
              f"runs ({runs - 1} trials + the repeated first), best of {REPEATS}:")
        print(f"  learn_ilc total      {t_ilc:7.3f} s wall")
        print(f"  per trial            {per_trial:7.3f} s wall  -> {dur / per_trial:6.0f} x "
              "real time")
        print(f"  ratio per ILC trial / one track(): {per_trial / t_track:.2f}")


if __name__ == "__main__":
    main()

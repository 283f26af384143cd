"""Wake-up latency of the loop runner at 10 kHz on this machine (reported, not asserted).

Runs, each for ``--duration`` s at a period of 1e-4 s:

1. baseline: the runner's paced loop alone (``clock_nanosleep`` with ``TIMER_ABSTIME`` on
   ``CLOCK_MONOTONIC``, same scheduling, no controller, no I/O);
2. the runner with the exported PI+FF+ZPETC design (Bouc-Wen inverse, ZVD shaper) closed on
   the virtual stage (``sim`` backend) on the 1 Hz sine;

both under ``SCHED_FIFO`` with the memory locked where permitted, then both again under the
normal scheduler (``--priority 0``). Prints the latency percentiles (median, p99, p99.9, max,
us after the deadline), the compute time per sample (read, controller, write) and the
overruns; the ratio of the runner's to the baseline's p99 shows what the controller and the
twin add to the pacing. Figures measured while other jobs load the machine are worse than on
an idle one (and far worse than on a PREEMPT_RT kernel with isolated cores).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from piezostage.control import design_tracking, thesis_reference
from piezostage.runtime import RunnerSettings, export_controller, run_baseline, run_design
from piezostage.stage import VirtualStage


def _line(name: str, res) -> str:
    lat = res.summary()["latency_us"]
    comp = res.summary()["compute_us"]
    comp_txt = (f"  compute median {comp['median']:6.2f}  p99 {comp['p99']:6.2f}"
                if res.backend != "baseline" else " " * 33)
    return (f"  {name:<34} latency us: median {lat['median']:6.2f}  p99 {lat['p99']:7.2f}  "
            f"p99.9 {lat['p999']:7.2f}  max {lat['max']:8.2f}{comp_txt}  overruns "
            f"{res.overruns}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=3.0, help="length of each run, s")
    args = ap.parse_args()
    stage = VirtualStage()
    design = design_tracking(stage)
    sig = thesis_reference("sine", duration=args.duration, sample_time=stage.params.sample_time)
    n = sig.values.size
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "design"
        export_controller(design, "pi+ff+zpetc", d, stage=stage)
        run_design(d, sig.values[:100], stage=stage)  # build and compile before timing
        print(f"loop runner at 10 kHz, {args.duration:g} s per run ({n} samples), "
              "PI+FF+ZPETC on the virtual stage (sim backend), 1 Hz sine")
        rows = []
        for prio, label in ((80, "SCHED_FIFO 80, mlockall"), (0, "normal scheduler")):
            s = RunnerSettings(priority=prio, lock_memory=prio > 0, max_overruns=n)
            base = run_baseline(d, n, settings=s)
            run = run_design(d, sig, stage=stage, settings=s, seed=0)
            for w in sorted(set(base.warnings) | set(run.warnings)):
                print(f"  warning: {w}")
            print(f" {label}:")
            print(_line("baseline (clock_nanosleep alone)", base))
            print(_line("runner (controller + twin)", run))
            p99_b = base.summary()["latency_us"]["p99"]
            p99_r = run.summary()["latency_us"]["p99"]
            rows.append((label, p99_r / p99_b if p99_b > 0 else float("nan")))
        for label, ratio in rows:
            print(f"  ratio of p99 latency runner / baseline ({label}): {ratio:.2f}")


if __name__ == "__main__":
    main()

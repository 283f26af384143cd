"""Time of one ``piezoctl_step`` (the C controller runtime) per architecture, against the
numba simulation loop's time per sample, measured in the same run.

For each architecture the default design is exported (``piezostage export``), and

- ``C main``: the exported directory compiled with ``-O2`` and a timing main
  (``benchmarks/c/step_bench.c``) that steps a fresh controller through the 25,000 recorded
  ``(r_ahead, y)`` of ``vectors.csv`` (corners and saturation): best of 7, CPU time
  (``CLOCK_PROCESS_CPUTIME_ID``, less sensitive to other processes than wall time), ns per
  sample; ``C, sine``: the same on 2.5 s of the 1 Hz sine in closed loop (no saturation);
- ``from numba``: the same replay called from compiled numba code
  (:func:`piezostage.runtime.replay`), best of 5;
- baseline ``numba loop``: the software-in-the-loop simulation (numba loop calling the C step
  against the twin's kernel, ``run_closed_loop``) per sample, 60 s of the 1 Hz sine, best of 3
  (wall time, like the replay from numba).

Goal: <= 100 ns per sample for PI+FF+ZPETC with the Bouc-Wen inverse. Figures measured on a
shared machine vary with its load.

Run: ``python benchmarks/runtime_step.py``
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np
from _timing import best_of

from piezostage.control import CONTROLLERS, design_tracking, run_closed_loop, thesis_reference
from piezostage.runtime import Controller, compile_c, controller_params, export_controller
from piezostage.stage import VirtualStage

BENCH_MAIN = Path(__file__).parent / "c" / "step_bench.c"
GOAL_NS = 100.0


def main() -> None:
    stage = VirtualStage()
    design = design_tracking(stage)
    sine = thesis_reference("sine", duration=60.0).values
    print("piezoctl_step per sample (ns), default design (spec PI, ZVD shaper, series "
          "Bouc-Wen inverse):")
    print(f"{'controller':<13}{'C main':>9}{'C, sine':>9}{'from numba':>12}{'numba loop':>12}"
          f"{'step / loop':>13}")
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for arch in CONTROLLERS:
            d = Path(tmp) / arch.replace("+", "_")
            export_controller(design, arch, d, stage=stage, seed=0)
            exe = compile_c([BENCH_MAIN, d / "piezoctl.c", d / "piezoctl_params.c"],
                            d / "bench", include_dirs=[d])
            out = subprocess.run([str(exe), str(d / "vectors.csv")], check=True,
                                 capture_output=True, text=True).stdout.split()
            ns_c = float(out[0])
            # the same on 2.5 s of the 1 Hz sine in closed loop (no saturation)
            params = controller_params(design, arch)
            run = run_closed_loop(stage, sine[:25_000], params, seed=0)
            ra = sine[np.minimum(np.arange(25_000) + params.preview, sine.size - 1)]
            np.savetxt(d / "sine.csv", np.c_[ra, run.y_meas, run.u_command], delimiter=",",
                       header="r_ahead,y,u", comments="", fmt="%.17g")
            ns_sine = float(subprocess.run([str(exe), str(d / "sine.csv")], check=True,
                                           capture_output=True, text=True).stdout.split()[0])
            data = np.loadtxt(d / "vectors.csv", delimiter=",", skiprows=1)
            ctl = Controller(params)
            ctl.run(data[:10, 0], data[:10, 1])  # compile / load

            def replay(ctl=ctl, data=data):
                ctl.reset()
                ctl.run(data[:, 0], data[:, 1])

            ns_nb = 1e9 * best_of(replay, 5) / data.shape[0]
            run_closed_loop(stage, sine[:1000], params)  # warm-up
            ns_loop = 1e9 * best_of(lambda p=params: run_closed_loop(stage, sine, p, seed=1),
                                    3) / sine.size
            rows[arch] = ns_c
            print(f"{arch:<13}{ns_c:>9.1f}{ns_sine:>9.1f}{ns_nb:>12.1f}{ns_loop:>12.1f}"
                  f"{ns_c / ns_loop:>13.2f}")
    ok = rows["pi+ff+zpetc"] <= GOAL_NS
    print(f"goal <= {GOAL_NS:g} ns for PI+FF+ZPETC with the Bouc-Wen inverse: "
          f"{'met' if ok else 'NOT met'} ({rows['pi+ff+zpetc']:.1f} ns, C main)")


if __name__ == "__main__":
    main()

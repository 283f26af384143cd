"""Real-time factor of software in the loop: the C controller (PI+FF+ZPETC) against the virtual
stage, and of the whole ``piezostage track`` command.

Prints simulated seconds per wall-clock second of the 1 Hz sine (thesis Fig. 3.29) at 10 kHz:

- the ``piezostage track --controller pi+ff+zpetc --reference sine`` command's marginal cost,
  measured as the time of a 2405 s run minus that of a 5 s run (fresh processes; start-up,
  design and compilation cancel), the median of 5 interleaved pairs, with its user and system
  (page-fault) parts, goal >= 500 x real time;
- ``track()`` (every signal kept, as ``track --out``), ``track(outputs_only=True)`` (what the
  command without ``--out`` runs: only ``y_true`` kept, ``y_meas`` scored block by block) and
  the compiled loop alone (numba loop calling ``piezoctl_step``) in this process, best of 3
  after a warm-up;
- the baseline measured in the same run: the open-loop ``VirtualStage.simulate`` of the same
  length (the twin alone, no controller).

Wall time varies with the machine's load; CPU time (``time.process_time``, the children's
``getrusage``) much less, and is printed beside it; the goal is judged on CPU time (on a loaded
machine the wall-clock difference of the two runs can even come out negative: printed as nan).

Before the C runtime (numba controller, offline shaper/ZPETC/inverse passes), the same
machine gave for ``track()`` 304-322 ns CPU per sample (the issue's 339 x) and for the loop
alone 140 ns (see ``docs/runtime.md``).

Run: ``python benchmarks/closed_loop_speed.py``
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time

import numpy as np
from _timing import best_of

from piezostage.control import design_tracking, run_closed_loop, thesis_reference, track
from piezostage.runtime import controller_params
from piezostage.stage import VirtualStage

DURATION = 60.0  # s of simulated time (in-process figures)
# the command's two durations: 2.4e7 samples of difference. The start-up of a process (imports,
# design, compiled code read back: 3-4 s) scatters by +-0.5 s on this shared machine: over 6e6
# samples (605 s) that alone moved the figure by +-80 ns per sample
SHORT, LONG = 5.0, 2405.0
REPEATS = 3
PAIRS = 5


def command_time(duration: float) -> tuple[float, float, float]:
    """(wall, user CPU, system CPU) seconds of one `piezostage track` process."""
    cmd = [sys.executable, "-m", "piezostage", "track", "--controller", "pi+ff+zpetc",
           "--reference", "sine", "--duration", str(duration), "--json"]
    # one BLAS thread: idle OpenBLAS threads spin and would add random CPU time
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime, after.ru_stime - before.ru_stime


def main() -> None:
    stage = VirtualStage()
    design = design_tracking(stage)
    ref = thesis_reference("sine", duration=DURATION)
    params = controller_params(design, "pi+ff+zpetc")
    u_open = np.clip(ref.values / (stage.params.stroke_at_max_voltage / stage.params.voltage_max),
                     stage.params.voltage_min, stage.params.voltage_max)
    # warm-up (loads or compiles the kernels and the C library)
    track(thesis_reference("sine", duration=0.1), "pi+ff+zpetc", design=design, stage=stage)
    stage.simulate(u_open[:1000])

    f_track = lambda: track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=1)  # noqa: E731
    f_lean = lambda: track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=1,  # noqa: E731
                           outputs_only=True)
    f_loop = lambda: run_closed_loop(stage, ref.values, params, seed=1)  # noqa: E731
    f_open = lambda: stage.simulate(u_open, seed=1)  # noqa: E731
    fs = (f_track, f_lean, f_loop, f_open)
    t_track, t_lean, t_loop, t_open = (best_of(f, REPEATS) for f in fs)
    c_track, c_lean, c_loop, c_open = (best_of(f, REPEATS, clock=time.process_time) for f in fs)
    command_time(SHORT)  # warm the on-disk caches
    # short and long runs interleaved, the median of the pairs' differences: a best-of of each
    # separately pairs a lucky long run with an unlucky short one (a CI run printed 1050 x so,
    # against 252-280 x measured by hand in the same hour)
    pairs = [(command_time(SHORT), command_time(LONG)) for _ in range(PAIRS)]
    dw, du, ds = (float(np.median([lg[i] - sh[i] for sh, lg in pairs])) for i in range(3))
    dc = float(np.median([lg[1] + lg[2] - sh[1] - sh[2] for sh, lg in pairs]))
    span = LONG - SHORT
    # under load the two wall times can come out in the wrong order: no factor then
    rt_wall = span / dw if dw > 0 else float("nan")
    rt_cpu = span / dc if dc > 0 else float("nan")
    ns = 1e9 / (span * 1e4)  # seconds of the difference to ns per sample

    n = ref.values.size
    per = 1e9 / n
    print(f"software in the loop, C controller PI+FF+ZPETC, {DURATION:g} s at 10 kHz "
          f"({n} samples); real-time factors from wall time and from CPU time:")
    print(f"  `piezostage track` command, marginal ({LONG:g} s minus {SHORT:g} s): "
          f"wall {rt_wall:5.0f} x, CPU {rt_cpu:5.0f} x real time "
          f"({ns * dc:.0f} ns CPU per sample: user {ns * du:.0f}, system {ns * ds:.0f}; "
          f"pairs: {', '.join(f'{ns * (lg[1] + lg[2] - sh[1] - sh[2]):.0f}' for sh, lg in pairs)})")
    print(f"  track() in-process:  wall {DURATION / t_track:5.0f} x, CPU {DURATION / c_track:5.0f}"
          f" x ({per * c_track:.0f} ns CPU per sample)")
    print(f"  track(outputs_only=True): wall {DURATION / t_lean:5.0f} x, CPU "
          f"{DURATION / c_lean:5.0f} x ({per * c_lean:.0f} ns CPU per sample)")
    print(f"  compiled loop only:  wall {DURATION / t_loop:5.0f} x, CPU {DURATION / c_loop:5.0f}"
          f" x ({per * c_loop:.0f} ns CPU per sample)")
    print(f"  baseline, open-loop VirtualStage.simulate: wall {DURATION / t_open:5.0f} x, CPU "
          f"{DURATION / c_open:5.0f} x ({per * c_open:.0f} ns CPU per sample)")
    print(f"  ratio closed loop (loop only) / open loop, CPU: {c_loop / c_open:.2f}")
    # judged on CPU time, which the other processes on the machine disturb least
    print(f"  goal >= 500 x real time for the command's marginal cost: "
          f"{'met' if rt_cpu >= 500 else 'NOT met'} (CPU {rt_cpu:.0f} x)")


if __name__ == "__main__":
    main()

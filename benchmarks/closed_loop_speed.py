"""Real-time factor of software in the loop: the C controller (PI+FF+ZPETC) against the virtual
stage, and of the whole ``piezostage track`` command.

Prints simulated seconds per wall-clock second of the 1 Hz sine (thesis Fig. 3.29) at 10 kHz:

- the ``piezostage track --controller pi+ff+zpetc --reference sine`` command's marginal cost,
  measured as the wall time of a 60 s run minus that of a 5 s run (two fresh processes each;
  start-up, design and compilation cancel), goal >= 500 x real time;
- ``track()`` and the compiled loop alone (numba loop calling ``piezoctl_step``) in this
  process, best of 3 after a warm-up;
- the baseline measured in the same run: the open-loop ``VirtualStage.simulate`` of the same
  length (the twin alone, no controller).

Run: ``python benchmarks/closed_loop_speed.py`` (figures under load from other processes vary).
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from piezostage.control import design_tracking, run_closed_loop, thesis_reference, track
from piezostage.runtime import controller_params
from piezostage.stage import VirtualStage

DURATION = 60.0  # s of simulated time
SHORT = 5.0
REPEATS = 3


def best_of(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def command_time(duration: float) -> float:
    cmd = [sys.executable, "-m", "piezostage", "track", "--controller", "pi+ff+zpetc",
           "--reference", "sine", "--duration", str(duration), "--json"]
    return best_of(lambda: subprocess.run(cmd, check=True, capture_output=True), 2)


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

    t_track = best_of(lambda: track(ref, "pi+ff+zpetc", design=design, stage=stage, seed=1))
    t_loop = best_of(lambda: run_closed_loop(stage, ref.values, params, seed=1))
    t_open = best_of(lambda: stage.simulate(u_open, seed=1))
    command_time(SHORT)  # warm the on-disk caches
    t_long, t_short = command_time(DURATION), command_time(SHORT)
    marginal = t_long - t_short
    rt_cmd = (DURATION - SHORT) / marginal

    n = ref.values.size
    print(f"software in the loop, C controller PI+FF+ZPETC, {DURATION:g} s at 10 kHz "
          f"({n} samples):")
    print(f"  `piezostage track` command: {t_long:6.2f} s for {DURATION:g} s, {t_short:6.2f} s "
          f"for {SHORT:g} s -> marginal {rt_cmd:7.0f} x real time "
          f"({1e9 * marginal / ((DURATION - SHORT) * 1e4):.0f} ns per sample)")
    print(f"  track() in-process         {t_track:7.3f} s wall -> {DURATION / t_track:7.0f} x "
          "real time")
    print(f"  compiled loop only         {t_loop:7.3f} s wall -> {DURATION / t_loop:7.0f} x "
          f"real time ({1e9 * t_loop / n:.0f} ns per sample)")
    print(f"  baseline: open-loop VirtualStage.simulate {t_open:7.3f} s wall -> "
          f"{DURATION / t_open:7.0f} x real time ({1e9 * t_open / n:.0f} ns per sample)")
    print(f"  ratio closed loop (loop only) / open loop: {t_loop / t_open:.2f}")
    print(f"  goal >= 500 x real time for the command's marginal cost: "
          f"{'met' if rt_cmd >= 500 else 'NOT met'}")


if __name__ == "__main__":
    main()

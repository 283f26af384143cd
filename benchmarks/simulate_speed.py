"""`piezostage simulate chirp` against the twin's kernel, at the margin, and its peak memory.

Measured in the same run (so the ratios hold on a loaded machine):

* kernel: the twin's numba open-loop kernel (``run_open_loop``) over the record in the blocks
  ``VirtualStage.simulate`` uses, the noise drawn beforehand (its pure compute);
* twin: ``VirtualStage.simulate`` (kernel plus the noise it draws, block by block);
* command: ``piezostage simulate chirp --out x.mat`` and ``--out x.csv``, in-process, parse to
  file written (wall time, and the process's CPU time: the chirp is made, the noise drawn and
  the file written in the stage's helper thread beside the kernel, so the wall time approaches
  the kernel's only when a second core is free; on a loaded machine wall = CPU).

``--json`` prints the figures as one JSON object at the end.

"At the margin" = (time of a long record - time of a short one) / the extra simulated seconds,
so start-up and compilation cancel. Goal (issue 14): command / kernel <= 1.5 at the margin and
>= 1000x real time. Peak memory: the peak of the Python and numpy allocations (tracemalloc)
while the long command runs, after a warm-up run (imports and compiled kernels not counted),
against the record's size (t, u, y float64); and the growth of the peak resident set of a fresh
process from a warm 1 s run to the long one (every allocator: polars formats CSV in its own
buffers, which tracemalloc does not see). Goal: <= 2x the data.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from piezostage import signals
from piezostage.cli._main import main as cli
from piezostage.stage import VirtualStage
from piezostage.stage._kernel import run_open_loop

_BLOCK = 10_000  # VirtualStage.simulate's block


def _kernel(stage: VirtualStage, u: np.ndarray, noise: np.ndarray) -> float:
    A, B, C, band, pv = stage.kernel_arrays()
    x, st = stage.initial_state()
    n = u.size
    out = [np.empty(n) for _ in range(3)]
    t0 = time.perf_counter()
    for k0 in range(0, n, _BLOCK):
        k1 = min(n, k0 + _BLOCK)
        run_open_loop(u[k0:k1], noise[k0:k1], A, B, C, band, pv, x, st,
                      out[0][k0:k1], out[1][k0:k1], out[2][k0:k1])
    return time.perf_counter() - t0


def _median(f, repeat: int) -> float:
    return statistics.median(f() for _ in range(repeat))


_CPU: dict[float, list[float]] = {}  # the command's process CPU time per duration


def _command(duration: float, out: Path) -> float:
    t0, c0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = cli(["--quiet", "simulate", "chirp", "--duration-s", f"{duration:g}", "--out",
                  str(out)])
    dt = time.perf_counter() - t0
    _CPU.setdefault(duration, []).append(time.process_time() - c0)
    if rc != 0:
        raise SystemExit(f"simulate failed with status {rc}")
    return dt


def _peak_alloc(duration: float, out: Path) -> int:
    """Peak bytes allocated (Python and numpy heap, tracemalloc) while the command runs."""
    _command(1.0, out)  # imports, compiled kernels, caches: not counted
    tracemalloc.start()
    try:
        _command(duration, out)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


_RSS_PROBE = """
import contextlib, io, sys
from piezostage.cli._main import main
def run(d):
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["--quiet", "simulate", "chirp", "--duration-s", d, "--out", sys.argv[1]]) == 0
def status(key):
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith(key + ":"))
run("1")  # imports (polars too), compiled kernels
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # resets the peak resident set (VmHWM) to the current one
before = status("VmRSS")
run(sys.argv[2])
print(status("VmHWM") - before)
"""


def _peak_rss_growth(duration: float, out: Path) -> int:
    """Growth of the process's peak resident set (bytes, every allocator: numpy, polars' Rust
    buffers) over the resident set after a warm 1 s run (Linux: VmHWM reset by clear_refs)."""
    res = subprocess.run([sys.executable, "-c", _RSS_PROBE, str(out), f"{duration:g}"],
                         capture_output=True, text=True, check=True)
    return int(res.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=300.0, help="long chirp, s")
    ap.add_argument("--short", type=float, default=30.0, help="short chirp, s")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs")
    ap.add_argument("--dir", default=None,
                    help="folder for the files written (default a temporary folder under "
                    "$TMPDIR; /dev/shm: memory, without the disk's write-back)")
    args = ap.parse_args()
    stage = VirtualStage()
    ts = stage.params.sample_time
    long_, short = args.duration, args.short
    extra = long_ - short
    sig = {d: signals.log_chirp(duration=d) for d in (short, long_)}
    noise = {d: np.random.default_rng(0).standard_normal(sig[d].values.size)
             * stage.params.noise_rms for d in (short, long_)}
    stage.simulate(sig[short].values[:1000])  # compile
    k = {d: _median(lambda d=d: _kernel(stage, sig[d].values, noise[d]), args.repeat)
         for d in (short, long_)}
    tw = {}
    for d in (short, long_):
        def run(d=d):
            t0 = time.perf_counter()
            stage.simulate(sig[d].values, seed=0)
            return time.perf_counter() - t0
        tw[d] = _median(run, args.repeat)
    k_margin = (k[long_] - k[short]) / extra
    tw_margin = (tw[long_] - tw[short]) / extra
    print(f"simulate chirp, {short:g} s and {long_:g} s at {1 / ts:g} Hz (median of "
          f"{args.repeat}; margin = extra time per extra simulated second)")
    print(f"  kernel (run_open_loop):   {k[long_]:.3f} s for {long_:g} s, margin "
          f"{1 / k_margin:7.0f}x real time")
    print(f"  twin (VirtualStage.simulate, with noise): {tw[long_]:.3f} s, margin "
          f"{1 / tw_margin:7.0f}x real time, {tw_margin / k_margin:.2f}x the kernel")
    results = {"kernel_margin_rt": 1 / k_margin, "twin_margin_rt": 1 / tw_margin}
    print("  (command: the chirp, its noise and the file are made in the stage's helper thread "
          "beside the kernel; wall < CPU only when a core is free)")
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        for suffix in (".mat", ".csv"):
            out = Path(tmp) / f"x{suffix}"
            _command(1.0, out)  # warm caches
            _CPU.clear()
            c = {d: _median(lambda d=d, out=out: _command(d, out), args.repeat)
                 for d in (short, long_)}
            c_margin = (c[long_] - c[short]) / extra
            cpu_margin = (statistics.median(_CPU[long_]) - statistics.median(_CPU[short])) / extra
            print(f"  command --out x{suffix}: {c[long_]:.3f} s for {long_:g} s, margin "
                  f"{1 / c_margin:7.0f}x real time, {c_margin / k_margin:.2f}x the kernel, "
                  f"{c_margin / tw_margin:.2f}x the twin; CPU {cpu_margin / k_margin:.2f}x the "
                  "kernel")
            results[f"command_{suffix[1:]}_cpu_over_kernel"] = cpu_margin / k_margin
            results[f"command_{suffix[1:]}_margin_rt"] = 1 / c_margin
            results[f"command_{suffix[1:]}_over_kernel"] = c_margin / k_margin
        if not args.no_memory:
            data = 3 * 8 * sig[long_].values.size
            for suffix in (".mat", ".csv"):
                peak = _peak_alloc(long_, Path(tmp) / f"p{suffix}")
                print(f"  peak allocation --out x{suffix}: {peak / 1e6:.0f} MB = "
                      f"{peak / data:.2f}x the data ({data / 1e6:.0f} MB: t, u, y)")
                results[f"peak_over_data_{suffix[1:]}"] = peak / data
                rss = _peak_rss_growth(long_, Path(tmp) / f"q{suffix}")
                print(f"  peak RSS growth --out x{suffix} (all allocators, fresh process): "
                      f"{rss / 1e6:.0f} MB = {rss / data:.2f}x the data")
                results[f"peak_rss_over_data_{suffix[1:]}"] = rss / data
    print(json.dumps(results))


if __name__ == "__main__":
    main()

"""`piezostage reproduce --quick`: where the time goes, and the figure rendering against the
two `savefig` calls per figure it replaces, measured in the same run.

Prints the wall time of each step's computation, of rendering its figures the old way (a PNG and
an SVG ``savefig`` each, every call laying the figure out and placing "best" legends again) and
the new way (``plotting.render_figure``: laid out once, "best" legends placed on decimated
lines, then PNG and SVG; and PNG only, as ``--quick`` does), and the total of
``reproduce(quick=True)`` with the figures rendered here (``workers=0``, the command's choice)
and in a worker process beside the computation (``workers=1``: the figures are pickled to it, and
on two cores it competes with the steps), each in a fresh process. First, the computation of
every step in fresh processes with the BLAS library's default threads and with one thread (what
reproduce() uses: the matrices are small, extra BLAS threads only spin). Goal (issue 14):
reproduce --quick <= 5 s on an idle machine; the ratios hold under load. And the command itself
(``piezostage reproduce --quick``, fresh processes, imports included) with the cache of the
identified design models cold, then warm: the goal is judged on the warm run (every run after
the first).
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
import time
import warnings

import threadpoolctl

from piezostage.experiments import STEPS, Context
from piezostage.plotting import render_figure
from piezostage.stage import VirtualStage


def _old(fig) -> None:
    for fmt in ("png", "svg"):
        fig.savefig(io.BytesIO(), format=fmt, dpi=120)


_COMPUTE = """
import sys, time, threadpoolctl
from piezostage.experiments import STEPS, Context
from piezostage.stage import VirtualStage
limit = None if sys.argv[1] == "default" else 1
with threadpoolctl.threadpool_limits(limits=limit, user_api="blas"):
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    t0 = time.perf_counter()
    for _ in STEPS.sections(ctx):
        pass
print(time.perf_counter() - t0)
"""

_TOTAL = """
import sys, tempfile, time
from piezostage.experiments import reproduce
if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        reproduce(tmp, quick=True, workers=int(sys.argv[1]))
        print(time.perf_counter() - t0)
"""


def _command(cache_dir: str, out_dir: str) -> tuple[float, float]:
    """``piezostage reproduce --quick`` in a fresh process: wall time (imports included) and the
    CPU time of the process and its children (the figure worker, if the command starts one)."""
    import os
    import resource

    env = dict(os.environ, PIEZOSTAGE_CACHE_DIR=cache_dir)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "piezostage", "reproduce", "--quick", "--out",
                    out_dir], env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _fresh(code: str, arg: str) -> float:
    res = subprocess.run([sys.executable, "-c", code, arg], capture_output=True, text=True,
                         check=True)
    return float(res.stdout.split()[-1])


def _fresh_compute(label: str) -> float:
    return _fresh(_COMPUTE, label)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--no-total", action="store_true", help="skip the two full reproduce runs")
    ap.add_argument("--no-blas", action="store_true", help="skip the BLAS-threads comparison")
    ap.add_argument("--no-command", action="store_true",
                    help="skip the two runs of the command (cache cold, then warm)")
    args = ap.parse_args()
    out: dict[str, float] = {}
    if not args.no_command:
        # the command as a user runs it, in fresh processes: first with an empty cache of the
        # identified design models (the ranking identifies them on the twin variants and
        # caches them), then with that cache warm (every later run); the 5 s goal is judged on
        # the warm run
        import os
        import tempfile

        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as rep:
            for state in ("cold", "warm"):
                wall, cpu = _command(cache, os.path.join(rep, state))
                out[f"command_{state}_wall"], out[f"command_{state}_cpu"] = wall, cpu
                print(f"piezostage reproduce --quick, design-model cache {state}: {wall:.2f} s "
                      f"wall, {cpu:.2f} s CPU (imports included; load "
                      f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    warnings.simplefilter("ignore")  # matplotlib's "best legend is slow" on the old path
    import pickle

    if not args.no_blas:
        # the steps' computation with the BLAS library's default threads against one thread
        # (what reproduce() uses), each in a fresh process (the in-process caches cold, the disk
        # caches warm for both: a first run warms them), alternated, best of two each
        times = {"default": [], "one": []}
        for label in ("default", "default", "one", "default", "one"):
            times[label].append(_fresh_compute(label))
        dflt, one = min(times["default"][1:]), min(times["one"])
        print(f"computation of every step (fresh process): {dflt:.2f} s with the default BLAS "
              f"threads, {one:.2f} s with one ({one / dflt:.2f}x)")
    blas = threadpoolctl.threadpool_limits(limits=1, user_api="blas")  # as reproduce() does
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    compute = old = new = quick = 0.0
    print(f"{'step':<22}{'compute s':>10}{'2x savefig s':>14}{'render PNG+SVG':>17}"
          f"{'PNG only':>13}")
    run = STEPS.sections(ctx)
    for _ in STEPS:
        t0 = time.perf_counter()
        step, sec = next(run)
        c = time.perf_counter() - t0
        o = n = q = 0.0
        for _name, _cap, fig in sec.figures:
            # the same figure, untouched, for each way
            twin, one = (pickle.loads(pickle.dumps(fig)) for _ in range(2))
            t0 = time.perf_counter()
            _old(twin)
            o += time.perf_counter() - t0
            t0 = time.perf_counter()
            render_figure(fig)
            n += time.perf_counter() - t0
            t0 = time.perf_counter()
            render_figure(one, ("png",))
            q += time.perf_counter() - t0
        compute, old, new, quick = compute + c, old + o, new + n, quick + q
        print(f"{step.key:<22}{c:>10.2f}{o:>14.2f}{n:>17.2f}{q:>13.2f}")
    print(f"{'all':<22}{compute:>10.2f}{old:>14.2f}{new:>17.2f}{quick:>13.2f}")
    print(f"rendering / old: PNG+SVG {new / old:.2f}, PNG only (--quick) {quick / old:.2f}; "
          f"rendering / compute: old {old / compute:.2f}, PNG+SVG {new / compute:.2f}, "
          f"PNG only {quick / compute:.2f}")
    out.update({"compute": compute, "render_old": old, "render_new": new,
                "render_quick": quick})
    blas.restore_original_limits()
    if not args.no_total:
        for w in (0, 1):
            out[f"total_workers_{w}"] = t = _fresh(_TOTAL, str(w))
            print(f"reproduce(quick=True, workers={w}) in a fresh process (imports not "
                  f"counted): {t:.2f} s = {t / compute:.2f}x the computation")
    print(json.dumps(out))


if __name__ == "__main__":
    main()

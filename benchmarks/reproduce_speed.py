"""`piezostage reproduce --quick`: where the time goes, and the figure rendering against the
two `savefig` calls per figure it replaces, measured in the same run.

First the command itself (``piezostage reproduce --quick``, fresh processes, imports included):
with every cache empty (the identified design models are identified on the twin), then
computing (every run after the first: the design models read back, everything the report
shows computed; the goal, <= 5 s on an idle machine, is judged on it), alternated with the same
run computing in one process (``--jobs 1``: the steps in order here, the figures in a forked
child; the default ``--jobs 2`` on Linux computes the design, FEM, hysteresis and ranking steps
in a second process) and with Python's own cycle-collector thresholds (700, 10, 10; the command
raises the first, ``piezostage.cli._main._GC_THRESHOLD``), with the floor of each on two cores (the CPU time of all its processes /
2: what it takes with both cores busy throughout), then with ``--reuse``
(the results and figures of an identical earlier ``--reuse`` run read back, nothing
computed; the first such run fills the cache), then ``--reuse`` with only the figure cache
emptied (every figure drawn, in forked children beside the computation). For each: the wall time, the CPU time of the main
process (on an idle 2-core machine the critical path: the figures are drawn or read back in
a child on the other core) and of all processes. Then the computation of every step in fresh
processes with the BLAS library's default threads and with one thread (what reproduce() uses:
the matrices are small, extra BLAS threads only spin). Then per step: the computation, and its
figures rendered the old way (a PNG and an SVG ``savefig`` each, with constrained layout, every
call laying the figure out and placing "best" legends again), the new way
(``plotting.render_figure``: laid out once, by the figure's margin layout (fixed margins in
inches checked against the text drawn; no layout solver),
long lines drawn as their envelope per pixel column, the PNG laid out and drawn in one canvas
draw where ``savefig`` makes two, PNG and SVG; and PNG only, as ``--quick`` does, against the same with matplotlib's
constrained layout, as before the margin layout, alternated; the figures without a colorbar), and read back from the figure
cache (the key: the figure's pickled state, hashed; and the file read). Last, ``reproduce(quick=True)`` in fresh processes with the figures rendered
here (``workers=0``), in a forked child (``workers=1``), and with the steps in two processes
(``workers=1, jobs=2``). On a loaded machine compare the
ratios and CPU times, not the wall times.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings

import threadpoolctl

from piezostage.experiments import STEPS, Context
from piezostage.plotting import FigurePool, render_figure
from piezostage.stage import VirtualStage


def _constrained(fig) -> bool:
    """Lay the figure out as before the margin layout (matplotlib's constrained layout).

    False (unchanged) for a figure with a colorbar: made in the margin layout's grid, which
    constrained layout does not take.
    """
    if any(hasattr(ax, "_colorbar") for ax in fig.axes):
        return False
    fig.set_layout_engine(None)
    fig.set_layout_engine("constrained")
    return True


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
import os, sys, tempfile, time
from piezostage.experiments import reproduce
if __name__ == "__main__":
    workers, jobs = (int(v) for v in sys.argv[1].split(","))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        reproduce(tmp, quick=True, workers=workers, jobs=jobs)
        print(time.perf_counter() - t0)
"""


_CLI = """
import atexit, gc, sys, time
atexit.register(lambda: print("MAINCPU", time.process_time(), file=sys.stderr))
import piezostage.cli._main
if sys.argv[1] == "default-gc":  # Python's own collector thresholds, not the command's
    piezostage.cli._main._GC_THRESHOLD = gc.get_threshold()
from piezostage.cli import main
sys.argv = ["piezostage", "reproduce", "--quick", "--out", *sys.argv[2:]]
main()
"""


def _command(cache_dir: str, out_dir: str, *extra: str, gc_default: bool = False,
             ) -> tuple[float, float, float]:
    """``piezostage reproduce --quick`` in a fresh process: wall time (imports included), the
    CPU time of its main process, and of all its processes (the forked figure children).
    ``gc_default``: with Python's own cycle-collector thresholds (700, 10, 10), not the
    command's."""
    import resource

    env = dict(os.environ, PIEZOSTAGE_CACHE_DIR=cache_dir)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    gc_arg = "default-gc" if gc_default else "command-gc"
    res = subprocess.run([sys.executable, "-c", _CLI, gc_arg, out_dir, *extra], env=env,
                         capture_output=True,
                         text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    main_cpu = float(res.stderr.split("MAINCPU")[-1].split()[0])
    return wall, main_cpu, cpu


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
                    help="skip the runs of the command (cold, computed, --reuse)")
    args = ap.parse_args()
    out: dict[str, float] = {}
    if not args.no_command:
        # the command as a user runs it, in fresh processes: first with empty caches (the
        # ranking identifies the design models on the twin variants: cached), then computing
        # (every later run; the 5 s goal is judged on it), then with --reuse (the first fills
        # the replay cache, the later read it), then --reuse with the figures drawn again
        import glob
        import statistics

        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as rep:
            runs: dict[str, list[tuple[float, float, float]]] = {}
            # reused three times after the filling run: the first may still draw the figures
            # built from results read back (their pickles, the figure cache's key, differ)
            # computed with --jobs 1 alternated with the default (--jobs 2 on Linux): the same
            # minutes of a shared machine for both
            states = ("cold", *("computed", "computed, one process", "computed, Python's GC")
                                * 3, "reused (filling)",
                      "reused", "reused", "reused", "reused, figures drawn")
            for state in states:
                if state == "reused, figures drawn":
                    for folder in glob.glob(os.path.join(cache, "reproduce", "*", "figures")):
                        shutil.rmtree(folder)
                extra = (("--reuse",) if state.startswith("reused") else
                         ("--jobs", "1") if state.endswith("one process") else ())
                runs.setdefault(state, []).append(
                    _command(cache, os.path.join(rep, "out"), *extra,
                             gc_default=state.endswith("GC")))
            for state, res in runs.items():
                wall, main_cpu, cpu = (statistics.median(r[i] for r in res) for i in range(3))
                tag = state.replace(", figures drawn", "_draw").replace(" (filling)", "_fill") \
                    .replace(", one process", "_jobs1").replace(", Python's GC", "_default_gc")
                out[f"command_{tag}_wall"], out[f"command_{tag}_main_cpu"] = wall, main_cpu
                out[f"command_{tag}_cpu"] = cpu
                many = f" (median of {len(res)}: " + ", ".join(f"{r[0]:.2f}" for r in res) + \
                    " s)" if len(res) > 1 else ""
                print(f"piezostage reproduce --quick, caches {state}: {wall:.2f} s wall{many}, "
                      f"main process {main_cpu:.2f} s CPU, all processes {cpu:.2f} s CPU "
                      f"(floor on 2 cores {cpu / 2:.2f} s; imports included; load "
                      f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
            if "command_computed_wall" in out and "command_computed_jobs1_wall" in out:
                print(f"computed, --jobs 2 / --jobs 1: wall "
                      f"{out['command_computed_wall'] / out['command_computed_jobs1_wall']:.2f}, "
                      f"CPU of all processes "
                      f"{out['command_computed_cpu'] / out['command_computed_jobs1_cpu']:.2f}")
            if "command_computed_default_gc_cpu" in out:
                print(f"computed, the command's GC thresholds / Python's: CPU of all processes "
                      f"{out['command_computed_cpu'] / out['command_computed_default_gc_cpu']:.2f}"
                      f", main process {out['command_computed_main_cpu'] / out['command_computed_default_gc_main_cpu']:.2f}")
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
    compute = old = new = quick = hit = constrained = same = 0.0
    print(f"{'step':<22}{'compute s':>10}{'2x savefig s':>14}{'render PNG+SVG':>17}"
          f"{'PNG only':>10}{'constrained':>13}{'cached':>8}")
    run = STEPS.sections(ctx)
    with tempfile.TemporaryDirectory() as figure_cache:
        for _ in STEPS:
            t0 = time.perf_counter()
            step, sec = next(run)
            c = time.perf_counter() - t0
            o = n = q = h = k = 0.0
            for name, _cap, fig in sec.figures:
                # the same figure, untouched, for each way
                twin, one, again, cl = (pickle.loads(pickle.dumps(fig)) for _ in range(4))
                _constrained(twin)
                comparable = _constrained(cl)
                t0 = time.perf_counter()
                _old(twin)
                o += time.perf_counter() - t0
                t0 = time.perf_counter()
                render_figure(fig)
                n += time.perf_counter() - t0
                with FigurePool(0, ("png",)) as pool:  # draws it once, into the cache
                    pool.use_cache(figure_cache)
                    pool.submit(name, one)
                t0 = time.perf_counter()
                with FigurePool(0, ("png",)) as pool:  # reads it back
                    pool.use_cache(figure_cache)
                    pool.submit(name, again)
                h += time.perf_counter() - t0
                # PNG only, the margin layout against constrained layout, alternated
                # (figures with a colorbar: margins only, not in the ratio)
                one = pickle.loads(pickle.dumps(fig))
                ways = (("constrained", cl), ("margins", one)) if comparable else \
                    (("margins", one),)
                for way, f in ways[::1 if len(name) % 2 else -1]:
                    t0 = time.perf_counter()
                    render_figure(f, ("png",))
                    if way == "margins":
                        q += time.perf_counter() - t0
                        if comparable:
                            same += time.perf_counter() - t0
                    else:
                        k += time.perf_counter() - t0
            compute, old, new, quick, hit = compute + c, old + o, new + n, quick + q, hit + h
            constrained += k
            print(f"{step.key:<22}{c:>10.2f}{o:>14.2f}{n:>17.2f}{q:>10.2f}{k:>13.2f}{h:>8.2f}")
    print(f"{'all':<22}{compute:>10.2f}{old:>14.2f}{new:>17.2f}{quick:>10.2f}{constrained:>13.2f}"
          f"{hit:>8.2f}")
    print(f"PNG only, the figures without a colorbar: margin layout {same:.2f} s, constrained "
          f"layout {constrained:.2f} s ({same / constrained:.2f})")
    print(f"rendering / old: PNG+SVG {new / old:.2f}, PNG only (--quick) {quick / old:.2f}, "
          f"read back from the figure cache {hit / old:.3f}; rendering / compute: old "
          f"{old / compute:.2f}, PNG+SVG {new / compute:.2f}, PNG only {quick / compute:.2f}")
    out.update({"compute": compute, "render_old": old, "render_new": new,
                "render_quick": quick, "render_quick_comparable": same,
                "render_quick_constrained": constrained,
                "render_cached": hit})
    blas.restore_original_limits()
    if not args.no_total:
        for w, j in ((0, 1), (1, 1), (1, 2)):
            out[f"total_workers_{w}_jobs_{j}"] = t = _fresh(_TOTAL, f"{w},{j}")
            print(f"reproduce(quick=True, workers={w}, jobs={j}) in a fresh process (imports "
                  f"not counted; caches as the command left them): {t:.2f} s = "
                  f"{t / compute:.2f}x the computation")
    print(json.dumps(out))


if __name__ == "__main__":
    main()

"""`piezostage reproduce --quick`: where the time goes, and the figure rendering against the
two `savefig` calls per figure it replaces, measured in the same run.

Prints the wall time of each step's computation, of rendering its figures the old way (a PNG and
an SVG ``savefig`` each, every call laying the figure out and placing "best" legends again) and
the new way (``plotting.render_figure``: laid out once, "best" legends placed on decimated
lines, then PNG and SVG), and the total of ``reproduce(quick=True)`` with the figures rendered
here (``workers=0``) and in a worker process beside the computation (``workers=1``; on a loaded
machine the worker competes for the same cores). Goal (issue 14): reproduce --quick <= 5 s on an
idle machine; the ratios hold under load.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import tempfile
import time
import warnings

from piezostage.experiments import STEPS, reproduce
from piezostage.experiments._reproduce import Context
from piezostage.plotting import render_figure
from piezostage.stage import VirtualStage


def _old(fig) -> None:
    for fmt in ("png", "svg"):
        fig.savefig(io.BytesIO(), format=fmt, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--no-total", action="store_true", help="skip the two full reproduce runs")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # matplotlib's "best legend is slow" on the old path
    import pickle

    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    compute = old = new = 0.0
    print(f"{'step':<22}{'compute s':>10}{'2x savefig s':>14}{'render_figure s':>17}")
    for step in STEPS:
        t0 = time.perf_counter()
        sec = step.run(ctx)
        c = time.perf_counter() - t0
        o = n = 0.0
        for _name, _cap, fig in sec.figures:
            twin = pickle.loads(pickle.dumps(fig))  # the same figure, untouched, for each way
            t0 = time.perf_counter()
            _old(twin)
            o += time.perf_counter() - t0
            t0 = time.perf_counter()
            render_figure(fig)
            n += time.perf_counter() - t0
        compute, old, new = compute + c, old + o, new + n
        print(f"{step.key:<22}{c:>10.2f}{o:>14.2f}{n:>17.2f}")
    print(f"{'all':<22}{compute:>10.2f}{old:>14.2f}{new:>17.2f}   rendering: new / old = "
          f"{new / old:.2f}; figures / compute: old {old / compute:.2f}, new {new / compute:.2f}")
    out = {"compute": compute, "render_old": old, "render_new": new}
    if not args.no_total:
        with tempfile.TemporaryDirectory() as tmp:
            for w in (0, 1):
                t0 = time.perf_counter()
                reproduce(os.path.join(tmp, f"r{w}"), quick=True, workers=w)
                out[f"total_workers_{w}"] = time.perf_counter() - t0
                print(f"reproduce(quick=True, workers={w}): {out[f'total_workers_{w}']:.2f} s "
                      f"= {out[f'total_workers_{w}'] / compute:.2f}x the computation")
    print(json.dumps(out))


if __name__ == "__main__":
    main()

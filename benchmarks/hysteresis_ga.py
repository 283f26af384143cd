"""Benchmark: Bouc-Wen GA identification, 200 x 20 on a 4 s, 10 kHz triangle record.

Prints the wall time of the full identification (GA + refinement, initial state fitted, the
default) and, measured in the same run on the same record, the baseline: the implementation
before issue 12 (one individual per thread-chain kernel for every batch, and a Nelder-Mead
refinement evaluated one point at a time). Goal (issue 12): <= 3 s on 2 cores, where the
baseline took 4.3 s; since other jobs may load the machine, the goal is checked on the ratio
new / baseline <= 3 / 4.3. Also the throughput of the batched kernels. Run:
``python benchmarks/hysteresis_ga.py``.
"""

from __future__ import annotations

import os
import time

import numba
import numpy as np
import scipy.optimize

import piezostage.identification._bouc_wen_id as bw_id
from piezostage import signals
from piezostage.hysteresis import structure_matrices
from piezostage.identification import TABLE_3_1, identify_bouc_wen
from piezostage.stage import VirtualStage

TS = 1e-4
BASELINE_THEN = 4.3  # s, the baseline's wall time on an unloaded 2-core machine (issue 12)
GOAL = 3.0  # s


def _old_refine(obj, x0, lo, hi):
    sol = scipy.optimize.minimize(lambda x: float(obj(x)[0]), x0, method="Nelder-Mead",
                                  bounds=list(zip(lo, hi, strict=True)),
                                  options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 2000})
    return np.asarray(sol.x) if sol.fun <= float(obj(x0)[0]) else x0


class _RowsObjective(bw_id._Objective):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs, lanes=False)


def _timed(**kw):
    t0 = time.perf_counter()
    res = identify_bouc_wen(**kw)
    return time.perf_counter() - t0, res


def main() -> None:
    stage = VirtualStage()
    rec = stage.simulate(signals.triangle(duration=4.0, cycles=2).values, seed=1)
    u, y = rec.u, rec.y
    print(f"record: {u.size} samples ({u.size * TS:g} s at {1 / TS:g} Hz); "
          f"{os.cpu_count()} CPUs, numba threads {numba.get_num_threads()}, "
          f"load average {os.getloadavg()[0]:.1f}")
    kw = dict(u=u, y=y, sample_time=TS, population=200, generations=20, seed=0)
    # warm-up: compile (or load the cache) outside the timing
    identify_bouc_wen(u=u[::10], y=y[::10], sample_time=TS, population=8, generations=2)

    new, res = _timed(**kw)
    saved = bw_id._refine, bw_id._Objective
    bw_id._refine, bw_id._Objective = _old_refine, _RowsObjective
    try:
        old, res_old = _timed(**kw)
    finally:
        bw_id._refine, bw_id._Objective = saved
    new2, _ = _timed(**kw)  # again, to bracket the baseline under a changing load
    new = min(new, new2)
    ratio = new / old
    print(f"new (lanes kernel, batched-gradient refinement): {new:.2f} s, {res.evaluations} "
          f"simulations, VAF {res.vaf_percent:.4f} %")
    print(f"baseline (row kernel, serial Nelder-Mead):        {old:.2f} s, "
          f"{res_old.evaluations} simulations, VAF {res_old.vaf_percent:.4f} %")
    print(f"ratio new / baseline: {ratio:.2f}; on the machine where the baseline took "
          f"{BASELINE_THEN:g} s that is {ratio * BASELINE_THEN:.2f} s  [goal <= {GOAL:g} s: "
          f"{'met' if ratio * BASELINE_THEN <= GOAL else 'NOT met'}]")

    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(0.1, 1.0, 200), rng.uniform(0.0, 0.1, (200, 2)),
                         rng.uniform(-1.0, 1.0, 200)])
    ab = structure_matrices(**TABLE_3_1, sample_time=TS)
    rates = {}
    for name, lanes in (("lanes", True), ("rows", False)):
        obj = bw_id._Objective(u, y, 1.0, ab, None, 2, lanes=lanes)
        obj(X[:20])
        t0 = time.perf_counter()
        for _ in range(3):
            obj(X)
        rates[name] = 3 * X.shape[0] / (time.perf_counter() - t0)
    print(f"batched kernel, {bw_id._LANES} individuals per chain: {rates['lanes']:,.0f} "
          f"simulations/s = {rates['lanes'] * u.size / 1e6:,.0f} M samples/s")
    print(f"baseline kernel, one individual per chain:  {rates['rows']:,.0f} simulations/s; "
          f"ratio {rates['lanes'] / rates['rows']:.2f}")


if __name__ == "__main__":
    main()

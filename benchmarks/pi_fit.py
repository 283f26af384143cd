"""Benchmark: Prandtl-Ishlinskii identification (16 play operators) on a measured record.

The record is the P-885 piezo identification run (8027 samples, ../shared/data, as the tests
use it) or, where that folder is absent, a virtual-stage sine record of the same length. Times
the classical fit with each initial state and the modified one (8 dead zones), and a baseline
measured in the same run: the same weight problem solved by ``scipy.optimize.lsq_linear``
(bounded-variable least squares) on the full N x n matrix, which is what a straightforward
implementation does. Goal (issue 12): a fit <= 0.5 s. Run: ``python benchmarks/pi_fit.py``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import scipy.optimize

from piezostage.data import read_record
from piezostage.hysteresis import play_operators
from piezostage.identification import identify_prandtl_ishlinskii

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / \
    "piezo-p885-micromanipulator" / "Model_Vi_Do.dat"
GOAL = 0.5  # s


def _record():
    if DATA.is_file():
        return read_record(DATA, columns={"u": "1", "y": "5:um"}, sample_time=0.005), DATA.name
    from piezostage import signals
    from piezostage.stage import VirtualStage

    st = VirtualStage()
    sig = signals.sine(frequency=1.0, amplitude=75.0, offset=75.0, duration=0.8027,
                       sample_time=1e-4)
    return st.simulate(sig.values, seed=0), "virtual-stage sine"


def _best(f, repeat=3):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    rec, name = _record()
    print(f"record: {name}, {len(rec)} samples; {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f}")
    identify_prandtl_ishlinskii(rec, initial_state="virgin")  # compile outside the timing
    rows = []
    for state in ("virgin", "exercised", "fit"):
        t, res = _best(lambda s=state: identify_prandtl_ishlinskii(rec, initial_state=s))
        rows.append((f"classical, initial state {state}", t, res.vaf_percent))
    t, res = _best(lambda: identify_prandtl_ishlinskii(rec, n_deadzone=8, initial_state="fit"))
    rows.append(("modified (8 dead zones), initial state fit", t, res.vaf_percent))

    u = rec.u
    v = u - u.min()
    r = np.arange(16) * v.max() / 16

    def baseline():
        P = play_operators(v, r, np.full(16, v[0]))
        A = np.hstack([P, np.ones((P.shape[0], 1))])
        lb = np.r_[np.zeros(16), -np.inf]
        return scipy.optimize.lsq_linear(A, rec.y, bounds=(lb, np.inf), method="bvls")

    t_base, _ = _best(baseline)
    t_virgin = rows[0][1]
    for label, t, v_ in rows:
        print(f"{label:45s} {t * 1e3:7.1f} ms  VAF {v_:.3f} %  "
              f"[goal <= {GOAL * 1e3:.0f} ms: {'met' if t <= GOAL else 'NOT met'}]")
    print(f"baseline (one lsq_linear bvls solve, virgin state): {t_base * 1e3:.1f} ms; "
          f"ratio classical virgin / baseline {t_virgin / t_base:.2f}")


if __name__ == "__main__":
    main()

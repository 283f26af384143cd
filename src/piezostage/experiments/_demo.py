"""A short tour of the virtual stage.

The 150 V step (stroke, thesis 3.8) and the triangle test (hysteresis loop, Fig. 3.10-3.12).
"""

from __future__ import annotations

import numpy as np

from .. import signals
from .._frozen import frozen
from ..hysteresis import loop_width
from ..stage import StageResponse, VirtualStage

__all__ = ["DemoResult", "run_demo"]


@frozen
class DemoResult:
    """Results of :func:`run_demo` (SI units).

    Attributes
    ----------
    step : StageResponse
        The step from ``voltage_min`` to ``voltage_max`` at 0.1 s (1.1 s in all).
    triangle : StageResponse
        Two cycles of a ``voltage_min -> voltage_max -> voltage_min`` triangle in 4 s.
    stroke : float
        Measured step response, mean of the last 0.1 s minus mean of the first 0.1 s, m.
    loop_width : float
        Loop width of the triangle's second cycle (:func:`~piezostage.hysteresis.loop_width`),
        fraction of the output range.
    step_voltage : float
        Height of the step, V.
    """

    step: StageResponse
    triangle: StageResponse
    stroke: float
    loop_width: float
    step_voltage: float


def run_demo(stage: VirtualStage | None = None, *, seed: int = 0) -> DemoResult:
    """Simulate a step to the stack's maximum voltage and a 0 -> max -> 0 triangle.

    Parameters
    ----------
    stage : VirtualStage, optional
        Default ``VirtualStage()``.
    seed : int, optional
        Noise seed of the step run (the triangle uses ``seed + 1``).

    Returns
    -------
    DemoResult
        Both runs, the stroke (m) and the loop width.

    Examples
    --------
    The default twin is calibrated to the thesis's 153 um at 150 V (thesis 3.8):

    >>> from piezostage.experiments import run_demo
    >>> demo = run_demo(seed=0)
    >>> round(demo.stroke * 1e6), bool(0.1 < demo.loop_width < 0.2)
    (153, True)
    """
    stage = stage if stage is not None else VirtualStage()
    p = stage.params
    v = p.voltage_max - p.voltage_min
    st = stage.simulate(signals.step(amplitude=v, offset=p.voltage_min, step_time=0.1,
                                     duration=1.1).values, seed=seed)
    tri = stage.simulate(signals.triangle(amplitude=v / 2, offset=p.voltage_min + v / 2,
                                          duration=4.0, cycles=2).values, seed=seed + 1)
    stroke = float(np.mean(st.y[-1000:]) - np.mean(st.y[:1000]))
    last = tri.t >= 2.0
    return DemoResult(step=st, triangle=tri, stroke=stroke,
                      loop_width=loop_width(tri.u[last], tri.y[last]), step_voltage=v)

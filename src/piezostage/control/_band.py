"""Where a full-range periodic motion fits: the band a stage reaches at a given frequency.

A 0-150 V amplifier cannot pull the stage below the position 0 V leaves it at, and creep moves
that position: after the first rise the stack's creep holds the stage above its rest position
at every trough, and a little higher each period (the slow creep terms build up). So a sine
that asks for the rest position at its troughs (the thesis's 0-150 um, Fig. 3.29) sends the
amplifier to its rail there, whatever the controller.

:func:`sine_band` measures the band as an experiment would, with the sensor: the stage driven
open loop by the full-range voltage sine ``u_min + (u_max - u_min) (1 - cos 2 pi f t) / 2``;
in each period, the mean measured position over ``+-window`` around the trough (voltage within
``(u_max - u_min) (1 - cos(2 pi f window)) / 2`` of ``u_min``, 0.04 V for 5 ms at 1 Hz) and
around the crest. The band that holds over the whole record is from the highest trough to the
lowest crest. A closed loop asking for less than the full range holds the stage inside it
with a margin, since its voltage then swings less than the open-loop test's.
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive
from ..stage import VirtualStage

__all__ = ["SineBand", "sine_band"]


@frozen
class SineBand:
    """The positions a full-range voltage sine reaches, period by period (m).

    Attributes
    ----------
    frequency : float
        Hz.
    troughs, crests : ndarray
        Mean measured position around each period's lowest and highest voltage, m.
    low, high : float
        The band over the whole record: the highest trough and the lowest crest, m.
    """

    frequency: float
    troughs: np.ndarray
    crests: np.ndarray
    low: float
    high: float

    @property
    def width(self) -> float:
        """``high - low``, m."""
        return self.high - self.low

    @property
    def centre(self) -> float:
        """``(low + high) / 2``, m: where a sine fits with equal margins."""
        return 0.5 * (self.low + self.high)


def sine_band(stage: VirtualStage | None = None, *, frequency: float = 1.0,
              periods: int = 5, window: float = 0.005, seed: int = 0) -> SineBand:
    """Measure the band a full-range voltage sine reaches (see the module).

    Parameters
    ----------
    stage : VirtualStage, optional
        Default ``VirtualStage()``; run from its rest state.
    frequency : float
        Of the sine, Hz (> 0, at least 4 samples of ``window`` per half period).
    periods : int
        Periods to run (>= 1); the thesis's sine record is 5 s at 1 Hz.
    window : float
        Half-width of the averaging window around each trough and crest, s (> 0, below a
        quarter period).
    seed : int
        Sensor noise seed.

    Returns
    -------
    SineBand
        Troughs and crests per period and the band, m.
    """
    stage = stage if stage is not None else VirtualStage()
    check_positive("frequency", frequency, unit="Hz")
    check_positive("window", window, unit="s")
    if isinstance(periods, bool) or not isinstance(periods, int | np.integer) or periods < 1:
        raise ParameterError("periods", periods, "an integer >= 1")
    p = stage.params
    ts = p.sample_time
    n_period = int(round(1.0 / (frequency * ts)))
    w = int(round(window / ts))
    if w < 1 or 4 * w >= n_period:
        raise ParameterError("window", window, f"[{ts:g}, {0.25 / frequency:g}) s (a sample to "
                             "a quarter period)", unit="s")
    t = np.arange(periods * n_period) * ts
    u = p.voltage_min + (p.voltage_max - p.voltage_min) * 0.5 * (
        1.0 - np.cos(2.0 * np.pi * frequency * t))
    y = stage.simulate(u, seed=seed).y
    troughs, crests = [], []
    for k in range(periods):
        a = k * n_period
        crest = a + n_period // 2
        crests.append(float(np.mean(y[crest - w: crest + w + 1])))
        if k > 0:  # the first trough is the rest position the record starts from
            troughs.append(float(np.mean(y[a - w: a + w + 1])))
    end = y[-w - 1:]  # the last trough, from one side
    troughs.append(float(np.mean(end)))
    tr, cr = np.array(troughs), np.array(crests)
    return SineBand(frequency=float(frequency), troughs=tr, crests=cr, low=float(tr.max()),
                    high=float(cr.min()))

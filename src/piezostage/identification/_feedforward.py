"""Inverse Bouc-Wen feedforward (thesis 3.3) and its open-loop check on the virtual stage.

Given a desired displacement ``x_d(t)``, the feedforward inverts the identified model of
Eq. (3.2)-(3.3): first the structure, ``x_h = x_d + (b/k) x_d' + (m/k) x_d''`` (exact for the
2nd-order structure; derivatives by central differences of the smooth trajectory), then the
hysteresis, ``d u - h(u) = x_h - offset``, solved sample by sample
(:func:`~piezostage.hysteresis.invert_bouc_wen`). A Prandtl-Ishlinskii model is inverted by its
exact analytic inverse (quasi-static: it has no structure). Both start from the model's stored
initial state. The command is advanced by one sample because the sensor reads sample k before
command k acts.

:func:`compare_feedforward` drives the virtual stage open loop twice along the same desired
sine, once with a linear voltage map (the best straight line u = a x + c through the model's
loop) and once with the feedforward, and reports the hysteresis loop width of each (largest
gap between the rising and the falling branch of y against x_d, in % of the range).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_integer, check_positive, check_range
from ..hysteresis import invert_bouc_wen, loop_width
from ._model_file import BoucWenModel, PrandtlIshlinskiiModel

__all__ = ["FeedforwardComparison", "compare_feedforward", "hysteresis_feedforward"]


def hysteresis_feedforward(
    model: BoucWenModel | PrandtlIshlinskiiModel,
    x_desired: np.ndarray,
    *,
    sample_time: float,
    u_min: float = 0.0,
    u_max: float = 150.0,
    dynamics: bool = True,
    u0: float | None = None,
) -> np.ndarray:
    """Compute the voltage (V) that makes ``model`` follow ``x_desired`` (m).

    Parameters
    ----------
    model : BoucWenModel or PrandtlIshlinskiiModel
        A Bouc-Wen model must be physical (invertible, see
        ``BoucWenParameters.physical_problems``). A Prandtl-Ishlinskii model is inverted
        exactly and analytically (:meth:`~piezostage.hysteresis.PrandtlIshlinskii.inverse`); it
        has no structure, so its inverse is quasi-static whatever ``dynamics`` says.
    x_desired : array_like
        Desired displacement, m, sampled at ``sample_time``.
    sample_time : float
        s.
    u_min, u_max : float
        Amplifier range, V: the command is limited to it (saturation, not a silent change of
        the request; :func:`compare_feedforward` reports how many samples saturate).
    dynamics : bool
        Also invert the structure (default); False gives the quasi-static inverse.
    u0 : float, optional
        Voltage at which the stage rests before the first sample; default the model's
        ``rest_voltage`` (where its stored initial state holds) if it is inside the range, else
        ``u_min``. The state there is the model's stored one moved to ``u0``
        (``BoucWenModel.state_at``).

    Returns
    -------
    ndarray
        Voltage, V, one sample per sample of ``x_desired``, advanced by one sample (the stage
        reads sample k before ``u[k]`` acts).
    """
    check_positive("sample_time", sample_time, unit="s")
    x = np.asarray(x_desired, dtype=float)
    if x.ndim != 1 or x.size < 3 or not np.all(np.isfinite(x)):
        raise ParameterError("x_desired", f"array of shape {x.shape}",
                             "a finite 1-D trajectory, >= 3 samples")
    if u0 is None:
        rv = model.rest_voltage
        start = rv if rv is not None and u_min <= rv <= u_max else u_min
    else:
        start = check_range("u0", u0, u_min, u_max, unit="V")
    if isinstance(model, PrandtlIshlinskiiModel):
        from ._prandtl_ishlinskii_id import pi_state_at

        op = dataclasses.replace(model.operator, initial=pi_state_at(model, float(start)))
        u = np.clip(op.inverse().apply(x), u_min, u_max)
        return np.concatenate([u[1:], u[-1:]])
    xh = x - model.offset
    if dynamics:
        v = np.gradient(x, sample_time)
        a = np.gradient(v, sample_time)
        xh = xh + (model.damping / model.stiffness) * v + (model.mass / model.stiffness) * a
    u = invert_bouc_wen(xh, model.hysteresis, h0=model.state_at(float(start)), u0=float(start),
                        u_min=u_min, u_max=u_max, play=model.play)
    return np.concatenate([u[1:], u[-1:]])


@frozen
class FeedforwardComparison:
    """Open-loop tracking of a desired sine on the virtual stage, without and with feedforward.

    Attributes
    ----------
    t, x_desired : ndarray
        s, m.
    u_linear, y_linear : ndarray
        Linear voltage map (V) and the stage's measured response (m).
    u_feedforward, y_feedforward : ndarray
        Inverse Bouc-Wen feedforward (V) and the response (m).
    width_linear, width_feedforward : float
        Loop width of y against x_d over the last cycle, fraction of the range.
    rms_linear, rms_feedforward : float
        RMS tracking error over the last cycle, m.
    saturated : int
        Feedforward samples at the amplifier's limits.
    evaluated : ndarray of bool
        The samples of the last cycle, over which widths and errors are computed.
    """

    t: np.ndarray
    x_desired: np.ndarray
    u_linear: np.ndarray
    y_linear: np.ndarray
    u_feedforward: np.ndarray
    y_feedforward: np.ndarray
    width_linear: float
    width_feedforward: float
    rms_linear: float
    rms_feedforward: float
    saturated: int
    evaluated: np.ndarray

    @property
    def reduction(self) -> float:
        """Loop-width reduction, width_linear / width_feedforward (inf for a zero width)."""
        return self.width_linear / self.width_feedforward if self.width_feedforward > 0 \
            else float("inf")

    def to_dict(self) -> dict:
        """Return the figures as a JSON-ready dictionary (SI units).

        Returns
        -------
        dict
            Loop widths (percent), reduction, RMS errors (m) and saturated samples.
        """
        return {"loop_width_linear_percent": 100 * self.width_linear,
                "loop_width_feedforward_percent": 100 * self.width_feedforward,
                "reduction": self.reduction, "rms_error_linear": self.rms_linear,
                "rms_error_feedforward": self.rms_feedforward, "saturated_samples": self.saturated}


def compare_feedforward(
    model: BoucWenModel | PrandtlIshlinskiiModel,
    stage=None,
    *,
    x_min: float = 15e-6,
    x_max: float = 140e-6,
    frequency: float = 1.0,
    cycles: int = 2,
    dynamics: bool = True,
    seed: int = 0,
) -> FeedforwardComparison:
    """Track ``x_min .. x_max`` (m) with a sine of ``frequency`` Hz on the virtual stage.

    Parameters
    ----------
    model : BoucWenModel or PrandtlIshlinskiiModel
        Identified model.
    stage : VirtualStage, optional
        Default ``VirtualStage()``.
    x_min, x_max : float
        Range of the desired sine, m.
    frequency : float
        Hz (thesis 3.7: 1 Hz).
    cycles : int
        Cycles; the last one is evaluated.
    dynamics : bool
        Also invert the structure (see :func:`hysteresis_feedforward`).
    seed : int
        Seed of the stage's measurement noise (both runs use it).

    Returns
    -------
    FeedforwardComparison
        Both runs and their figures over the last cycle.
    """
    from .. import signals
    from ..stage import VirtualStage

    stage = VirtualStage() if stage is None else stage
    p = stage.params
    check_positive("x_max", x_max, unit="m")
    check_range("x_min", x_min, -np.inf, x_max, unit="m", high_open=True)
    check_positive("frequency", frequency, unit="Hz")
    cycles = check_integer("cycles", cycles, low=1, high=1000)
    ts = p.sample_time
    sig = signals.sine(frequency=frequency, amplitude=0.5 * (x_max - x_min),
                       offset=0.5 * (x_max + x_min), duration=cycles / frequency, sample_time=ts)
    xd = sig.values
    # linear map: least-squares line u = a x + c through the model's loop over the full range
    tri = signals.triangle(amplitude=0.5 * (p.voltage_max - p.voltage_min),
                           offset=0.5 * (p.voltage_max + p.voltage_min), duration=2.0, cycles=2,
                           sample_time=ts)
    from ._validation import simulate_model

    xm = simulate_model(model, tri.values, sample_time=ts)
    a, c = np.polyfit(xm, tri.values, 1)
    u_lin = a * xd + c
    u_ff = hysteresis_feedforward(model, xd, sample_time=ts, u_min=p.voltage_min,
                                  u_max=p.voltage_max, dynamics=dynamics)
    for name, uu in (("x_min", u_lin.min()), ("x_max", u_lin.max())):
        if not (p.voltage_min <= uu <= p.voltage_max):
            raise ParameterError(name, x_min if name == "x_min" else x_max,
                                 "a range the linear map keeps inside "
                                 f"[{p.voltage_min:g}, {p.voltage_max:g}] V", unit="m")
    r_lin = stage.simulate(u_lin, seed=seed)
    r_ff = stage.simulate(u_ff, seed=seed)
    last = sig.t >= sig.t[-1] + ts - 1.0 / frequency
    eps = 1e-9 * (p.voltage_max - p.voltage_min)
    sat = int(np.sum((u_ff <= p.voltage_min + eps) | (u_ff >= p.voltage_max - eps)))

    def rms(y):
        return float(np.sqrt(np.mean((y[last] - xd[last]) ** 2)))

    return FeedforwardComparison(
        t=sig.t, x_desired=xd, u_linear=u_lin, y_linear=r_lin.y, u_feedforward=u_ff,
        y_feedforward=r_ff.y, width_linear=loop_width(xd[last], r_lin.y[last]),
        width_feedforward=loop_width(xd[last], r_ff.y[last]), rms_linear=rms(r_lin.y),
        rms_feedforward=rms(r_ff.y), saturated=sat, evaluated=last)

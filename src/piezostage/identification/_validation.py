"""Time-domain validation of an identified model on a record.

Thesis 3.2, Fig. 3.7; 3.4, Fig. 3.15. Either
 kind of model is simulated on the record's input ``u`` (V) and compared with its output
``y`` (m): VAF (Eq. 3.4), RMS and largest error. A transfer function is discretised with a zero
-order hold at the record's sample time (the DAQ's), starts at rest at ``u[0]`` and reads sample
k before ``u[k]`` acts, like the virtual stage; a Bouc-Wen model runs Eq. (3.2)-(3.3) the same
way. When the input is a single step (the 120 V test of 3.2), the step figures of the record
and of the model are compared too.
"""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import scipy.signal

from .._errors import ParameterError
from .._frozen import frozen
from ..data import Record
from ..metrics import StepInfo, max_abs_error, rms_error, step_info, vaf
from ._bouc_wen_id import simulate_bouc_wen_model
from ._model_file import BoucWenModel, PrandtlIshlinskiiModel
from ._plant_model import PlantModel

__all__ = ["ValidationResult", "detect_step", "min_validation_samples", "simulate_model",
           "validate_model"]


@frozen
class ValidationResult:
    """A model against a record.

    Attributes
    ----------
    vaf_percent : float
        Eq. (3.4), percent.
    rms_error, max_error : float
        m.
    t, y, y_model : ndarray
        s, m (measured), m (model).
    step_time : float or None
        Time of the input step, s, when the input is a single step.
    measured_step, model_step : StepInfo or None
        Step figures (peak, overshoot, settling into +/-2 %) of record and model.
    initial_state : dict
        For a hysteresis model: how its state at the first sample was set (see
        :func:`~piezostage.identification.record_initial_state`); empty for a linear model.
    """

    vaf_percent: float
    rms_error: float
    max_error: float
    t: np.ndarray
    y: np.ndarray
    y_model: np.ndarray
    step_time: float | None = None
    measured_step: StepInfo | None = None
    model_step: StepInfo | None = None
    initial_state: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        """Return the figures as a JSON-ready dictionary (SI units).

        Returns
        -------
        dict
            VAF (percent), RMS and maximum errors (m), and the step figures when there is a step.
        """
        out = {"vaf_percent": self.vaf_percent, "rms_error": self.rms_error,
               "max_error": self.max_error}
        if self.initial_state:
            out["initial_state"] = self.initial_state
        if self.measured_step is not None:
            out["step_time"] = self.step_time
            for name, info in (("measured_step", self.measured_step),
                               ("model_step", self.model_step)):
                out[name] = {k: getattr(info, k) for k in (
                    "rise_time", "settling_time", "overshoot_percent", "peak", "peak_time",
                    "initial_value", "final_value")}
        return out


def simulate_model(model, u: np.ndarray, *, sample_time: float, state=None) -> np.ndarray:
    """Simulate a transfer function, a Bouc-Wen or a Prandtl-Ishlinskii model on a voltage.

    Parameters
    ----------
    model : PlantModel, control.TransferFunction, BoucWenModel or PrandtlIshlinskiiModel
        A transfer function must be proper and stable (m/V). A PlantModel's ``delay`` (s,
        beyond the ZOH's half sample) delays its output, rounded to whole samples plus a
        linear interpolation of the fraction.
    u : array_like
        Voltage, V, held over each sample (ZOH); at rest at ``u[0]`` before.
    sample_time : float
        s.
    state : float or ndarray, optional
        Hysteresis state at the first sample: h0 in m for Bouc-Wen, the play outputs (V) for
        Prandtl-Ishlinskii; default the model's stored one. Not used by a transfer function.

    Returns
    -------
    ndarray
        Output, m, one sample per sample of ``u``.

    Examples
    --------
    A first-order lag at rest at 0 V after a 1 V step reaches ``1 - exp(-1)`` of its gain one
    time constant later (the ZOH is exact for a step):

    >>> import control as ct
    >>> import numpy as np
    >>> from piezostage.identification import simulate_model
    >>> tau, ts = 1e-3, 1e-4
    >>> u = np.r_[0.0, np.ones(20)]
    >>> y = simulate_model(ct.tf([2e-6], [tau, 1.0]), u, sample_time=ts)
    >>> round(float(y[11] / 2e-6), 6), round(1 - np.exp(-1.0), 6)
    (0.632121, 0.632121)
    """
    u = np.ascontiguousarray(u, dtype=float)
    if u.ndim != 1 or u.size < 2 or not np.all(np.isfinite(u)):
        raise ParameterError("u", f"array of shape {u.shape}", "a finite 1-D signal, >= 2 samples")
    if isinstance(model, BoucWenModel):
        return simulate_bouc_wen_model(model, u, sample_time=sample_time, h0=state)
    if isinstance(model, PrandtlIshlinskiiModel):
        return model.simulate(u, initial=state)
    plant = model if isinstance(model, PlantModel) else None
    if plant is not None:
        model = plant.tf
    if not isinstance(model, ct.TransferFunction):
        raise ParameterError("model", type(model).__name__,
                             "a PlantModel, a control.TransferFunction, a BoucWenModel or a "
                             "PrandtlIshlinskiiModel")
    num = np.asarray(model.num[0][0], dtype=float)
    den = np.asarray(model.den[0][0], dtype=float)
    if num.size > den.size:
        raise ParameterError("model", model, "a proper transfer function")
    if np.any(np.roots(den).real >= 0):
        raise ParameterError("model", model, "a stable model (poles in Re s < 0) to simulate")
    sysd = ct.c2d(ct.ss(model), sample_time, method="zoh")
    p = sysd.poles()
    z = sysd.zeros()
    # gain from the DC gain, which the ZOH keeps exactly (better conditioned than ss2zpk)
    k = float(np.real(ct.dcgain(model) * np.prod(1.0 - p) / np.prod(1.0 - z)))
    sos = scipy.signal.zpk2sos(z, p, k)
    zi = scipy.signal.sosfilt_zi(sos) * u[0]  # at rest at u[0]
    y, _ = scipy.signal.sosfilt(sos, u, zi=zi)
    # zpk2sos pads the missing zeros at z = 0, i.e. advances by the relative degree: undo it
    r = p.size - z.size
    if r > 0:
        y = np.concatenate([np.full(min(r, y.size), y[0]), y[:-r]])
    delay = (plant.delay if plant is not None else 0.0) / sample_time
    if delay > 0:
        k = np.arange(y.size) - delay
        y = np.interp(k, np.arange(y.size), y, left=y[0])
    return y


def detect_step(t: np.ndarray, u: np.ndarray) -> float | None:
    """Find the time of the single step in ``u``.

    The input must sit at its first value (within 2 % of the jump), move monotonically to its
    last value within at most ``max(50, N / 100)`` samples (an amplifier's slew) and stay there.

    Parameters
    ----------
    t : array_like
        Sample times, s.
    u : array_like
        Input, V.

    Returns
    -------
    float or None
        Time of the first sample off the initial level, s; None if ``u`` is not one step
        between two levels.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.identification import detect_step
    >>> t = np.arange(10) * 0.1
    >>> detect_step(t, np.r_[np.zeros(4), np.full(6, 5.0)])
    0.4
    >>> detect_step(t, np.r_[np.zeros(3), 5.0, 0.0, np.full(5, 5.0)]) is None  # back and forth
    True
    """
    u = np.asarray(u, dtype=float)
    jump = float(u[-1] - u[0])
    if jump == 0 or u.size < 4:
        return None
    tol = 0.02 * abs(jump)
    low = np.abs(u - u[0]) <= tol
    high = np.abs(u - u[-1]) <= tol
    k0 = int(np.argmin(low))  # first sample off the initial level
    k1 = int(np.argmax(high))  # first sample on the final level
    if k0 == 0 or k1 < k0 or not np.all(low[:k0]) or not np.all(high[k1:]):
        return None
    ramp = u[k0 - 1:k1 + 1] * np.sign(jump)
    if k1 - k0 > max(50, u.size // 100) or np.any(np.diff(ramp) < 0):
        return None
    return float(t[k0])


def min_validation_samples(model, *, sample_time: float) -> int:
    """Fewest samples of a record on which :func:`validate_model` can judge ``model``.

    The simulated output starts at rest at ``u[0]``; it answers the first change of the input
    (at sample 1 at the earliest) only ``lag`` samples later: 1 for a transfer function or a
    Bouc-Wen model (the sensor reads sample k before ``u[k]`` acts) plus the whole samples of
    a transfer function's ``delay``, 0 for the static Prandtl-Ishlinskii operator. The samples
    before are the initial condition, not a prediction, and a VAF (a ratio of variances)
    needs at least two predicted samples: ``1 + lag + 2`` in all. Below it the VAF is 0 %
    whatever the model (the 2-sample record of issue 14).

    Parameters
    ----------
    model : PlantModel, control.TransferFunction, BoucWenModel or PrandtlIshlinskiiModel
    sample_time : float
        s.

    Returns
    -------
    int
        The minimum record length, samples.
    """
    if isinstance(model, PrandtlIshlinskiiModel):
        lag = 0
    else:
        # 1e-9: a delay of a whole number of samples that is a rounding below it
        delay = model.delay if isinstance(model, PlantModel) else 0.0
        lag = 1 + int(np.floor(delay / sample_time + 1e-9))
    return 1 + lag + 2


def validate_model(model, record: Record, *, initial_state: str | None = None
                   ) -> ValidationResult:
    """Simulate ``model`` on ``record.u`` and compare with ``record.y``.

    Parameters
    ----------
    model : PlantModel, control.TransferFunction, BoucWenModel or PrandtlIshlinskiiModel
        As in :func:`simulate_model`.
    record : Record
        Voltage (V) and measured output (m).
    initial_state : {"fit", "virgin", "exercised", "stored"}, optional
        Hysteresis models only: the state at the record's first sample (see
        :func:`~piezostage.identification.record_initial_state`); default the model's own
        ``initial_state`` (so a model identified with "fit" has the one scalar of its state
        estimated on the validation record, parameters fixed, and says so).

    Returns
    -------
    ValidationResult
        The simulated output and its VAF (percent) and errors (m) against the record.

    Raises
    ------
    ParameterError
        ``record`` shorter than :func:`min_validation_samples`, or a constant output.
    """
    from ._initial_state import record_initial_state

    ts = record.sample_time
    n_min = min_validation_samples(model, sample_time=ts)
    if len(record) < n_min:
        raise ParameterError("record", len(record), f">= {n_min} samples (the model answers "
                             f"the input {n_min - 3} sample(s) late, and a VAF needs two "
                             "samples it predicts)", unit="samples")
    y = np.asarray(record.y, dtype=float)
    if np.ptp(y) == 0:
        raise ParameterError("data", "a constant output y", "a record with a response")
    info: dict = {}
    state = None
    if isinstance(model, BoucWenModel | PrandtlIshlinskiiModel):
        state, info = record_initial_state(model, record.u, y, sample_time=ts,
                                           mode=initial_state)
    elif initial_state is not None:
        raise ParameterError("initial_state", initial_state,
                             "None for a transfer function (it applies to hysteresis models)")
    ym = simulate_model(model, record.u, sample_time=ts, state=state)
    res = dict(vaf_percent=vaf(y, ym), rms_error=rms_error(y, ym), max_error=max_abs_error(y, ym),
               t=record.t, y=y, y_model=ym, initial_state=info)
    ts_step = detect_step(record.t, record.u)
    if ts_step is not None:
        # the step is seen one sample later (the sensor reads before the command acts)
        t0 = ts_step + ts
        res.update(step_time=ts_step,
                   measured_step=step_info(record.t, y, step_time=t0),
                   model_step=step_info(record.t, ym, step_time=t0))
    return ValidationResult(**res)

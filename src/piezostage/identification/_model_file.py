"""Model files: the identified models every later command reads (``--out model.json``).

Three kinds, all JSON in SI units with the input ``u`` in V and the output ``y`` in m::

    {"kind": "transfer_function", "num": [...], "den": [...], "order": n,
     "fit_percent": x, "delay": s, "phase_lag": rad, "source": "..."}

``num`` and ``den`` are in descending powers of s (a continuous-time model u [V] -> y [m],
thesis Eq. 3.1's form); ``delay`` is the plant's pure delay in s beyond the half sample of a
zero-order hold (the plant is ``G(s) exp(-s delay)``), ``phase_lag`` a constant phase lag in rad
fitted beside the model (reported, not part of the plant); both optional (0). Then::

    {"kind": "bouc_wen", "mass": .., "stiffness": .., "damping": .., "d": .., "alpha": ..,
     "beta": .., "gamma": .., "n": 1.0, "offset": .., "vaf_percent": .., "rest_state": ..,
     "initial_state": "fit", "rest_voltage": .., "play": V, "source": "..."}

the Bouc-Wen structure model of thesis Eq. (3.2)-(3.3) in piezostage's sign convention
(:mod:`piezostage.hysteresis`): mass kg, stiffness N/m, damping N s/m, ``d`` m/V, ``beta`` and
``gamma`` 1/V for ``n = 1``, ``offset`` m (added to the model output), ``rest_state`` m at
``rest_voltage`` V, ``play`` the half-width of a play operator ahead of the state, V (optional,
0: the thesis's plain operator). And::

    {"kind": "prandtl_ishlinskii", "thresholds": [V], "weights": [m/V], "initial": [V],
     "deadzone_thresholds": [], "deadzone_weights": [], "u_offset": V, "y_offset": m,
     "initial_state": "fit", "rest_voltage": V, "vaf_percent": .., "source": "..."}

a (modified, with dead zones) Prandtl-Ishlinskii operator
(:class:`~piezostage.hysteresis.PrandtlIshlinskii`). Files are written atomically;
:func:`load_model` checks every field and names the one that is wrong.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import control as ct
import numpy as np

from .._atomic import atomic_write_text
from .._errors import DataFileError, ParameterError
from .._frozen import frozen
from ..hysteresis import BoucWenParameters, PrandtlIshlinskii, PrandtlIshlinskiiInverse
from ._plant_model import PlantModel

__all__ = ["INITIAL_STATES", "BoucWenModel", "PrandtlIshlinskiiModel", "load_model", "save_model"]

INITIAL_STATES = ("fit", "virgin", "exercised")


def _check_rest_voltage(v) -> None:
    if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)
                          or not math.isfinite(v)):
        raise ParameterError("rest_voltage", v, "a finite voltage or None", unit="V")

_TF_KEYS = ("kind", "num", "den", "order", "fit_percent", "source")
# every field a file of each kind may hold (the required ones are the *_KEYS but "source")
_OPTIONAL_KEYS = {"transfer_function": ("delay", "phase_lag"),
                  "bouc_wen": ("rest_state", "initial_state", "rest_voltage", "play"),
                  "prandtl_ishlinskii": ("initial_state", "rest_voltage")}
# physical ranges of the scalar fields: (test, valid range in words)
_RANGES = {
    "mass": (lambda v: v > 0, "> 0 kg"),
    "stiffness": (lambda v: v > 0, "> 0 N/m"),
    "damping": (lambda v: v >= 0, ">= 0 N s/m"),
    "d": (lambda v: v > 0, "> 0 m/V"),
    "n": (lambda v: v >= 1, ">= 1"),
    "play": (lambda v: v >= 0, ">= 0 V"),
    "delay": (lambda v: v >= 0, ">= 0 s"),
    "fit_percent": (lambda v: v <= 100, "<= 100 % (or null)"),
    "vaf_percent": (lambda v: v <= 100, "<= 100 % (or null)"),
}
_PI_KEYS = ("kind", "thresholds", "weights", "initial", "deadzone_thresholds",
            "deadzone_weights", "u_offset", "y_offset", "vaf_percent", "source")
_BW_KEYS = ("kind", "mass", "stiffness", "damping", "d", "alpha", "beta", "gamma", "n", "offset",
            "vaf_percent", "source")


@frozen
class BoucWenModel:
    """Bouc-Wen structure model, thesis Eq. (3.2)-(3.3).

    ::

        m x'' + b x' + k x = k (d u - h),   y = x + offset
        dh/dt = alpha d du/dt - beta |du/dt| |h|^(n-1) h - gamma du/dt |h|^n

    Attributes
    ----------
    mass : float
        Moving mass m, kg.
    stiffness : float
        Stiffness k, N/m.
    damping : float
        Damping b, N s/m.
    d : float
        Voltage-to-displacement coefficient, m/V.
    alpha : float
        Hysteresis amplitude (A of the generalised form), dimensionless.
    beta, gamma : float
        Shape parameters, 1/V for ``n = 1``.
    n : float
        Smoothness exponent (1 in the thesis).
    offset : float
        Output offset, m.
    rest_state : float
        Bouc-Wen state h at rest at ``rest_voltage`` before a record, m: 0 for a virgin
        actuator; for an exercised one (cycled over its range and back, where the sensor is
        zeroed) see :func:`~piezostage.hysteresis.exercised_state`; fitted with the parameters
        for ``initial_state = "fit"``. Optional in files (default 0).
    initial_state : str
        How ``rest_state`` was obtained: "fit" (estimated with the parameters), "virgin" or
        "exercised". Optional in files (default "exercised", the former behaviour).
    rest_voltage : float or None
        Voltage at which the actuator rests in ``rest_state``, V (the first voltage of the
        identification record); None if unknown (old files): then the first voltage of
        whatever is simulated.
    vaf_percent : float
        VAF of the model on the record it was identified on (Eq. 3.4), percent; NaN if unknown.
    source : str
        Where the model came from (data file, method).
    play : float
        Half-width of a play (backlash) operator ahead of the Bouc-Wen state, V
        (:func:`~piezostage.hysteresis.play`; its output starts at the rest voltage). 0: the
        thesis's plain operator. Optional in files (default 0).
    """

    mass: float
    stiffness: float
    damping: float
    d: float
    alpha: float
    beta: float
    gamma: float
    n: float = 1.0
    offset: float = 0.0
    vaf_percent: float = float("nan")
    source: str = ""
    rest_state: float = 0.0
    initial_state: str = "exercised"
    rest_voltage: float | None = None
    play: float = 0.0

    def __post_init__(self) -> None:
        if self.initial_state not in INITIAL_STATES:
            raise ParameterError("initial_state", self.initial_state, ", ".join(INITIAL_STATES))
        _check_rest_voltage(self.rest_voltage)
        if not (isinstance(self.play, int | float) and math.isfinite(self.play)
                and self.play >= 0):
            raise ParameterError("play", self.play, ">= 0", unit="V")
        if not math.isfinite(self.rest_state):
            raise ParameterError("rest_state", self.rest_state, "a finite real number", unit="m")
        for name, unit in (("mass", "kg"), ("stiffness", "N/m")):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(name, v, "> 0", unit=unit)
        if not (math.isfinite(self.damping) and self.damping >= 0):
            raise ParameterError("damping", self.damping, ">= 0", unit="N s/m")
        if not math.isfinite(self.offset):
            raise ParameterError("offset", self.offset, "a finite real number", unit="m")
        self.hysteresis  # noqa: B018 -- validates d, alpha, beta, gamma, n

    @property
    def hysteresis(self) -> BoucWenParameters:
        """The Bouc-Wen operator's parameters."""
        return BoucWenParameters(d=self.d, alpha=self.alpha, beta=self.beta, gamma=self.gamma,
                                 n=self.n)

    @property
    def linear_model(self) -> ct.TransferFunction:
        """The structure's transfer function from x_h = d u - h to x: k / (m s^2 + b s + k)."""
        return ct.tf([self.stiffness], [self.mass, self.damping, self.stiffness])

    @property
    def natural_frequency(self) -> float:
        """sqrt(k / m), rad/s."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def damping_ratio(self) -> float:
        """Damping ratio b / (2 sqrt(k m)), dimensionless."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass))

    def replace(self, **changes) -> BoucWenModel:
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by name, in SI units.

        Returns
        -------
        BoucWenModel
            The copy.
        """
        return dataclasses.replace(self, **changes)

    def state_at(self, u0: float) -> float:
        """Compute the state after a monotonic move from the rest voltage to ``u0``.

        Parameters
        ----------
        u0 : float
            Voltage reached, V.

        Returns
        -------
        float
            Bouc-Wen state h, m, after the actuator moves monotonically from its rest voltage
            (in ``rest_state``) to ``u0``; ``rest_state`` itself when the rest voltage is
            unknown or equal to ``u0``.
        """
        from ..hysteresis import bouc_wen_response

        if not math.isfinite(u0):
            raise ParameterError("u0", u0, "a finite voltage", unit="V")
        if self.rest_voltage is None or u0 == self.rest_voltage:
            return float(self.rest_state)
        _, h = bouc_wen_response(np.array([float(u0)]), self.hysteresis, h0=self.rest_state,
                                 u0=self.rest_voltage, play=self.play)
        return float(h[-1])

    def to_dict(self) -> dict:
        """Return the model-file dictionary.

        Returns
        -------
        dict
            Field name -> value, SI units, ``kind = "bouc_wen"``.
        """
        return {"kind": "bouc_wen", **{k: getattr(self, k) for k in _BW_KEYS[1:]},
                "rest_state": self.rest_state, "initial_state": self.initial_state,
                "rest_voltage": self.rest_voltage, "play": self.play}


@frozen
class PrandtlIshlinskiiModel:
    """A Prandtl-Ishlinskii hysteresis model u [V] -> y [m] as stored in a model file.

    Attributes
    ----------
    operator : PrandtlIshlinskii
        The operator (its ``initial`` holds the play outputs at rest before the first sample
        of the identification record).
    vaf_percent : float
        VAF on the identification record, percent (NaN if unknown).
    source : str
        Provenance.
    initial_state : str
        How the initial play outputs were obtained: "fit", "virgin" or "exercised".
    rest_voltage : float or None
        Voltage at which the actuator rests in ``operator.initial``, V (the identification
        record's first voltage); None if unknown.
    """

    operator: PrandtlIshlinskii
    vaf_percent: float = float("nan")
    source: str = ""
    initial_state: str = "fit"
    rest_voltage: float | None = None

    def __post_init__(self) -> None:
        _check_rest_voltage(self.rest_voltage)
        if self.initial_state not in INITIAL_STATES:
            raise ParameterError("initial_state", self.initial_state, ", ".join(INITIAL_STATES))
        if not isinstance(self.operator, PrandtlIshlinskii):
            raise ParameterError("operator", type(self.operator).__name__, "a PrandtlIshlinskii")

    @property
    def hysteresis(self) -> PrandtlIshlinskii:
        """The operator (alias, like ``BoucWenModel.hysteresis``)."""
        return self.operator

    @property
    def modified(self) -> bool:
        """True for a modified operator (with a dead-zone operator)."""
        return self.operator.modified

    def simulate(self, u, *, initial: np.ndarray | None = None) -> np.ndarray:
        """Simulate the model from the stored (or the given) play outputs.

        Parameters
        ----------
        u : array_like
            Voltage, V.
        initial : ndarray, optional
            Play outputs before the first sample, V (default: the stored ones).

        Returns
        -------
        ndarray
            Output y, m.
        """
        op = self.operator if initial is None else dataclasses.replace(self.operator,
                                                                       initial=initial)
        return op.response(u)

    def inverse(self, *, margin: float | None = None) -> PrandtlIshlinskiiInverse:
        """Build the exact inverse (position m -> voltage V) from the stored initial state.

        Parameters
        ----------
        margin : float, optional
            As in :meth:`~piezostage.hysteresis.PrandtlIshlinskii.inverse`, m.

        Returns
        -------
        PrandtlIshlinskiiInverse
            Position (m) -> voltage (V).
        """
        return self.operator.inverse(margin=margin)

    def replace(self, **changes) -> PrandtlIshlinskiiModel:
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by name, in SI units.

        Returns
        -------
        PrandtlIshlinskiiModel
            The copy.
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Return the model-file dictionary.

        Returns
        -------
        dict
            Field name -> value, SI units, ``kind = "prandtl_ishlinskii"``.
        """
        return {"kind": "prandtl_ishlinskii", **self.operator.to_dict(),
                "initial_state": self.initial_state, "rest_voltage": self.rest_voltage,
                "vaf_percent": self.vaf_percent, "source": self.source}


def _tf_dict(model: ct.TransferFunction, fit_percent: float, source: str, *,
             delay: float = 0.0, phase_lag: float = 0.0) -> dict:
    delay, lag = float(delay), float(phase_lag)
    if not (math.isfinite(delay) and delay >= 0):
        raise ParameterError("delay", delay, ">= 0", unit="s")
    if not math.isfinite(lag):
        raise ParameterError("phase_lag", lag, "a finite angle", unit="rad")
    if model.ninputs != 1 or model.noutputs != 1:
        raise ParameterError("model", f"{model.noutputs}x{model.ninputs} system", "a SISO model")
    if not model.isctime(strict=True):
        raise ParameterError("model", f"dt = {model.dt}", "a continuous-time model (dt = 0)")
    num = np.atleast_1d(np.squeeze(np.asarray(model.num[0][0], dtype=float)))
    den = np.atleast_1d(np.squeeze(np.asarray(model.den[0][0], dtype=float)))
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    if den.size == 0 or num.size == 0:
        raise ParameterError("model", model, "a non-zero transfer function")
    return {"kind": "transfer_function", "num": num.tolist(), "den": den.tolist(),
            "order": int(den.size - 1), "fit_percent": float(fit_percent), "delay": delay,
            "phase_lag": lag, "source": str(source)}


def save_model(
    path: str | os.PathLike[str],
    model: ct.TransferFunction | BoucWenModel,
    *,
    fit_percent: float | None = None,
    source: str | None = None,
) -> Path:
    """Write a model file atomically; returns its path.

    Parameters
    ----------
    path : path-like
        Target ``.json`` file.
    model : PlantModel, control.TransferFunction, BoucWenModel or PrandtlIshlinskiiModel
        A fitted plant (:class:`~piezostage.identification.PlantModel`: its fit, source,
        delay and phase lag are stored), a bare continuous-time SISO transfer function u [V]
        -> y [m] (no delay), or a hysteresis model.
    fit_percent : float, optional
        Weighted fit of a transfer function, percent (stored as ``fit_percent``). Default: the
        PlantModel's, else NaN.
    source : str, optional
        Provenance text. Default: the model's ``source`` (Bouc-Wen) or ``""``.

    Returns
    -------
    Path
        The path written.
    """
    if isinstance(model, BoucWenModel | PrandtlIshlinskiiModel):
        doc = model.to_dict()
        if source is not None:
            doc["source"] = str(source)
    elif isinstance(model, PlantModel | ct.TransferFunction):
        m = PlantModel.of(model)
        doc = _tf_dict(m.tf, m.fit_percent if fit_percent is None else fit_percent,
                       m.source if source is None else source, delay=m.delay,
                       phase_lag=m.phase_lag)
    else:
        raise ParameterError("model", type(model).__name__,
                             "a control.TransferFunction, a BoucWenModel or a "
                             "PrandtlIshlinskiiModel")
    text = json.dumps(_finite_or_null(doc), indent=2) + "\n"
    p = Path(path)
    atomic_write_text(p, text)
    return p


def _finite_or_null(doc: dict) -> dict:
    # JSON has no NaN: an unknown figure of merit is written as null
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in doc.items()}


def _number(doc: dict, key: str, where: str) -> float:
    v = doc[key]
    if v is None and key in ("fit_percent", "vaf_percent"):
        return math.nan
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DataFileError(f"{where}: field {key!r} = {v!r}; valid range is a finite number")
    return float(v)


def _coefficients(doc: dict, key: str, where: str) -> list[float]:
    v = doc[key]
    if not isinstance(v, list) or not v:
        raise DataFileError(f"{where}: field {key!r} = {v!r}; valid range is a non-empty list of "
                            "numbers (descending powers of s)")
    return [_number({key: c}, key, where) for c in v]


def load_model(path: str | os.PathLike[str], *, invertible: bool = False
               ) -> PlantModel | BoucWenModel | PrandtlIshlinskiiModel:
    """Read a model file written by :func:`save_model` (or by hand, in the same format).

    The file is checked against the format above: every required field present, no unknown
    field (the error names the closest valid one), numbers finite and in their physical range
    (mass, stiffness > 0, damping >= 0, d > 0 m/V, n >= 1, delay >= 0, fit/VAF <= 100 %), the
    order equal to ``len(den) - 1``. Each error names the file and the field.

    Parameters
    ----------
    path : str or path-like
        The ``.json`` model file.
    invertible : bool, optional
        Also require a Bouc-Wen loop that a feedforward can invert (alpha > 0,
        beta + gamma > 0, output rising with the voltage; see
        :meth:`~piezostage.hysteresis.BoucWenParameters.physical_problems`); an identified
        model may fail this and still be simulated and validated.

    Returns
    -------
    PlantModel, BoucWenModel or PrandtlIshlinskiiModel
        A file of kind ``transfer_function`` gives a
        :class:`~piezostage.identification.PlantModel`: the transfer function with its
        ``fit_percent``, ``source``, ``delay`` (s) and ``phase_lag`` (rad).

    Raises
    ------
    DataFileError
        Missing file, invalid JSON, unknown kind, missing, unknown, wrong-typed or
        out-of-range field.
    """
    p = Path(path)
    where = f"model file {str(p)!r}"
    if not p.is_file():
        raise DataFileError(f"{where} is a folder; valid range is a .json file" if p.is_dir()
                            else f"{where} does not exist")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{where}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise DataFileError(f"{where}: expected a JSON object")
    kind = doc.get("kind")
    keys = {"transfer_function": _TF_KEYS, "bouc_wen": _BW_KEYS,
            "prandtl_ishlinskii": _PI_KEYS}.get(kind)
    if keys is None:
        raise DataFileError(f"{where}: kind = {kind!r}; valid range is 'transfer_function', "
                            "'bouc_wen' or 'prandtl_ishlinskii'")
    missing = [k for k in keys if k not in doc and k != "source"]
    if missing:
        raise DataFileError(f"{where}: missing field(s) {', '.join(missing)} for kind {kind!r}")
    _check_schema(doc, kind, (*keys, *_OPTIONAL_KEYS[kind]), where)
    source = str(doc.get("source", ""))
    if kind == "transfer_function":
        num = _coefficients(doc, "num", where)
        den = _coefficients(doc, "den", where)
        if den[0] == 0.0:
            raise DataFileError(f"{where}: den[0] = 0; valid range is a non-zero leading "
                                "coefficient")
        if len(num) > len(den):
            raise DataFileError(f"{where}: {len(num)} numerator and {len(den)} denominator "
                                "coefficients; valid range is a proper model (len(num) <= len(den))")
        if doc["order"] != len(den) - 1:
            raise DataFileError(f"{where}: field 'order' = {doc['order']!r}; valid range is "
                                f"{len(den) - 1} (len(den) - 1)")
        delay = _number(doc, "delay", where) if "delay" in doc else 0.0
        if delay < 0:
            raise DataFileError(f"{where}: field 'delay' = {delay!r}; valid range is >= 0 s")
        return PlantModel(tf=ct.tf(num, den), fit_percent=_number(doc, "fit_percent", where),
                          source=source, delay=delay,
                          phase_lag=_number(doc, "phase_lag", where) if "phase_lag" in doc
                          else 0.0)
    state = doc.get("initial_state", "exercised" if kind == "bouc_wen" else "fit")
    if state not in INITIAL_STATES:
        raise DataFileError(f"{where}: field 'initial_state' = {state!r}; valid range is "
                            + ", ".join(INITIAL_STATES))
    rest_voltage = _number(doc, "rest_voltage", where) \
        if doc.get("rest_voltage") is not None else None
    if kind == "prandtl_ishlinskii":
        arrays = {}
        for k in ("thresholds", "weights", "initial", "deadzone_thresholds", "deadzone_weights"):
            v = doc[k]
            if not isinstance(v, list):
                raise DataFileError(f"{where}: field {k!r} = {v!r}; valid range is a list of "
                                    "numbers")
            arrays[k] = np.array([_number({k: c}, k, where) for c in v], dtype=float)
        try:
            op = PrandtlIshlinskii(**arrays, u_offset=_number(doc, "u_offset", where),
                                   y_offset=_number(doc, "y_offset", where))
            return PrandtlIshlinskiiModel(operator=op, vaf_percent=_number(doc, "vaf_percent",
                                                                           where),
                                          source=source, initial_state=state,
                                          rest_voltage=rest_voltage)
        except ParameterError as exc:
            raise DataFileError(f"{where}: {exc}") from None
    values = {k: _number(doc, k, where) for k in _BW_KEYS[1:-1]}
    if "rest_state" in doc:
        values["rest_state"] = _number(doc, "rest_state", where)
    if "play" in doc:
        values["play"] = _number(doc, "play", where)
    try:
        model = BoucWenModel(**values, source=source, initial_state=state,
                             rest_voltage=rest_voltage)
    except ParameterError as exc:
        raise DataFileError(f"{where}: field {exc.name!r} = {exc.value!r}; valid range is "
                            f"{exc.valid}") from None
    if invertible:
        problem = model.hysteresis.physical_problem()
        if problem is not None:
            field, value, valid = problem
            raise DataFileError(f"{where}: field {field!r} = {value:.6g}; valid range is {valid} "
                                "(the feedforward inverts this loop)")
    return model


def _check_schema(doc: dict, kind: str, allowed: tuple[str, ...], where: str) -> None:
    """Unknown fields (with the closest valid name), wrong types and unphysical scalars."""
    import difflib

    for key in doc:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise DataFileError(f"{where}: unknown field {key!r} for kind {kind!r}{hint}; valid "
                                f"fields are {', '.join(allowed)}")
    for key in ("source", "initial_state"):
        if key in doc and not isinstance(doc[key], str):
            raise DataFileError(f"{where}: field {key!r} = {doc[key]!r}; valid range is a text")
    if "order" in doc and (isinstance(doc["order"], bool) or not isinstance(doc["order"], int)):
        raise DataFileError(f"{where}: field 'order' = {doc['order']!r}; valid range is an "
                            "integer")
    for key, (ok, valid) in _RANGES.items():
        if key not in doc or key == "order" or (doc[key] is None and key.endswith("_percent")):
            continue
        v = _number(doc, key, where)
        if not ok(v):
            raise DataFileError(f"{where}: field {key!r} = {v:.6g}; valid range is {valid}")

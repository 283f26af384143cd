"""The hysteresis state at the first sample of a record, for an identified model.

A hysteresis model's output depends on the actuator's history before the record. Three
choices, the same for both model kinds:

- ``"virgin"``: relaxed at the first voltage (Bouc-Wen h = 0; every play at the input);
- ``"exercised"``: cycled over the record's voltage range, back to its lowest voltage (where a
  user zeroes the sensor), then brought to the first voltage;
- ``"fit"``: estimated from the record with the model's parameters fixed: Bouc-Wen
  ``h0 = c h_sat``, c in [-1, 1]; Prandtl-Ishlinskii: the actuator came to the first voltage
  from a turning point ``u_t`` (or one of the two exercised states), whichever gives the best
  VAF. A scan, then a bounded scalar search.

``"stored"`` keeps the state in the model (the identification record's own start).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from .._errors import ParameterError
from ..hysteresis import bouc_wen_response, exercised_state, play_operators
from ..metrics import vaf
from ._bouc_wen_id import simulate_bouc_wen_model
from ._model_file import BoucWenModel, PrandtlIshlinskiiModel

__all__ = ["VALIDATION_STATES", "record_initial_state"]

VALIDATION_STATES = ("fit", "virgin", "exercised", "stored")


def _pi_candidates(model: PrandtlIshlinskiiModel, u: np.ndarray) -> dict:
    op = model.operator
    r = op.thresholds
    v = u - op.u_offset
    v0, lo, hi = float(v[0]), float(v.min()), float(v.max())
    out = {}
    for name, path in (("exercised", [lo, hi, lo, v0]), ("exercised from above",
                                                          [hi, lo, hi, v0])):
        out[name] = play_operators(np.array(path), r, np.full(r.size, path[0]))[-1]
    return out


def record_initial_state(model, u: np.ndarray, y: np.ndarray | None = None, *,
                         sample_time: float, mode: str | None = None):
    """Estimate the hysteresis state at the first sample of ``u`` (V) for ``model``.

    Parameters
    ----------
    model : BoucWenModel or PrandtlIshlinskiiModel
        The identified model.
    u, y : ndarray
        The record's voltage (V) and, for ``mode="fit"``, its output (m).
    sample_time : float
        Of the record, s.

    mode : {"fit", "virgin", "exercised", "stored"}, optional
        Default: the model's ``initial_state``.

    Returns
    -------
    (state, info) : (float or ndarray, dict)
        Bouc-Wen: h0 (m); Prandtl-Ishlinskii: the play outputs (V). ``info`` says how.
    """
    mode = model.initial_state if mode is None else mode
    if mode not in VALIDATION_STATES:
        raise ParameterError("initial_state", mode, ", ".join(VALIDATION_STATES))
    u = np.asarray(u, dtype=float)
    if mode == "fit" and y is None:
        raise ParameterError("y", None, "the record's output to fit the initial state")
    if isinstance(model, BoucWenModel):
        bw = model.hysteresis
        if mode == "stored":
            return model.state_at(float(u[0])), {"initial_state": "stored"}
        if mode == "virgin":
            return 0.0, {"initial_state": "virgin"}
        if mode == "exercised":
            h_lo = exercised_state(bw, u_min=float(u.min()), u_max=float(u.max()),
                                   play=model.play)
            h0 = float(bouc_wen_response(np.array([u[0]]), bw, h0=h_lo, u0=float(u.min()),
                                         play=model.play)[1][0])
            return h0, {"initial_state": "exercised"}
        hs = bw.saturation if bw.beta + bw.gamma > 0 and bw.alpha > 0 else 0.0

        def score(c):
            return vaf(y, simulate_bouc_wen_model(model, u, sample_time=sample_time, h0=c * hs))

        grid = np.linspace(-1.0, 1.0, 21)
        vals = [score(c) for c in grid]
        c0 = float(grid[int(np.argmax(vals))])
        sol = scipy.optimize.minimize_scalar(lambda c: -score(c), bounds=(max(-1.0, c0 - 0.1),
                                                                         min(1.0, c0 + 0.1)),
                                             method="bounded", options={"xatol": 1e-4})
        c = float(sol.x) if -sol.fun >= max(vals) else c0
        return c * hs, {"initial_state": "fit", "saturation_fraction": c}
    if not isinstance(model, PrandtlIshlinskiiModel):
        raise ParameterError("model", type(model).__name__,
                             "a BoucWenModel or a PrandtlIshlinskiiModel")
    op = model.operator
    r = op.thresholds
    v0 = float(u[0] - op.u_offset)
    if mode == "stored":
        from ._prandtl_ishlinskii_id import pi_state_at

        return pi_state_at(model, float(u[0])), {"initial_state": "stored"}
    if mode == "virgin":
        return np.full(r.size, v0), {"initial_state": "virgin"}
    cands = _pi_candidates(model, u)
    if mode == "exercised":
        return cands["exercised"], {"initial_state": "exercised"}
    span = float(np.ptp(u))

    def family(ut):
        return np.clip(ut - op.u_offset, v0 - r, v0 + r)

    def score(p0):
        return vaf(y, model.simulate(u, initial=p0))

    grid = np.linspace(float(u.min()) - span, float(u.max()) + span, 13)
    vals = [score(family(ut)) for ut in grid]
    k = int(np.argmax(vals))
    step = grid[1] - grid[0]
    sol = scipy.optimize.minimize_scalar(lambda ut: -score(family(ut)),
                                         bounds=(grid[k] - step, grid[k] + step),
                                         method="bounded", options={"xatol": 1e-3 * span})
    best = (float(-sol.fun), family(float(sol.x)), {"initial_state": "fit",
                                                    "turning_voltage": float(sol.x)})
    if vals[k] > best[0]:
        best = (vals[k], family(grid[k]), {"initial_state": "fit",
                                          "turning_voltage": float(grid[k])})
    for name, p0 in cands.items():
        s = score(p0)
        if s > best[0]:
            best = (s, p0, {"initial_state": "fit", "turning_voltage": None, "history": name})
    return best[1], best[2]

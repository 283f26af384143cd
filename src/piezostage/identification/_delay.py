"""The discrete plant of an identified model with its pure delay (ZOH, modified z-transform).

A plant ``G(s) exp(-s tau)`` driven through a zero-order hold of period ``Ts``, with ``tau =
d Ts + eps`` (``d`` whole samples, ``0 <= eps < Ts``), is exactly (Astrom and Wittenmark,
*Computer-Controlled Systems*, 3rd ed., Sec. 2.3, "systems with time delay")::

    x[k+1] = Phi x[k] + Gamma_0 u[k-d] + Gamma_1 u[k-d-1]
    Phi = exp(A Ts),  Gamma_0 = int_0^(Ts-eps) exp(A s) ds B,
    Gamma_1 = exp(A (Ts-eps)) int_0^eps exp(A s) ds B

i.e. a discrete transfer function ``z^-d (C (zI - Phi)^-1 (Gamma_0 + Gamma_1 z^-1) + D')``; the
whole samples are the factor ``z^-d``. With ``tau = 0`` it equals ``control.c2d(G, Ts, "zoh")``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import scipy.linalg

from .._errors import ParameterError
from .._validate import check_positive
from ._plant_model import PlantModel

__all__ = ["discrete_plant_delayed"]


def _integrals(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """exp(A t) and int_0^t exp(A s) ds B (one matrix exponential of the block matrix)."""
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * t
    M[:n, n:] = B * t
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


def discrete_plant_delayed(model: ct.TransferFunction | PlantModel, sample_time: float, *,
                           delay: float | None = None) -> ct.TransferFunction:
    """ZOH-discretised ``model`` with its pure delay, as a discrete transfer function.

    Parameters
    ----------
    model : control.TransferFunction or PlantModel
        Continuous-time SISO plant u [V] -> y [m] (proper).
    sample_time : float
        s.
    delay : float, optional
        s, >= 0; default the PlantModel's ``delay`` (0 for a bare transfer function).

    Returns
    -------
    control.TransferFunction
        dt = ``sample_time``; the whole samples of the delay are the factor ``z^-d``.
    """
    ts = check_positive("sample_time", sample_time, unit="s")
    if isinstance(model, PlantModel):
        model, delay = model.tf, (model.delay if delay is None else delay)
    if not isinstance(model, ct.TransferFunction) or not model.isctime(strict=True):
        raise ParameterError("model", type(model).__name__,
                             "a continuous-time control.TransferFunction")
    tau = 0.0 if delay is None else float(delay)
    if not (math.isfinite(tau) and tau >= 0):
        raise ParameterError("delay", tau, ">= 0", unit="s")
    # work on a unit-DC-gain copy: the state-space -> transfer-function conversion of the
    # discrete model loses digits otherwise (a plant in m/V: 1e-4 relative error in its step
    # response, against 1e-12 with unit gain)
    num0 = np.asarray(model.num[0][0], dtype=float).ravel()
    den0 = np.asarray(model.den[0][0], dtype=float).ravel()
    k = float(num0[-1] / den0[-1]) if den0[-1] != 0 and num0[-1] != 0 else \
        (float(np.max(np.abs(num0))) if np.any(num0) else 1.0)
    model = ct.tf(num0 / k, den0)
    d = int(math.floor(tau / ts + 1e-9))
    eps = max(tau - d * ts, 0.0)
    if eps < 1e-9 * ts:
        eps = 0.0
    if eps == 0.0:
        sysd = ct.c2d(ct.ss(model), ts, method="zoh")
    else:
        sys = ct.ss(model)
        A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (sys.A, sys.B, sys.C,
                                                                          sys.D))
        n = A.shape[0]
        phi, _ = _integrals(A, B, ts)
        e1, g0 = _integrals(A, B, ts - eps)
        _, ge = _integrals(A, B, eps)
        g1 = e1 @ ge
        # augmented state [x; u[k-1]]: x+ = Phi x + Gamma_1 u[k-1] + Gamma_0 u[k]
        Ad = np.block([[phi, g1], [np.zeros((1, n)), np.zeros((1, 1))]])
        Bd = np.vstack([g0, np.ones((1, 1))])
        # the output y(k Ts) = C x(k Ts) + D u(k Ts - eps) = ... + D u[k-1]
        Cd = np.hstack([C, D])
        sysd = ct.ss(Ad, Bd, Cd, np.zeros((1, 1)), ts)
    tf = ct.tf(ct.minreal(ct.ss2tf(sysd), verbose=False)) if eps else ct.ss2tf(sysd)
    if d:
        tf = tf * ct.tf([1.0], [1.0] + [0.0] * d, ts)
    return tf * k

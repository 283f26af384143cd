"""The full Bouc-Wen structure model of thesis Eq. (3.2)-(3.3), compiled and vectorised.

::

    m x'' + b x' + k x = k (d u - h)                                             (3.2)
    dh/dt = alpha d du/dt - beta |du/dt| |h|^(n-1) h - gamma du/dt |h|^n         (3.3)

in piezostage's sign convention (:mod:`piezostage.hysteresis._bouc_wen`). The generalised form
``dz/dt = A du/dt - beta |du/dt| |z|^(n-1) z - gamma du/dt |z|^n`` is the same with ``z = h``
and ``A = alpha d`` (:func:`bouc_wen_from_generalised`).

The operator is integrated in the input (rate independent, :func:`bw_increment`) and the
structure with the exact zero-order-hold discretisation at the record's sample time, in the
virtual stage's sample order: sample k reads ``x_k`` before voltage ``u_k`` is applied.
:func:`bouc_wen_structure_batch` runs many parameter sets at once (``numba.prange`` over the
sets), which is what identification needs.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.linalg

from .._errors import ParameterError
from .._validate import check_positive
from ._bouc_wen import (
    _DU_MAX,
    BoucWenParameters,
    _as_param_rows,
    _as_signal,
    _play_args,
    bw_increment,
    play,
)

__all__ = [
    "bouc_wen_from_generalised",
    "bouc_wen_structure_batch",
    "bouc_wen_structure_response",
    "structure_matrices",
]


def bouc_wen_from_generalised(A: float, beta: float, gamma: float, n: float, *,
                              d: float) -> BoucWenParameters:
    """Convert parameters of the generalised form (amplitude ``A``) to the thesis's form.

    Parameters
    ----------
    A : float
        Hysteresis amplitude of the generalised form, m/V (``A = alpha d``).
    beta, gamma : float
        Shape parameters, 1/V for ``n = 1``.
    n : float
        Smoothness exponent, >= 1.
    d : float
        Voltage-to-displacement coefficient, m/V.

    Returns
    -------
    BoucWenParameters
        With ``alpha = A / d``.
    """
    check_positive("d", d, unit="m/V")
    return BoucWenParameters(d=d, alpha=A / d, beta=beta, gamma=gamma, n=n)


def structure_matrices(mass: float, stiffness: float, damping: float,
                       sample_time: float) -> np.ndarray:
    """ZOH discretisation of ``k / (m s^2 + b s + k)`` with state (x, dx/dt).

    Parameters
    ----------
    mass : float
        Moving mass, kg.
    stiffness : float
        Stiffness, N/m.
    damping : float
        Viscous damping, N s/m (>= 0).
    sample_time : float
        Sample time, s.

    Returns
    -------
    ndarray, shape (6,)
        ``(a00, a01, a10, a11, b0, b1)`` of ``x_{k+1} = A x_k + B v_k``, ``v = d u - h``.
    """
    m = check_positive("mass", mass, unit="kg")
    k = check_positive("stiffness", stiffness, unit="N/m")
    b = check_positive("damping", damping, unit="N s/m", allow_zero=True)
    ts = check_positive("sample_time", sample_time, unit="s")
    M = np.zeros((3, 3))
    M[0, 1] = 1.0
    M[1, 0], M[1, 1], M[1, 2] = -k / m, -b / m, k / m
    E = scipy.linalg.expm(M * ts)
    return np.array([E[0, 0], E[0, 1], E[1, 0], E[1, 1], E[0, 2], E[1, 2]])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _advance(x0, x1, v, ab):
    return (ab[0] * x0 + ab[1] * x1 + ab[4] * v, ab[2] * x0 + ab[3] * x1 + ab[5] * v)


@numba.njit(cache=True, error_model="numpy")
def _run(u, p, ab, u0, h0, du_max, r, q0, x_out, h_out):
    d, alpha, beta, gamma, n = p[0], p[1], p[2], p[3], p[4]
    h = h0
    prev = q0  # the play's output (u itself without a play)
    x0, x1 = d * u0 - h0, 0.0  # at rest at u0 with state h0
    for k in range(u.shape[0]):
        x_out[k] = x0
        q = play(prev, u[k], r)
        h = bw_increment(h, q - prev, d, alpha, beta, gamma, n, du_max)
        prev = q
        h_out[k] = h
        x0, x1 = _advance(x0, x1, d * u[k] - h, ab)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _run_batch(u, P, AB, u0, du_max, out):
    for j in numba.prange(P.shape[0]):
        d, alpha, beta, gamma, n = P[j, 0], P[j, 1], P[j, 2], P[j, 3], P[j, 4]
        ab = AB[j]
        h = 0.0
        prev = u0
        x0, x1 = d * u0, 0.0
        for k in range(u.shape[0]):
            out[j, k] = x0
            h = bw_increment(h, u[k] - prev, d, alpha, beta, gamma, n, du_max)
            prev = u[k]
            x0, x1 = _advance(x0, x1, d * u[k] - h, ab)


def bouc_wen_structure_response(
    u: np.ndarray,
    params: BoucWenParameters,
    *,
    mass: float,
    stiffness: float,
    damping: float,
    sample_time: float,
    u0: float | None = None,
    h0: float = 0.0,
    du_max: float = _DU_MAX,
    play: float = 0.0,
    play_state: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement ``x`` (m) and Bouc-Wen state ``h`` (m) of Eq. (3.2)-(3.3) for voltage ``u``.

    Parameters
    ----------
    u : array_like
        Voltage samples, V, held over each sample (ZOH).
    params : BoucWenParameters
    mass, stiffness, damping : float
        kg, N/m, N s/m.
    sample_time : float
        s.
    u0 : float, optional
        Voltage at which the structure rests before the record (default ``u[0]``).
    h0 : float, optional
        Bouc-Wen state at rest, m (0: virgin; see :func:`exercised_state`).
    du_max : float, optional
        Largest integration sub-step in voltage, V.
    play : float, optional
        Half-width of a play operator ahead of the state, V (0: the plain operator of
        Eq. 3.3; :func:`~piezostage.hysteresis.bouc_wen_response`).
    play_state : float, optional
        The play's output before the first sample, V (default ``u0``).

    Returns
    -------
    x, h : ndarray
        ``x[k]`` is the displacement at ``t_k``, before ``u[k]`` acts.
    """
    a = _as_signal("u", u)
    ab = structure_matrices(mass, stiffness, damping, sample_time)
    x = np.empty(a.size)
    h = np.empty(a.size)
    start = float(a[0] if u0 is None else u0)
    r, q0 = _play_args(play, play_state, start)
    _run(a, params.as_array(), ab, start, float(h0), float(du_max), r, q0, x, h)
    return x, h


def bouc_wen_structure_batch(
    u: np.ndarray,
    params: np.ndarray,
    structure: np.ndarray,
    *,
    sample_time: float,
    u0: float | None = None,
    du_max: float = _DU_MAX,
) -> np.ndarray:
    """Eq. (3.2)-(3.3) for many parameter sets at once (compiled, parallel over the sets).

    Parameters
    ----------
    u : array_like, shape (N,)
        Voltage, V.
    params : array_like, shape (M, 5)
        Rows of (d, alpha, beta, gamma, n).
    structure : array_like, shape (3,) or (M, 3)
        (mass kg, stiffness N/m, damping N s/m), shared or one row per set.
    sample_time : float
        s.
    u0 : float, optional
        Voltage at which the structures rest before the record, V (default ``u[0]``).
    du_max : float, optional
        Largest integration sub-step in voltage, V.

    Returns
    -------
    ndarray, shape (M, N)

        Displacement in m.
    """
    a = _as_signal("u", u)
    P = _as_param_rows(params)
    S = np.asarray(structure, dtype=float)
    if S.shape == (3,):
        AB = np.tile(structure_matrices(*S, sample_time), (P.shape[0], 1))
    elif S.shape == (P.shape[0], 3):
        rows = {}
        AB = np.empty((P.shape[0], 6))
        for i, row in enumerate(map(tuple, S)):
            if row not in rows:
                rows[row] = structure_matrices(*row, sample_time)
            AB[i] = rows[row]
    else:
        raise ParameterError("structure", f"array of shape {S.shape}",
                             f"shape (3,) or ({P.shape[0]}, 3)")
    out = np.empty((P.shape[0], a.size))
    _run_batch(a, P, AB, float(a[0] if u0 is None else u0), float(du_max), out)
    return out

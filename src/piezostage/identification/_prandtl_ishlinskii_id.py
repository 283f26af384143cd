"""Prandtl-Ishlinskii identification by constrained linear least squares (no GA).

Classical operator (:class:`~piezostage.hysteresis.PrandtlIshlinskii` without ``S``): with
the play thresholds fixed on a uniform grid ``r_i = i / n * (u_max - u_min)``, the output
``y = c + sum_i w_i F_{r_i}[u - u_min]`` is linear in the weights and the offset, so the
weights come from one non-negative least-squares problem (``scipy.optimize.nnls``, ``w_i >=
0``: the loop is then invertible, Kuhnen 2003). Convex: one global optimum, no seed.

Modified operator (Kuhnen 2003, Sec. 4): ``y = S[H[u]]`` with a dead-zone superposition ``S``.
Kuhnen identifies it from the *equation error* ``H[u] - S^-1[y]``, which is linear in the
play weights and in the weights of ``S^-1`` (dead zones on the measured ``y``); here ``S^-1``
is written by the slopes of its segments on a uniform grid of ``y``, the first fixed to 1 (the
scale), the others bounded below by ``slope_min`` (so ``S^-1`` is strictly increasing and ``S``
exists), and the play weights are non-negative: again one NNLS problem. ``S`` follows
from ``S^-1`` exactly (:func:`~piezostage.hysteresis.PrandtlIshlinskii.inverse` inverts it back).

Initial state (the play outputs at the first sample): ``"virgin"`` (every play relaxed at the
first voltage), ``"exercised"`` (cycled over the record's range and back to its lowest voltage,
then to the first one), or ``"fit"``: the actuator came to the first voltage from a turning
point ``u_t`` (a 1-D family that holds the virgin state, ``u_t = u[0]``, and a rest at any
other voltage); ``u_t`` is chosen by a scan and a bounded scalar search on the output error,
each step solving the convex weight problem, and the exercised states are tried too.
"""

from __future__ import annotations

import time
from dataclasses import field

import numba
import numpy as np
import scipy.linalg
import scipy.optimize

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_integer, check_positive
from ..data import Record
from ..hysteresis import PrandtlIshlinskii, inverse_dead_zone, play_operators
from ..metrics import vaf
from ._data import record_arrays
from ._model_file import INITIAL_STATES, PrandtlIshlinskiiModel

__all__ = ["PrandtlIshlinskiiIdentification", "identify_prandtl_ishlinskii"]

MIN_SAMPLES = 20


@frozen
class PrandtlIshlinskiiIdentification:
    """Result of :func:`identify_prandtl_ishlinskii`.

    Attributes
    ----------
    model : PrandtlIshlinskiiModel
    vaf_percent : float
        Output-error VAF on the record, Eq. (3.4), percent.
    y_model : ndarray
        m.
    turning_voltage : float or None
        With ``initial_state="fit"``: the fitted turning point u_t the actuator came from, V
        (None when an exercised state fitted better, or for the other options).
    wall_time : float
        s (informative).
    settings : dict
    """

    model: PrandtlIshlinskiiModel
    vaf_percent: float
    y_model: np.ndarray
    turning_voltage: float | None
    wall_time: float
    settings: dict = field(default_factory=dict)


def _segments(y: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Length of each segment [d_j, d_j+1) of the grid covered below y, shape (N, m)."""
    upper = np.concatenate([d[1:], [np.inf]])
    return np.clip(y[:, None] - d[None, :], 0.0, upper - d)


@numba.njit(cache=True, error_model="numpy")
def _normal_equations(A, b, cols):
    """Compute A[:, cols]^T A[:, cols] and A[:, cols]^T b in one pass over the rows.

    A threaded BLAS gains nothing on these thin matrices and loses much on a loaded machine.
    """
    n = cols.shape[0]
    G = np.zeros((n, n))
    g = np.zeros(n)
    row = np.empty(n)
    for k in range(A.shape[0]):
        for i in range(n):
            row[i] = A[k, cols[i]]
        bk = b[k]
        for i in range(n):
            ri = row[i]
            g[i] += ri * bk
            for j in range(i, n):
                G[i, j] += ri * row[j]
    for i in range(n):
        for j in range(i):
            G[i, j] = G[j, i]
    return G, g


def _nnls_centered(A, b, lower):
    """Solve min ||A x + c - b|| over x >= lower and a free offset c.

    The offset is projected out by centring, the rest is an NNLS on the (small) triangular
    factor of the centred A.
    """
    am, bm = A.mean(axis=0), float(b.mean())
    Ac, bc = A - am, b - bm - (A - am) @ lower
    scale = np.linalg.norm(Ac, axis=0)
    # a column that never moves (a play wider than the record's swing, after its first
    # transient) is a constant: the offset holds it, its weight stays at its lower bound
    live = scale > 1e-12 * max(float(scale.max()), 1e-300)
    sl = scale[live]
    gram, atb = _normal_equations(np.ascontiguousarray(Ac), bc, np.flatnonzero(live))
    gram = gram / np.outer(sl, sl)
    atb = atb / sl
    # ||A x - b||^2 = ||R x - R^-T A^T b||^2 + const with R^T R = A^T A (Cholesky of the
    # small Gram matrix: a few ms against tens for a QR of the tall matrix)
    try:
        rr = scipy.linalg.cholesky(gram, lower=False)
    except np.linalg.LinAlgError:
        rr = scipy.linalg.cholesky(gram + 1e-12 * np.trace(gram) * np.eye(gram.shape[0]),
                                   lower=False)
    rhs = scipy.linalg.solve_triangular(rr, atb, trans="T")
    xs, _ = scipy.optimize.nnls(rr, rhs, maxiter=50 * rr.shape[0])
    x = lower.copy()
    x[live] += xs / sl
    return x, bm - float(am @ x)


def _solve_classical(P, y, w0_min):
    lower = np.zeros(P.shape[1])
    lower[0] = w0_min
    return _nnls_centered(P, y, lower)


def _solve_modified(P, yp, d, slope_min, w0_min):
    # P w + c - sum_{j>=1} sig_j seg_j(y') = seg_0(y'), w >= 0, sig_j >= slope_min
    n, m = P.shape[1], d.size
    seg = _segments(yp, d)
    A = np.hstack([P, -seg[:, 1:]])
    lower = np.concatenate([np.zeros(n), np.full(m - 1, slope_min)])
    lower[0] = w0_min
    x, c = _nnls_centered(A, seg[:, 0], lower)
    return x[:n], c, np.concatenate([[1.0], x[n:]])


def identify_prandtl_ishlinskii(
    record: Record | None = None,
    *,
    u: np.ndarray | None = None,
    y: np.ndarray | None = None,
    sample_time: float | None = None,
    n_play: int = 16,
    n_deadzone: int = 0,
    initial_state: str = "fit",
    slope_min: float = 0.05,
    source: str = "",
) -> PrandtlIshlinskiiIdentification:
    """Identify a classical (``n_deadzone = 0``) or modified Prandtl-Ishlinskii model.

    Parameters
    ----------
    record : Record, optional
        ``u`` (V), ``y`` (m); or give ``u``, ``y`` and ``sample_time`` (s).
    u, y : array_like, optional
        Voltage (V) and displacement (m) samples, without ``record``.
    sample_time : float, optional
        s, without ``record``.
    n_play : int
        Play operators, 2 to 32 (thresholds ``i / n_play`` of the voltage span).
    n_deadzone : int
        Dead-zone operators of the saturation ``S``, 0 (classical) or 2 to 32 (modified,
        Kuhnen 2003; thresholds on a uniform grid of the output span).
    initial_state : {"fit", "virgin", "exercised"}
        See the module docstring.
    slope_min : float
        Smallest slope of each segment of ``S^-1`` relative to its first segment (modified
        only): bounds how sharply ``S`` may saturate.
    source : str
        Provenance stored on the model.

    Returns
    -------
    PrandtlIshlinskiiIdentification
        The model and its VAF on the record.

    Examples
    --------
    Data from a known classical operator whose thresholds lie on the identification's grid
    (``i / n_play`` of the 100 V span) give its weights back:

    >>> import numpy as np
    >>> from piezostage import signals
    >>> from piezostage.hysteresis import PrandtlIshlinskii
    >>> from piezostage.identification import identify_prandtl_ishlinskii
    >>> u = signals.triangle(amplitude=50.0, offset=50.0, duration=2.0, cycles=2,
    ...                      sample_time=1e-3).values
    >>> true = PrandtlIshlinskii(thresholds=[0.0, 25.0, 50.0, 75.0],
    ...                          weights=[1e-6, 3e-7, 2e-7, 1e-7], initial=np.zeros(4))
    >>> res = identify_prandtl_ishlinskii(u=u, y=true.response(u), sample_time=1e-3, n_play=4,
    ...                                   initial_state="virgin")
    >>> np.round(res.model.operator.weights * 1e6, 6).tolist()
    [1.0, 0.3, 0.2, 0.1]
    """
    u, y, sample_time = record_arrays(record, u, y, sample_time, min_samples=MIN_SAMPLES)
    n_play = check_integer("n_play", n_play, low=2, high=32)
    n_deadzone = check_integer("n_deadzone", n_deadzone, low=0, high=32)
    if n_deadzone == 1:
        raise ParameterError("n_deadzone", 1, "0 (classical) or 2 to 32 (modified)")
    initial_state = check_choice("initial_state", initial_state, INITIAL_STATES)
    check_positive("slope_min", slope_min)
    if np.ptp(u) == 0 or not (np.any(np.diff(u) > 0) and np.any(np.diff(u) < 0)):
        raise ParameterError("data", "an input that never rises and falls",
                             "a record whose voltage rises and falls")
    if np.ptp(y) == 0:
        raise ParameterError("data", "a constant output y", "a measured response")
    t0 = time.perf_counter()
    u_off = float(u.min())
    v = u - u_off
    span = float(v.max())
    r = np.arange(n_play) * span / n_play
    v0 = float(v[0])
    y_min = float(y.min())
    d = np.arange(n_deadzone) * float(np.ptp(y)) / max(n_deadzone, 1)

    def exercised(low_first: bool) -> np.ndarray:
        path = [0.0, span, 0.0, v0] if low_first else [span, 0.0, span, v0]
        return play_operators(np.array(path), r, np.full(n_play, path[0]))[-1]

    # the linear play's weight w_0 > 0 keeps the operator invertible: at least 1e-4 of the
    # record's mean slope (the inverse's initial slope is then at most 1e4 times the mean)
    w0_min = 1e-4 * float(np.ptp(y)) / span

    def build(p0):
        P = play_operators(v, r, p0)
        if n_deadzone == 0:
            w, c = _solve_classical(P, y, w0_min)
            op = PrandtlIshlinskii(thresholds=r, weights=w, initial=p0, u_offset=u_off,
                                   y_offset=c)
        else:
            w, c, sig = _solve_modified(P, y - y_min, d, slope_min, w0_min)
            # H[v] + c = H[v + a] with the plays' state shifted by a = c / sum(w)
            a = c / float(np.sum(w))
            s_inv = np.concatenate([[sig[0]], np.diff(sig)])  # dead-zone weights of S^-1
            ds, ss = inverse_dead_zone(d, s_inv)
            op = PrandtlIshlinskii(thresholds=r, weights=w, initial=p0 + a, u_offset=u_off - a,
                                   y_offset=y_min, deadzone_thresholds=ds, deadzone_weights=ss)
        ym = op.response(u)
        return op, ym, vaf(y, ym)

    turning = None
    if initial_state == "virgin":
        op, ym, v_best = build(np.full(n_play, v0))
    elif initial_state == "exercised":
        op, ym, v_best = build(exercised(True))
    else:
        def family(ut):
            return np.clip(ut, v0 - r, v0 + r)

        cands = {}
        grid = np.linspace(-span, 2.0 * span, 13)
        for ut in grid:
            cands[float(ut)] = build(family(ut))
        best_ut = max(cands, key=lambda k: cands[k][2])
        step = grid[1] - grid[0]
        sol = scipy.optimize.minimize_scalar(lambda ut: -build(family(ut))[2],
                                             bounds=(best_ut - step, best_ut + step),
                                             method="bounded", options={"xatol": 1e-2 * span})
        ut = float(sol.x)
        op, ym, v_best = build(family(ut))
        turning = ut + u_off
        if cands[best_ut][2] > v_best:
            op, ym, v_best = cands[best_ut]
            turning = best_ut + u_off
        for low_first in (True, False):
            cand = build(exercised(low_first))
            if cand[2] > v_best:
                (op, ym, v_best), turning = cand, None
    wall = time.perf_counter() - t0
    model = PrandtlIshlinskiiModel(operator=op, vaf_percent=float(v_best), source=source,
                                   initial_state=initial_state, rest_voltage=float(u[0]))
    return PrandtlIshlinskiiIdentification(
        model=model, vaf_percent=float(v_best), y_model=ym, turning_voltage=turning,
        wall_time=wall, settings={"n_play": n_play, "n_deadzone": n_deadzone,
                                  "initial_state": initial_state, "slope_min": slope_min,
                                  "sample_time": float(sample_time)})


def pi_state_at(model: PrandtlIshlinskiiModel, u0: float) -> np.ndarray:
    """Compute the play outputs after the actuator moves from its rest voltage to ``u0`` (V)."""
    op = model.operator
    if model.rest_voltage is None:
        return np.array(op.initial)
    v = np.array([model.rest_voltage, u0]) - op.u_offset
    return play_operators(v, op.thresholds, op.initial)[-1]

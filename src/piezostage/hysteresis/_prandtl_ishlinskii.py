"""Prandtl-Ishlinskii hysteresis, classical and modified, and its exact inverse.

The classical Prandtl-Ishlinskii (PI) operator is a weighted superposition of play (backlash)
operators of thresholds ``0 = r_0 < r_1 < ... < r_n``::

    H[v](t) = sum_i w_i F_{r_i}[v](t),   F_r[v]_k = max(v_k - r, min(v_k + r, F_r[v]_{k-1}))

The modified operator of Kuhnen (2003) puts a memoryless superposition of one-sided dead-zone
operators after it, ``Gamma = S o H`` with ``S[z] = sum_j s_j dz(z; d_j)``, which makes the
loop asymmetric and saturating. Here the input is taken relative to ``u_offset`` (V) and the
output relative to ``y_offset`` (m)::

    y = y_offset + S[H[u - u_offset]]        (S = identity for the classical model)

Both parts have analytic inverses of the same form (Kuhnen 2003, Eq. 14-17; Krejci and
Kuhnen 2001): the inverse of H is a PI operator with thresholds
``r'_j = sum_{i<=j} w_i (r_j - r_i)`` and weights ``w'_0 = 1 / w_0``,
``w'_j = -w_j / ((w_0 + ... + w_j)(w_0 + ... + w_{j-1}))``, initial outputs
``p'_j = (w_0 + ... + w_j) p_j + sum_{i>j} w_i p_i``; the inverse of a dead-zone superposition
with positive cumulative slopes is again one. :class:`PrandtlIshlinskiiInverse` is that
inverse in the generic form the C runtime evaluates (contracts.md, B)::

    z = sum_i ws_i dz(x - x_offset; rs_i),   u = u_offset + sum_j wp_j F_{rp_j}[z]

with ``dz(x; r) = max(x - r, 0)`` for ``r >= 0`` and ``min(x - r, 0)`` for ``r < 0``.
Positions below ``x_offset`` (the output of the relaxed operator at ``u_offset``) give
``z = 0`` and so the lowest voltage the model was identified from: the inverse holds there.

References
----------
K. Kuhnen, "Modeling, identification and compensation of complex hysteretic nonlinearities:
a modified Prandtl-Ishlinskii approach", European Journal of Control 9 (2003) 407-418.
M. Al Janaideh, S. Rakheja, C.-Y. Su, "An analytical generalized Prandtl-Ishlinskii model
inversion for hysteresis compensation in micropositioning control", IEEE/ASME Trans.
Mechatronics 16 (2011) 734-744.
"""

from __future__ import annotations

import math
from dataclasses import field

import numba
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen

__all__ = [
    "PrandtlIshlinskii",
    "PrandtlIshlinskiiInverse",
    "dead_zone",
    "play_operators",
]

MAX_TERMS = 32  # the C runtime's limit (contracts.md, B)


@numba.njit(cache=True, error_model="numpy")
def _plays(v, r, p0):
    N, n = v.shape[0], r.shape[0]
    out = np.empty((N, n))
    p = p0.copy()
    for k in range(N):
        vk = v[k]
        for i in range(n):
            lo = vk - r[i]
            hi = vk + r[i]
            q = p[i]
            if q < lo:
                q = lo
            elif q > hi:
                q = hi
            p[i] = q
            out[k, i] = q
    return out


@numba.njit(cache=True, error_model="numpy")
def _dz(x, r):
    if r >= 0.0:
        return x - r if x > r else 0.0
    return x - r if x < r else 0.0


@numba.njit(cache=True, error_model="numpy")
def _inverse_apply(x, xo, rs, ws, rp, wp, state, uo):
    N = x.shape[0]
    u = np.empty(N)
    for k in range(N):
        xk = x[k] - xo
        z = 0.0
        for i in range(rs.shape[0]):
            z += ws[i] * _dz(xk, rs[i])
        acc = 0.0
        for j in range(rp.shape[0]):
            q = state[j]
            if q < z - rp[j]:
                q = z - rp[j]
            elif q > z + rp[j]:
                q = z + rp[j]
            state[j] = q
            acc += wp[j] * q
        u[k] = uo + acc
    return u


def _signal(name: str, x) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ParameterError(name, f"array of shape {a.shape}", "a finite, non-empty 1-D array")
    return a


def _vector(name: str, x, *, n: int | None = None, unit: str = "") -> np.ndarray:
    a = np.ascontiguousarray(np.atleast_1d(np.asarray(x, dtype=np.float64)))
    if a.ndim != 1 or not np.all(np.isfinite(a)) or (n is not None and a.size != n):
        want = f"{n} finite values" if n is not None else "finite values"
        raise ParameterError(name, f"array of shape {a.shape}", want, unit=unit)
    return a


def play_operators(v, thresholds, initial=None) -> np.ndarray:
    """Evaluate play operators ``F_r[v]``, one per threshold.

    Parameters
    ----------
    v : array_like, shape (N,)
        Input (V for the actuator's operator, any unit).
    thresholds : array_like, shape (n,)
        Half-widths r_i >= 0, same unit as ``v``.
    initial : array_like, shape (n,), optional
        Outputs before the first sample (default: ``v[0]``, the relaxed state at the start).

    Returns
    -------
    ndarray, shape (N, n)
        The outputs, in the unit of ``v``.

    Examples
    --------
    >>> from piezostage.hysteresis import play_operators
    >>> play_operators([0.0, 2.0, 1.0, 0.0], [0.0, 1.0], initial=[0.0, 0.0]).tolist()
    [[0.0, 0.0], [2.0, 1.0], [1.0, 1.0], [0.0, 1.0]]
    """
    v = _signal("v", v)
    r = _vector("thresholds", thresholds)
    if np.any(r < 0):
        raise ParameterError("thresholds", r.tolist(), "values >= 0")
    p0 = np.full(r.size, v[0]) if initial is None else _vector("initial", initial, n=r.size)
    return _plays(v, r, p0)


def dead_zone(x, thresholds) -> np.ndarray:
    """Evaluate one-sided dead-zone operators (memoryless).

    ``max(x - r, 0)`` for r >= 0, ``min(x - r, 0)`` for r < 0.

    Parameters
    ----------
    x : array_like, shape (N,)
        Input (m in the inverse's form, any unit).
    thresholds : array_like, shape (n,)
        r_i, same unit as ``x``.

    Returns
    -------
    ndarray, shape (N, n)
        The outputs, in the unit of ``x``.
    """
    x = np.asarray(x, dtype=float)[:, None]
    r = _vector("thresholds", thresholds)[None, :]
    return np.where(r >= 0, np.maximum(x - r, 0.0), np.minimum(x - r, 0.0))


def _inverse_play(r, w, p0):
    """Compute thresholds, weights and initial outputs of the inverse of sum_i w_i F_{r_i}.

    Requires r_0 = 0, w_0 > 0, all partial sums of w > 0.
    """
    cw = np.cumsum(w)
    rp = np.array([np.sum(w[: j + 1] * (r[j] - r[: j + 1])) for j in range(r.size)])
    wp = np.empty_like(w)
    wp[0] = 1.0 / w[0]
    wp[1:] = -w[1:] / (cw[1:] * cw[:-1])
    # deviations d'_j = z - p'_j = sum_{i<=j} w_i (d_j - d_i), d_i = v - p_i
    pp = np.array([cw[j] * p0[j] + np.sum(w[j + 1:] * p0[j + 1:]) for j in range(r.size)])
    return rp, wp, pp


def _inverse_dead_zone(d, s):
    """Compute thresholds and weights of the inverse of ``sum_j s_j max(z - d_j, 0)`` on z >= 0.

    Requires 0 = d_0 < d_1 < ..., cumulative slopes > 0: breakpoints at the images of d_j,
    slopes inverted.

    Parameters
    ----------
    d : ndarray
        Dead-zone thresholds, increasing from 0 (the unit of z).
    s : ndarray
        Their weights (cumulative sums > 0), dimensionless.

    Returns
    -------
    (ndarray, ndarray)
        The inverse's thresholds (images of ``d``) and weights.
    """
    slopes = np.cumsum(s)
    # image of each breakpoint: S(d_j) = sum_{i<j} slope_i (d_{i+1} - d_i)
    img = np.concatenate([[0.0], np.cumsum(slopes[:-1] * np.diff(d))])
    inv = 1.0 / slopes
    return img, np.concatenate([[inv[0]], np.diff(inv)])


@frozen
class PrandtlIshlinskiiInverse:
    """The exact inverse of a (modified) Prandtl-Ishlinskii operator, position (m) -> voltage (V).

    ``z = sum_i deadzone_weights[i] dz(x - x_offset; deadzone_thresholds[i])`` (memoryless), then
    ``u = u_offset + sum_j play_weights[j] F_{play_thresholds[j]}[z]`` with the play outputs
    starting at ``play_initial`` (the C runtime evaluates this form, contracts.md B; at most
    32 terms of each kind).

    Attributes
    ----------
    play_thresholds : ndarray
        rp_j >= 0, in the unit of z (m).
    play_weights : ndarray
        wp_j, V/m (the first > 0, the others usually < 0).
    play_initial : ndarray
        Outputs of the plays before the first sample, m.
    deadzone_thresholds, deadzone_weights : ndarray
        rs_i (m) and ws_i (dimensionless); for the classical operator one term, ws = 1, rs = 0.
    u_offset : float
        V.
    x_offset : float
        m.
    """

    play_thresholds: np.ndarray
    play_weights: np.ndarray
    play_initial: np.ndarray
    deadzone_thresholds: np.ndarray
    deadzone_weights: np.ndarray
    u_offset: float = 0.0
    x_offset: float = 0.0

    def __post_init__(self) -> None:
        rp = _vector("play_thresholds", self.play_thresholds, unit="m")
        n = rp.size
        if n == 0 or n > MAX_TERMS or np.any(rp < 0):
            raise ParameterError("play_thresholds", rp.tolist(),
                                 f"1 to {MAX_TERMS} values >= 0", unit="m")
        rs = _vector("deadzone_thresholds", self.deadzone_thresholds, unit="m")
        if rs.size == 0 or rs.size > MAX_TERMS:
            raise ParameterError("deadzone_thresholds", rs.tolist(), f"1 to {MAX_TERMS} values",
                                 unit="m")
        for name, val in (("play_thresholds", rp),
                          ("play_weights", _vector("play_weights", self.play_weights, n=n)),
                          ("play_initial", _vector("play_initial", self.play_initial, n=n,
                                                   unit="m")),
                          ("deadzone_thresholds", rs),
                          ("deadzone_weights", _vector("deadzone_weights",
                                                       self.deadzone_weights, n=rs.size))):
            val.flags.writeable = False
            object.__setattr__(self, name, val)
        for name in ("u_offset", "x_offset"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ParameterError(name, v, "a finite number")
            object.__setattr__(self, name, float(v))

    def initial_state(self) -> np.ndarray:
        """Copy the play outputs before the first sample (the state :meth:`step` takes).

        Returns
        -------
        ndarray
            A fresh, writable copy of :attr:`play_initial`, m.
        """
        return np.array(self.play_initial, dtype=np.float64)

    def apply(self, x) -> np.ndarray:
        """Compute the voltages for the desired positions ``x``, from :attr:`play_initial`.

        Parameters
        ----------
        x : array_like, shape (N,)
            Desired positions, m.

        Returns
        -------
        ndarray, shape (N,)
            Voltages, V.
        """
        a = _signal("x", x)
        return _inverse_apply(a, self.x_offset, self.deadzone_thresholds, self.deadzone_weights,
                              self.play_thresholds, self.play_weights, self.initial_state(),
                              self.u_offset)

    def step(self, x: float, state: np.ndarray) -> float:
        """Compute one sample: the voltage for one position.

        Parameters
        ----------
        x : float
            Desired position, m.
        state : ndarray
            Play outputs (from :meth:`initial_state`), m; updated in place.

        Returns
        -------
        float
            Voltage, V.
        """
        return float(_inverse_apply(np.array([float(x)]), self.x_offset,
                                    self.deadzone_thresholds, self.deadzone_weights,
                                    self.play_thresholds, self.play_weights, state,
                                    self.u_offset)[0])

    def to_dict(self) -> dict:
        """Return the fields as a JSON-ready dictionary (SI units).

        Returns
        -------
        dict
            Field name -> value (arrays as lists).
        """
        return {k: (getattr(self, k).tolist() if isinstance(getattr(self, k), np.ndarray)
                    else getattr(self, k)) for k in (
            "play_thresholds", "play_weights", "play_initial", "deadzone_thresholds",
            "deadzone_weights", "u_offset", "x_offset")}


@frozen
class PrandtlIshlinskii:
    """A (modified) Prandtl-Ishlinskii operator ``y = y_offset + S[H[u - u_offset]]``.

    Attributes
    ----------
    thresholds : ndarray
        Play thresholds r_i, V; ``r_0 = 0``, increasing.
    weights : ndarray
        Play weights w_i, m/V for the classical operator (unit of z per V for the modified);
        ``w_0 > 0`` and every partial sum > 0 (invertible; identification gives w_i >= 0).
    initial : ndarray
        Play outputs before the first sample, V (relative to ``u_offset``).
    deadzone_thresholds : ndarray
        Dead-zone thresholds d_j of S (unit of z), ``d_0 = 0``, increasing; empty: classical.
    deadzone_weights : ndarray
        s_j; every partial sum (the slope of S on each segment) > 0.
    u_offset : float
        V.
    y_offset : float
        m.

    Examples
    --------
    A classical operator on a rising ramp from the relaxed state: ``y = sum_i w_i max(u - r_i,
    0)``, so at 50 V ``y = 1e-7 * 50 + 5e-8 * 40 + 2.5e-8 * 30 = 7.75e-6`` m; its inverse gives
    the voltage back:

    >>> import numpy as np
    >>> from piezostage.hysteresis import PrandtlIshlinskii
    >>> pi = PrandtlIshlinskii(thresholds=[0.0, 10.0, 20.0], weights=[1e-7, 5e-8, 2.5e-8],
    ...                        initial=[0.0, 0.0, 0.0])
    >>> u = np.linspace(0.0, 50.0, 101)
    >>> y = pi.response(u)
    >>> round(float(y[-1]) * 1e6, 9)
    7.75
    >>> bool(np.allclose(pi.inverse().apply(y), u, rtol=0, atol=1e-9))
    True
    """

    thresholds: np.ndarray
    weights: np.ndarray
    initial: np.ndarray
    deadzone_thresholds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    deadzone_weights: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_offset: float = 0.0
    y_offset: float = 0.0

    def __post_init__(self) -> None:
        r = _vector("thresholds", self.thresholds, unit="V")
        n = r.size
        if n == 0 or n > MAX_TERMS or r[0] != 0 or np.any(np.diff(r) <= 0):
            raise ParameterError("thresholds", r.tolist(), f"1 to {MAX_TERMS} increasing "
                                 "values starting at 0", unit="V")
        w = _vector("weights", self.weights, n=n)
        if np.any(np.cumsum(w) <= 0):
            raise ParameterError("weights", w.tolist(), "w_0 > 0 and every partial sum > 0 "
                                 "(an invertible operator)")
        p0 = _vector("initial", self.initial, n=n, unit="V")
        d = _vector("deadzone_thresholds", self.deadzone_thresholds) \
            if np.size(self.deadzone_thresholds) else np.zeros(0)
        s = _vector("deadzone_weights", self.deadzone_weights, n=d.size) \
            if d.size else np.zeros(0)
        if d.size:
            if d.size > MAX_TERMS or d[0] != 0 or np.any(np.diff(d) <= 0):
                raise ParameterError("deadzone_thresholds", d.tolist(), f"1 to {MAX_TERMS} "
                                     "increasing values starting at 0")
            if np.any(np.cumsum(s) <= 0):
                raise ParameterError("deadzone_weights", s.tolist(),
                                     "every partial sum > 0 (an invertible dead-zone operator)")
        for name, val in (("thresholds", r), ("weights", w), ("initial", p0),
                          ("deadzone_thresholds", d), ("deadzone_weights", s)):
            val.flags.writeable = False
            object.__setattr__(self, name, val)
        for name in ("u_offset", "y_offset"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ParameterError(name, v, "a finite number")
            object.__setattr__(self, name, float(v))

    @property
    def modified(self) -> bool:
        """True with a dead-zone (saturation) operator S."""
        return self.deadzone_thresholds.size > 0

    def response(self, u) -> np.ndarray:
        """Compute the output for the voltage ``u``, from :attr:`initial`.

        Parameters
        ----------
        u : array_like, shape (N,)
            Voltage, V.

        Returns
        -------
        ndarray, shape (N,)
            Output y, m.
        """
        u = _signal("u", u)
        z = _plays(u - self.u_offset, self.thresholds, np.array(self.initial)) @ self.weights
        if self.modified:
            z = self._saturation(z)
        return self.y_offset + z

    def _saturation(self, z: np.ndarray) -> np.ndarray:
        # S is linear (slope s_0) below 0: the modified operator's domain starts at z = 0
        d, s = self.deadzone_thresholds, self.deadzone_weights
        return s[0] * z + np.maximum(z[:, None] - d[None, 1:], 0.0) @ s[1:]

    def inverse(self, *, margin: float | None = None) -> PrandtlIshlinskiiInverse:
        """Build the exact analytic inverse (voltage for a desired output), from :attr:`initial`.

        Parameters
        ----------
        margin : float, optional
            How far below ``y_offset`` (m) the inverse stays exact: the generic form's
            ``z = dz(x - x_offset; 0)`` is 0 below ``x_offset``, so ``x_offset = y_offset -
            margin`` and the play states and ``u_offset`` are shifted to match (a play operator
            commutes with a constant shift of its input and state). Default: the output swing
            of the operator over twice its largest threshold.

        Returns
        -------
        PrandtlIshlinskiiInverse
            Position (m) -> voltage (V).
        """
        r, w = self.thresholds, self.weights
        s0 = float(self.deadzone_weights[0]) if self.modified else 1.0
        if margin is None:
            margin = s0 * float(np.sum(w)) * 2.0 * float(max(r[-1], r[1] if r.size > 1 else 1.0))
        if not (math.isfinite(margin) and margin >= 0):
            raise ParameterError("margin", margin, ">= 0", unit="m")
        rp, wp, pp = _inverse_play(r, w, self.initial)
        if self.modified:
            img, ws = _inverse_dead_zone(self.deadzone_thresholds, self.deadzone_weights)
        else:
            img, ws = np.zeros(1), np.ones(1)
        # below y_offset S (and so S^-1) is linear: S^-1(xi - margin) = S^-1 terms shifted by
        # margin, minus c0 = margin * ws_0; the -c0 is moved into the plays' state and u_offset
        c0 = margin * float(ws[0])
        rs = np.concatenate([[0.0], img[1:] + margin])
        return PrandtlIshlinskiiInverse(play_thresholds=rp, play_weights=wp,
                                        play_initial=pp + c0, deadzone_thresholds=rs,
                                        deadzone_weights=ws,
                                        u_offset=self.u_offset - c0 * float(np.sum(wp)),
                                        x_offset=self.y_offset - margin)

    def to_dict(self) -> dict:
        """Return the fields as a JSON-ready dictionary (SI units).

        Returns
        -------
        dict
            Field name -> value (arrays as lists).
        """
        return {"thresholds"
: self.thresholds.tolist(), "weights": self.weights.tolist(),
                "initial": self.initial.tolist(),
                "deadzone_thresholds": self.deadzone_thresholds.tolist(),
                "deadzone_weights": self.deadzone_weights.tolist(),
                "u_offset": self.u_offset, "y_offset": self.y_offset}

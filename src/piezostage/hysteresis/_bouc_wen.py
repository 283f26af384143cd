"""Bouc-Wen hysteresis operator (thesis Eq. 3.2-3.3) and its inverse (thesis 3.3).

Convention used throughout piezostage (the thesis's signs give an unbounded or non-monotonic
loop with Table 3.2's values; see ``docs/virtual_stage.md``)::

    x_h = d u - h                                                   (hysteretic displacement)
    dh/dt = alpha d du/dt - beta |du/dt| |h|^(n-1) h - gamma du/dt |h|^n

``x_h`` then drives the linear dynamics with unit DC gain: Eq. (3.2) writes this as
``m x'' + b x' + k x = k (d u - h)``. With ``alpha > 0`` and ``beta + gamma > 0`` the loop is
bounded, the rising branch lies below the falling one (as measured on piezo stacks), and ``h``
saturates at ``h_sat = (alpha d / (beta + gamma))^(1/n)``.

The operator is rate independent, so it is integrated in the input variable: each sample's input
increment is split into sub-steps no larger than ``du_max`` and integrated with Heun's method
(the virtual stage's operator and the identification's). For n = 1 Eq. (3.3) is linear in h on
each branch and the controller's model (``integration="exact"``, the C runtime's,
``docs/runtime.md``) uses its exact solution instead, split where h crosses 0. The inner loops
are compiled with numba.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_finite, check_positive

__all__ = [
    "BoucWenParameters",
    "bouc_wen_batch",
    "bouc_wen_response",
    "exercised_state",
    "invert_bouc_wen",
    "loop_width",
    "play",
]

_INTEGRATIONS = ("heun", "exact")
_DU_MAX = 0.25  # V: sub-step size; the error is O(du_max^2 (beta + gamma)^2) per reversal


@frozen
class BoucWenParameters:
    """Parameters of the Bouc-Wen operator in piezostage's sign convention.

    Attributes
    ----------
    d : float
        Voltage-to-displacement coefficient, m/V (the thesis's d31, really an effective d33
        times the amplification ratio).
    alpha : float
        Dimensionless hysteresis amplitude (A in the generalised form), > 0.
    beta, gamma : float
        Shape parameters, in 1/V for ``n = 1`` (m^(1-n)/V otherwise); ``beta + gamma > 0``.
    n : float
        Smoothness exponent, >= 1 (the thesis uses 1).
    """

    d: float
    alpha: float
    beta: float
    gamma: float
    n: float = 1.0

    def __post_init__(self) -> None:
        check_positive("d", self.d, unit="m/V")
        check_finite("alpha", self.alpha)
        check_finite("beta", self.beta, unit="1/V")
        check_finite("gamma", self.gamma, unit="1/V")
        if not self.n >= 1.0 or not math.isfinite(self.n):
            raise ParameterError("n", self.n, ">= 1")

    def replace(self, **changes: float) -> BoucWenParameters:
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes : float
            New values of fields, by name, in the fields' units.

        Returns
        -------
        BoucWenParameters
            The copy (validated again).
        """
        return dataclasses.replace(self, **changes)

    @property
    def saturation(self) -> float:
        """|h| reached on a long monotonic branch, m."""
        return (self.alpha * self.d / (self.beta + self.gamma)) ** (1.0 / self.n)

    def physical_problems(self) -> list[str]:
        """Reasons the loop would be unphysical (empty when it is physical).

        A physical piezo loop is bounded (``alpha > 0``, ``beta + gamma > 0``) and its output
        never decreases while the voltage increases: ``dh/du < d`` on every reachable branch.

        Returns
        -------
        list of str
            One sentence per violated condition.
        """
        problems = []
        if self.alpha <= 0:
            problems.append(f"alpha = {self.alpha:g} must be > 0 (bounded, counter-clockwise loop)")
        if self.beta + self.gamma <= 0:
            problems.append(f"beta + gamma = {self.beta + self.gamma:g} must be > 0 (bounded loop)")
        if not problems:
            hs = self.saturation
            # steepest dh/du on a rising branch: at h = 0 (beta <= gamma) or h = -h_sat
            slope = max(self.alpha * self.d,
                        self.alpha * self.d + (self.beta - self.gamma) * hs ** self.n)
            if slope >= self.d:
                problems.append(
                    f"max dh/du = {slope / self.d:.3g} d >= d: the displacement would fall while "
                    "the voltage rises (need alpha < 1 when beta <= gamma, "
                    "alpha < (beta + gamma) / (2 beta) otherwise)")
        return problems

    def physical_problem(self) -> tuple[str, float, str] | None:
        """Return the first reason of :meth:`physical_problems` for an error message.

        Returns
        -------
        (str, float, str) or None
            ``(parameter, value, valid range)``, or None for a physical loop.
        """
        if self.alpha <= 0:
            return "alpha", self.alpha, "> 0 (a physical loop: bounded, counter-clockwise)"
        if self.beta + self.gamma <= 0:
            return "beta + gamma", self.beta + self.gamma, "> 0 (a physical loop: bounded)"
        if self.physical_problems():
            limit = (1.0 if self.beta <= self.gamma
                     else (self.beta + self.gamma) / (2.0 * self.beta))
            return "alpha", self.alpha, (f"< {limit:.6g} with beta = {self.beta:.6g}, gamma = "
                                         f"{self.gamma:.6g} (a physical loop: else the "
                                         "displacement falls while the voltage rises)")
        return None

    def as_array(self) -> np.ndarray:
        """Pack the parameters in the layout the compiled kernels take.

        Returns
        -------
        ndarray, shape (5,)
            (d, alpha, beta, gamma, n) as float64, in the fields' units.
        """
        return np.array([self.d, self.alpha, self.beta, self.gamma, self.n], dtype=np.float64)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rate(h, s, d, alpha, beta, gamma, n):
    # dh/du on a branch of direction s = sign(du)
    ah = abs(h)
    if n == 1.0:
        return alpha * d - beta * s * h - gamma * ah
    p = ah ** (n - 1.0)
    return alpha * d - beta * s * p * h - gamma * p * ah


@numba.njit(cache=True, error_model="numpy")
def bw_increment(h, du, d, alpha, beta, gamma, n, du_max):
    """Advance the Bouc-Wen state h by an input increment du (Eq. 3.3, rate independent).

    Heun sub-steps of at most ``du_max``.

    Parameters
    ----------
    h : float
        Bouc-Wen state before the increment, m.
    du : float
        Input increment, V.
    d : float
        Piezoelectric coefficient of Eq. (3.2), m/V.
    alpha, beta, gamma, n : float
        Shape parameters of Eq. (3.3) (alpha, beta, gamma per V; n dimensionless).
    du_max : float
        Largest Heun sub-step, V (:data:`BOUC_WEN_DU_MAX`).

    Returns
    -------
    float
        The state after the increment, m.
    """
    if du == 0.0:
        return h
    s = 1.0 if du > 0.0 else -1.0
    if abs(du) <= du_max:  # the usual case at 10 kHz: one Heun step
        k1 = _rate(h, s, d, alpha, beta, gamma, n)
        return h + 0.5 * du * (k1 + _rate(h + du * k1, s, d, alpha, beta, gamma, n))
    m = int(math.ceil(abs(du) / du_max))
    step = du / m
    for _ in range(m):
        k1 = _rate(h, s, d, alpha, beta, gamma, n)
        k2 = _rate(h + step * k1, s, d, alpha, beta, gamma, n)
        h = h + 0.5 * step * (k1 + k2)
    return h


@numba.njit(cache=True, error_model="numpy", inline="always")
def play(p, u, r):
    """Play (backlash) operator of half-width ``r``: the voltage the hysteresis state sees.

    Input changes smaller than ``r`` after a reversal leave the output alone, so sensor noise
    fed back as a dither of the command does not wipe the Bouc-Wen state out (a plain n = 1
    Bouc-Wen operator forgets its state under dither; piezo ceramics keep their major loop).

    Parameters
    ----------
    p : float
        Output before this sample, V.
    u : float
        Input, V.
    r : float
        Half-width, V (>= 0).

    Returns
    -------
    float
        The new output, V.

    Examples
    --------
    >>> from piezostage.hysteresis import play
    >>> play(0.0, 0.5, 1.0), play(0.0, 3.0, 1.0), play(2.0, 1.5, 1.0)
    (0.0, 2.0, 2.0)
    """
    if u > p + r:
        return u - r
    if u < p - r:
        return u + r
    return p


@numba.njit(cache=True, error_model="numpy", inline="always")
def hysteresis_step(h, q, u, d, alpha, beta, gamma, n, du_max, r):
    """Advance the state to the voltage ``u``.

    The play output moves from q to q' and h follows it (``r = 0``: the plain operator,
    q' = u).

    Parameters
    ----------
    h : float
        Bouc-Wen state before the increment, m.
    q : float
        Play output before the step, V.
    u : float
        The new voltage, V.
    d : float
        Piezoelectric coefficient of Eq. (3.2), m/V.
    alpha, beta, gamma, n : float
        Shape parameters of Eq. (3.3) (alpha, beta, gamma per V; n dimensionless).
    du_max : float
        Largest Heun sub-step, V (:data:`BOUC_WEN_DU_MAX`).
    r : float
        Play half-width, V (>= 0).

    Returns
    -------
    (float, float)
        ``(h', q')``: the new state, m, and play output, V.
    """
    qn = play(q, u, r)
    return bw_increment(h, qn - q, d, alpha, beta, gamma, n, du_max), qn


@numba.njit(cache=True, error_model="numpy")
def _response(u, p, h0, u0, du_max, r, q0, exact):
    N = u.shape[0]
    x = np.empty(N)
    hs = np.empty(N)
    d, alpha, beta, gamma, n = p[0], p[1], p[2], p[3], p[4]
    h = h0
    q = q0
    for k in range(N):
        if exact:
            qn = play(q, u[k], r)
            h = _controller_increment(h, qn - q, d, alpha, beta, gamma, n, du_max)
            q = qn
        else:
            h, q = hysteresis_step(h, q, u[k], d, alpha, beta, gamma, n, du_max, r)
        hs[k] = h
        x[k] = d * u[k] - h
    return x, hs


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _batch(u, P, u0, du_max):
    M = P.shape[0]
    N = u.shape[0]
    out = np.empty((M, N))
    for j in numba.prange(M):
        d, alpha, beta, gamma, n = P[j, 0], P[j, 1], P[j, 2], P[j, 3], P[j, 4]
        h = 0.0
        prev = u0
        for k in range(N):
            h = bw_increment(h, u[k] - prev, d, alpha, beta, gamma, n, du_max)
            prev = u[k]
            out[j, k] = d * u[k] - h
    return out


@numba.njit(cache=True, error_model="numpy", inline="always")
def _substep_count(du, inv_du_max):
    # ceil(|du| / du_max) (inv_du_max = 1 / du_max)
    t = abs(du) * inv_du_max
    m = int(t)
    return m + 1 if float(m) < t else m


@numba.njit(cache=True, error_model="numpy", inline="always")
def _block(a, c, sg, h, st, n):
    # n >= 1 Heun sub-steps of st on one branch while the sign sg of h
    # holds (k(h) = a - c h): each is h -> h + st k(h) (1 - x / 2), x = c st, of slope
    # A = 1 - x + x^2 / 2; the first n - 1 compose to
    # h + st k(h) (1 - x / 2) (1 + A + ... + A^(n-2)) (O(log n), no division by c), the last is
    # bw_increment's. Returns (False, ...) where x > 1 or the last predictor (the farthest
    # point the rates see) has left the sign sg, else (True, h_n, A^(n-1), A^(n-2) or 0).
    x = c * st
    if not x <= 1.0:
        return False, h, 0.0, 0.0
    an = 1.0 - x + 0.5 * x * x
    p = 1.0
    g = 0.0
    q = 0.0
    if n >= 2:  # A^(n-2) and 1 + A + ... + A^(n-3), by squaring
        base = an
        gbase = 1.0
        k = n - 2
        while k > 0:
            if k & 1:
                g += p * gbase
                p *= base
            gbase *= 1.0 + base
            base *= base
            k >>= 1
        g += p
        q = p
        p *= an
    h1 = h + st * (a - c * h) * (1.0 - 0.5 * x) * g
    k2 = a - c * h1
    hp = h1 + st * k2
    if sg * hp < 0.0:
        return False, h, 0.0, 0.0
    return True, h1 + 0.5 * st * (k2 + (a - c * hp)), p, q


@numba.njit(cache=True, error_model="numpy", inline="always")
def _substeps(h, du, m, inv_m, d, alpha, beta, gamma):
    """Advance h by ``m`` Heun sub-steps of ``du / m`` (n = 1), with its derivatives in ``du``.

    The arithmetic of :func:`bw_increment` to round-off (``invert_bouc_wen``'s inverse of the
    Heun model; the C runtime uses the exact branch solution instead). While the sign ``sg`` of h holds along the move, ``k(h) = a - c h``
    (``a = alpha d``, ``c = beta s + gamma sg``) and every sub-step of size ``st`` is the
    affine map ``h -> h + st k(h) (1 - x / 2)``, ``x = c st``, of slope
    ``A = 1 - x + x^2 / 2``: the first ``m - 1`` compose to
    ``h + st k(h) (1 - x / 2) (1 + A + ... + A^(m-2))`` (O(log m) by squaring, no division by
    c) and the last is taken as in :func:`bw_increment`; then
    ``dh/du = (1 - x) A^(m-1) k(h)`` and
    ``d2h/du2 = -(c k(h) / m) (A^(m-1) + (m - 1) (1 - x)^2 A^(m-2))`` at fixed m. Where h
    crosses 0 within the move: the sub-steps before it one by one in the affine form (while
    the predictor keeps the sign of h), those across it as in :func:`bw_increment`, the rest in
    closed form with the new sign, with the first derivative only.

    Returns
    -------
    (bool, float, float, float)
        ``(one_branch, h_m, dh/du, d2h/du2)`` (``d2h/du2 = 0``, not known, across h = 0), in
        m, m/V and m/V^2.
    """
    a = alpha * d
    s = 1.0 if du > 0.0 else -1.0
    st = du * inv_m
    sg = 1.0 if h > 0.0 else (-1.0 if h < 0.0 else s)  # at h = 0 the predictor has sign s
    c = beta * s + gamma * sg
    x = c * st
    k1 = a - c * h
    ok, hm, p, q = _block(a, c, sg, h, st, m)
    if ok:
        return (True, hm, (1.0 - x) * p * k1,
                -c * k1 * inv_m * (p + float(m - 1) * (1.0 - x) * (1.0 - x) * q))
    dv = 0.0  # dh_j / du
    j = 0
    if x <= 1.0:
        an = 1.0 - x + 0.5 * x * x
        while j < m and sg * (h + st * (a - c * h)) >= 0.0:
            k1 = a - c * h
            dv = an * dv + (1.0 - x) * k1 * inv_m
            h = h + st * k1 * (1.0 - 0.5 * x)
            j += 1
    while j < m:
        sg = 1.0 if h > 0.0 else (-1.0 if h < 0.0 else s)
        c = beta * s + gamma * sg
        x = c * st
        k1 = a - c * h
        if sg * (h + st * k1) >= 0.0:
            ok, hm, p, q = _block(a, c, sg, h, st, m - j)
            if ok:
                return (False, hm, (1.0 - x + 0.5 * x * x) * p * dv
                        + float(m - j) * inv_m * (1.0 - x) * p * k1, 0.0)
        # a sub-step across 0, as in bw_increment; k' = -(beta s + gamma sign h)
        k1 = _rate(h, s, d, alpha, beta, gamma, 1.0)
        dk1 = -(beta * s + gamma * (1.0 if h >= 0.0 else -1.0))
        hp = h + st * k1
        k2 = _rate(hp, s, d, alpha, beta, gamma, 1.0)
        dk2 = -(beta * s + gamma * (1.0 if hp >= 0.0 else -1.0))
        dp = dv + k1 * inv_m + st * dk1 * dv
        dv = dv + 0.5 * ((k1 + k2) * inv_m + st * (dk1 * dv + dk2 * dp))
        h = h + 0.5 * st * (k1 + k2)
        j += 1
    return False, h, dv, 0.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def inverse_voltage(xd, h, q, d, alpha, beta, gamma, n, du_max, r, u_lo, u_hi):
    """Solve ``d u - h' = xd`` for the voltage u, h' being the state after u.

    Returns ``(u, h')``, h' where the solution gives it (to the solver's precision), else NaN.

    h' is :func:`hysteresis_step` from ``(h, q)`` (the twin's Heun model; the C runtime
    inverts the exact branch solution, :func:`_inverse_exact`). Inside the play band the state holds and x_h is linear in u. Outside it
    ``u = q + s r + dq`` with the state moving by dq. For n = 1 one Heun sub-step makes
    x_h(edge + dq) a quadratic in dq (for a given sign of the predictor): within one sub-step
    its root is the answer; beyond, m sub-steps add ``c^2 k1 (1 - 1/m^2) dq^3 / 6`` to the
    increment, one Newton step on that cubic from the root starts Halley's method on the exact
    m-sub-step increment (:func:`_substeps`, exact derivatives, fixed m; Newton where the sign
    of h changes within the move), stopped when the step, or the bound of the next one, is
    below ``1e-12 (1 + |edge|)`` V. For n != 1, Newton on :func:`bw_increment` from a
    first-order guess. x_h is monotonic in u. The state is integrated no further than
    ``[u_lo, u_hi]`` (the amplifier's range): a target beyond the bound gives
    ``bound + (x_d - x_h(bound)) / d``, a voltage past the bound for the caller to limit and
    for its anti-windup to see.
    """
    if xd + h <= d * (q + r) and xd + h >= d * (q - r):
        return (xd + h) / d, h  # inside the play band the state holds
    s = 1.0 if xd + h > d * (q + r) else -1.0
    edge = q + s * r
    bound = u_hi if s > 0.0 else u_lo
    span = bound - edge  # the largest state move, signed like s
    if s * span <= 0.0:
        return (xd + h) / d, math.nan
    e = xd - (d * edge - h)
    dq = 0.0
    inv_du_max = 1.0 / du_max
    inv_m = 1.0
    m = 0
    if n == 1.0:
        k1 = _rate(h, s, d, alpha, beta, gamma, n)
        sg = 1.0 if (d - k1) * (h * (d - k1) + e * k1) >= 0.0 else -1.0
        cc = beta * s + gamma * sg
        qa = 0.5 * cc * k1
        qb = d - 0.5 * (k1 + (alpha * d - cc * h))
        disc = qb * qb + 4.0 * qa * e
        if qb > 0.0 and disc > 0.0:
            sq = math.sqrt(disc)
            w = 2.0 * e / ((qb + sq) * sq)  # root / sq: one division for both
            root = w * sq
            if (s * root >= 0.0 and s * root <= s * span
                    and (h + root * k1 >= 0.0) == (sg > 0.0)):
                if abs(root) <= du_max:  # h' as bw_increment's single sub-step
                    return edge + root, h + 0.5 * root * (
                        k1 + _rate(h + root * k1, s, d, alpha, beta, gamma, n))
                m = _substep_count(root, inv_du_max)
                inv_m = 1.0 / float(m)
                dq = root + cc * cc * k1 * (1.0 - inv_m * inv_m) * (1.0 / 6.0) * root * root * w
    if dq == 0.0:
        slope = d - _rate(h, s, d, alpha, beta, gamma, n)
        dq = e / slope if slope > 1e-3 * d else e / d
        m = 0
    if s * dq > s * span:
        hb = bw_increment(h, span, d, alpha, beta, gamma, n, du_max)
        res = d * bound - hb - xd
        if s * res <= 0.0:  # the bound does not reach the target: a voltage past it
            return bound - res / d, math.nan
        dq = 0.5 * span
    tol = 1e-12 * (1.0 + abs(edge))
    if n == 1.0:
        cmax = abs(beta) + abs(gamma)
        if _substep_count(dq, inv_du_max) != m:
            m = _substep_count(dq, inv_du_max)
            m = 1 if m < 1 else m
            inv_m = 1.0 / float(m)
        for _ in range(8):
            closed, hn, dh, f2 = _substeps(h, dq, m, inv_m, d, alpha, beta, gamma)
            res = d * (edge + dq) - hn - xd
            jac = d - dh
            f2 = -f2  # f = d (edge + dq) - h_m - xd: f' = jac, f'' = f2
            if jac < 1e-3 * d:
                jac = 1e-3 * d
                closed = False
            if closed and res * f2 <= jac * jac:
                step = 2.0 * res * jac / (2.0 * jac * jac - res * f2)
            else:
                closed = False
                step = res / jac
            dq_new = dq - step
            if s * dq_new > s * span:
                # past the bound: a voltage past it if the bound does not reach the target,
                # else go on from halfway to it
                hb = bw_increment(h, span, d, alpha, beta, gamma, n, du_max)
                res = d * bound - hb - xd
                if s * res <= 0.0:
                    return bound - res / d, math.nan
                dq = 0.5 * (dq + span)
                continue
            if s * dq_new <= 0.0:
                dq_new = 0.5 * dq
            # stop when this step is below the tolerance or, after a Halley step, when the
            # next would be: |next| <= (|f''| / f') (|f''| / f' + |c|) |step|^3 bounds the
            # cubic convergence constant f''^2 / (4 f'^2) - f''' / (6 f') (|f'''| <~ |c f''|)
            step = dq_new - dq
            dq = dq_new
            if abs(step) <= tol or (closed and abs(f2) * (abs(f2) + cmax * jac)
                                    * abs(step * step * step) <= 0.1 * tol * jac * jac):
                m_end = _substep_count(dq, inv_du_max)
                if m_end == m or m_end == 0:
                    # h' from the last evaluation's Taylor expansion (f2 = 0 where unknown):
                    # the neglected terms are below the stop's own bound times f'
                    return edge + dq, hn + step * (dh - 0.5 * step * f2)
                m = m_end  # the root lies beyond a sub-step boundary
                inv_m = 1.0 / float(m)
        return edge + dq, math.nan
    for _ in range(8):
        hn = bw_increment(h, dq, d, alpha, beta, gamma, n, du_max)
        res = d * (edge + dq) - hn - xd
        s2 = 1.0 if dq >= 0.0 else -1.0
        jac = d - _rate(hn, s2, d, alpha, beta, gamma, n)
        if jac < 1e-3 * d:
            jac = 1e-3 * d
        dq_new = dq - res / jac
        if s * dq_new > s * span:  # past the bound: as above
            hb = bw_increment(h, span, d, alpha, beta, gamma, n, du_max)
            res = d * bound - hb - xd
            if s * res <= 0.0:
                return bound - res / d, math.nan
            dq = 0.5 * (dq + span)
            continue
        if s * dq_new < 0.0:
            dq_new = 0.0
        if abs(dq_new - dq) <= tol:
            return edge + dq_new, math.nan
        dq = dq_new
    return edge + dq, math.nan


@numba.njit(cache=True, error_model="numpy", inline="always")
def _exact_branch(a, c, inv_c, h, du):
    # n = 1 on a branch (direction s, sign sg of h): dh/du = a - c h, a = alpha d,
    # c = beta s + gamma sg, solved exactly: h - (k / c) expm1(-c du), k = a - c h
    # (h + a du for c = 0); also dh/du at the end, k exp(-c du). inv_c = 1 / c (0 for c = 0).
    # piezoctl.c's bw_branch
    k = a - c * h
    if c == 0.0:
        return h + k * du, k
    em = math.expm1(-c * du)
    return h - k * em * inv_c, k * (1.0 + em)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _inv(c):
    return 0.0 if c == 0.0 else 1.0 / c


@numba.njit(cache=True, error_model="numpy", inline="always")
def _exact_crossing(a, c, h):
    # the input move at which h, of sign opposite to the direction, reaches 0 on its branch;
    # inf where it never does (piezoctl.c's bw_crossing)
    x = -c * h / a
    if c == 0.0:
        return -h / a
    if not x > -1.0:
        return math.inf
    return math.log1p(x) / c


@numba.njit(cache=True, error_model="numpy", inline="always")
def _exact_increment(h, du, d, alpha, beta, gamma):
    # n = 1: h after the input move du, exact (split where h crosses 0); piezoctl.c's bw_exact
    a = alpha * d
    if du == 0.0:
        return h
    s = 1.0 if du > 0.0 else -1.0
    if s * h < 0.0:
        c = beta * s + gamma * (1.0 if h > 0.0 else -1.0)
        kmax = a - c * h if a - c * h > a else a  # the largest |dh/du| on the way to 0
        if abs(h) > kmax * abs(du):
            return _exact_branch(a, c, _inv(c), h, du)[0]  # cannot reach 0
        x0 = _exact_crossing(a, c, h)
        if s * du <= s * x0:
            return _exact_branch(a, c, _inv(c), h, du)[0]
        du -= x0
        h = 0.0
    c2 = (beta + gamma) * s
    return _exact_branch(a, c2, _inv(c2), h, du)[0]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _controller_increment(h, du, d, alpha, beta, gamma, n, du_max):
    # the controller's model: exact for n = 1, Heun sub-steps otherwise
    if n == 1.0:
        return _exact_increment(h, du, d, alpha, beta, gamma)
    return bw_increment(h, du, d, alpha, beta, gamma, n, du_max)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _inverse_exact(xd, h, q, d, alpha, beta, gamma, n, du_max, r, u_lo, u_hi):
    # inverse_voltage of the controller's model (piezoctl.c's bw_inverse): for n = 1 on the
    # exact branch solution, from the root of its second-order Taylor expansion by Halley's
    # method on the branch where the root lies; other n as inverse_voltage (Heun)
    if n != 1.0 or (xd + h <= d * (q + r) and xd + h >= d * (q - r)):
        return inverse_voltage(xd, h, q, d, alpha, beta, gamma, n, du_max, r, u_lo, u_hi)
    s = 1.0 if xd + h > d * (q + r) else -1.0
    edge = q + s * r
    bound = u_hi if s > 0.0 else u_lo
    span = bound - edge
    if s * span <= 0.0:
        return (xd + h) / d, math.nan
    e = xd - (d * edge - h)
    tol = 1e-12 * (1.0 + abs(edge))
    a = alpha * d
    cmax = abs(beta) + abs(gamma)
    base = 0.0
    hb0 = h
    eb = e
    c = beta * s + gamma * (1.0 if h > 0.0 else (-1.0 if h < 0.0 else s))
    kmax = a - c * h if a - c * h > a else a  # the largest |dh/du| on the way to h = 0
    # the root lies past h = 0 only if x_h there, at least d |h| / kmax - |h| away, is short
    # of the target: where |h| (d - kmax) >= kmax |e| it does not
    if s * h < 0.0 and abs(h) * (d - kmax) < kmax * abs(e):
        x0 = _exact_crossing(a, c, h)
        if s * x0 < s * span and s * (d * x0 + h - e) < 0.0:
            base = x0  # x_h at the crossing is short of the target: past it
            hb0 = 0.0
            eb = e - (d * x0 + h)
            c = (beta + gamma) * s
    inv_c = _inv(c)
    k0 = a - c * hb0
    qa = 0.5 * c * k0
    qb = d - k0
    if not qb > 1e-3 * d:
        qb = 1e-3 * d  # a state outside the loop (a user's h0): as the Newton guard
    disc = qb * qb + 4.0 * qa * eb
    t = 2.0 * eb / (qb + math.sqrt(disc)) if disc > 0.0 else eb / qb
    for _ in range(8):
        if s * (base + t) > s * span:
            # past the bound: a voltage past it if the bound does not reach the target, else
            # go on from halfway to it
            hb = _exact_increment(h, span, d, alpha, beta, gamma)
            res = d * bound - hb - xd
            if s * res <= 0.0:
                return bound - res / d, math.nan
            t = 0.5 * (t + span - base)
        hn, dh = _exact_branch(a, c, inv_c, hb0, t)
        g = d * t - (hn - hb0) - eb
        g1 = d - dh
        g2 = c * dh  # g'' = -h''
        if g1 < 1e-3 * d:
            g1 = 1e-3 * d  # outside the loop: a damped Newton step
            g2 = 0.0
        step = 2.0 * g * g1 / (2.0 * g1 * g1 - g * g2)
        t_new = t - step
        if s * t_new < 0.0:
            t_new = 0.5 * t
        step = t_new - t
        t = t_new
        # stop when this step, or the bound of the next one (Halley's cubic convergence,
        # |g'''| = |c g''|), is below the tolerance
        if ((abs(step) <= tol or abs(g2) * (abs(g2) + cmax * g1) * abs(step * step * step)
                <= 0.1 * tol * g1 * g1) and s * (base + t) <= s * span):
            # h' from the last evaluation's Taylor expansion
            return edge + base + t, hn + step * (dh - 0.5 * step * g2)
    return edge + base + t, math.nan


@numba.njit(cache=True, error_model="numpy")
def _inverse(xd, p, h0, u0, du_max, u_min, u_max, r, q0, exact):
    u = np.empty(xd.shape[0])
    d, alpha, beta, gamma, n = p[0], p[1], p[2], p[3], p[4]
    h = h0
    q = q0  # play output: the voltage the state has seen
    for k in range(xd.shape[0]):
        if exact:
            ui, h_after = _inverse_exact(xd[k], h, q, d, alpha, beta, gamma, n, du_max, r,
                                         u_min, u_max)
        else:
            ui, h_after = inverse_voltage(xd[k], h, q, d, alpha, beta, gamma, n, du_max, r,
                                          u_min, u_max)
        uk = min(max(ui, u_min), u_max)
        if uk == ui and h_after == h_after:  # the state the inverse found (piezoctl's bw_follow)
            q = play(q, uk, r)
            h = h_after
        elif exact:
            q_new = play(q, uk, r)
            h = _controller_increment(h, q_new - q, d, alpha, beta, gamma, n, du_max)
            q = q_new
        else:
            h, q = hysteresis_step(h, q, uk, d, alpha, beta, gamma, n, du_max, r)
        u[k] = uk
    return u


def _as_signal(name: str, u: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(u, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ParameterError(name, f"array of shape {a.shape}", "a non-empty 1-D array")
    if not np.all(np.isfinite(a)):
        raise ParameterError(name, "array with NaN or inf", "finite values")
    return a


def _as_param_rows(params: np.ndarray) -> np.ndarray:
    """Parameter sets as a C-contiguous (M, 5) float64 array of (d, alpha, beta, gamma, n)."""
    P = np.ascontiguousarray(params, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 5:
        raise ParameterError("params", f"array of shape {P.shape}", "shape (M, 5)")
    return P


def bouc_wen_response(
    u: np.ndarray,
    params: BoucWenParameters,
    *,
    h0: float = 0.0,
    u0: float = 0.0,
    du_max: float = _DU_MAX,
    play: float = 0.0,
    play_state: float | None = None,
    integration: str = "heun",
) -> tuple[np.ndarray, np.ndarray]:
    """Hysteretic displacement ``x_h = d u - h`` and the internal state ``h`` for a voltage ``u``.

    With ``play > 0`` the state is driven by the output of a play operator of that half-width
    (:func:`play`; the virtual stage's hysteresis), not by ``u`` itself.

    Parameters
    ----------
    u : array_like
        Voltage samples, V.
    params : BoucWenParameters
    h0 : float, optional
        Initial h, m (0: virgin state).
    u0 : float, optional
        Voltage before the first sample, V.
    du_max : float, optional
        Largest integration sub-step in voltage, V.
    play : float, optional
        Half-width of the play ahead of the state, V (0: the plain operator of Eq. 3.3).
    play_state : float, optional
        Play output before the first sample, V (default ``u0``).
    integration : {"heun", "exact"}, optional
        ``"heun"``: Heun sub-steps of at most ``du_max`` (the virtual stage's operator and
        the identification's). ``"exact"``: for n = 1 the exact solution of Eq. (3.3) on each
        branch, where it is linear in h (``h(u0 + du) = a/c + (h0 - a/c) exp(-c du)``,
        ``a = alpha d``, ``c = beta sign(du) + gamma sign(h)``, split where h crosses 0):
        the controller runtime's model (docs/runtime.md); for n != 1 the same as ``"heun"``.

    Returns
    -------
    x_h, h : ndarray
        In m.

    Examples
    --------
    A rising ramp gives ``x_h < d u`` (the rising branch lies below the line ``d u``), and the
    state stays below its saturation:

    >>> import numpy as np
    >>> from piezostage.hysteresis import BoucWenParameters, bouc_wen_response
    >>> p = BoucWenParameters(d=1.5e-7, alpha=0.2, beta=0.02, gamma=0.01)
    >>> u = np.linspace(0.0, 100.0, 401)
    >>> x_h, h = bouc_wen_response(u, p)
    >>> bool(np.all(x_h[1:] < p.d * u[1:])), bool(h.max() < p.saturation)
    (True, True)
    """
    a = _as_signal("u", u)
    r, q0 = _play_args(play, play_state, u0)
    return _response(a, params.as_array(), float(h0), float(u0), float(du_max), r, q0,
                     _exact(integration))


def _exact(integration: str) -> bool:
    if integration not in _INTEGRATIONS:
        raise ParameterError("integration", integration, "'heun' or 'exact'")
    return integration == "exact"


def _play_args(play: float, play_state: float | None, u0: float) -> tuple[float, float]:
    r = check_positive("play", play, unit="V", allow_zero=True)
    q0 = float(u0) if play_state is None else check_finite("play_state", play_state, unit="V")
    return float(r), float(q0)


def bouc_wen_batch(
    u: np.ndarray, params: np.ndarray, *, u0: float = 0.0, du_max: float = _DU_MAX
) -> np.ndarray:
    """Hysteretic displacement for many parameter sets at once (compiled, parallel).

    Parameters
    ----------
    u : array_like, shape (N,)
        Voltage, V.
    params : array_like, shape (M, 5)
        Rows of (d, alpha, beta, gamma, n), in m/V, 1, 1/V, 1/V, 1.
    u0 : float, optional
        Voltage before the first sample, V.
    du_max : float, optional
        Largest integration sub-step in voltage, V.

    Returns
    -------
    ndarray, shape (M, N)
        x_h in m for each parameter set, from the virgin state.
    """
    a = _as_signal("u", u)
    P = _as_param_rows(params)
    return _batch(a, P, float(u0), float(du_max))


def invert_bouc_wen(
    x_desired: np.ndarray,
    params: BoucWenParameters,
    *,
    h0: float = 0.0,
    u0: float = 0.0,
    u_min: float = -np.inf,
    u_max: float = np.inf,
    du_max: float = _DU_MAX,
    play: float = 0.0,
    play_state: float | None = None,
    integration: str = "heun",
) -> np.ndarray:
    """Voltage that makes the Bouc-Wen operator produce ``x_desired`` (inverse feedforward).

    Each sample solves ``d u_k - h(u_k) = x_k`` exactly (Newton on the sub-stepped increment),
    so ``bouc_wen_response(invert_bouc_wen(x, p), p)[0]`` reproduces ``x`` to solver precision
    wherever the required voltage is inside ``[u_min, u_max]``. With a play (``play > 0``) the
    state holds while ``u`` stays within the play band after a reversal, and there
    ``u_k = (x_k + h) / d`` exactly; the same ``play`` must be given to :func:`bouc_wen_response`.

    Parameters
    ----------
    x_desired : array_like
        Desired quasi-static displacement, m.
    params : BoucWenParameters
        Must be physical (see :meth:`BoucWenParameters.physical_problems`).
    h0 : float, optional
        Initial h, m (0: virgin state).
    u0 : float, optional
        Voltage before the first sample, V.
    u_min, u_max : float, optional
        Voltage range of the amplifier, V; the result is limited to it (this is the amplifier's
        saturation, stated by the caller, not a silent clip of the user's request).
    du_max : float, optional
        Largest integration sub-step in voltage, V.
    play, play_state : float, optional
        As in :func:`bouc_wen_response`, V.
    integration : {"heun", "exact"}, optional
        The forward model inverted, as in :func:`bouc_wen_response` (``"exact"``: the C
        controller runtime's, Halley's method on the exact branch solution for n = 1).

    Returns
    -------
    ndarray
        Voltage, V, one sample per sample of ``x_desired``.

    Raises
    ------
    ParameterError
        If the loop is not physical (not invertible).

    Examples
    --------
    The operator driven by the inverse's voltage reproduces the target:

    >>> import numpy as np
    >>> from piezostage.hysteresis import BoucWenParameters, bouc_wen_response, invert_bouc_wen
    >>> p = BoucWenParameters(d=1.5e-7, alpha=0.2, beta=0.02, gamma=0.01)
    >>> x = 10e-6 * np.sin(np.linspace(0.0, 2.0 * np.pi, 500)) ** 2
    >>> u = invert_bouc_wen(x, p)
    >>> x_h, _ = bouc_wen_response(u, p)
    >>> bool(np.max(np.abs(x_h - x)) < 1e-12)
    True
    """
    problem = params.physical_problem()
    if problem is not None:
        raise ParameterError(*problem)
    a = _as_signal("x_desired", x_desired)
    r, q0 = _play_args(play, play_state, u0)
    exact = _exact(integration)
    return _inverse(a, params.as_array(), float(h0), float(u0), float(du_max),
                    float(u_min), float(u_max), r, q0, exact)


def exercised_state(
    params: BoucWenParameters, *, u_min: float, u_max: float, play: float = 0.0
) -> float:
    """Compute the state h of an exercised actuator back at ``u_min``.

    After one full cycle ``u_min -> u_max -> u_min`` the state no longer depends on where it
    started (it saturates within a few ``1 / (beta + gamma)`` volts). This is the rest state at
    which a user zeroes the sensor; measured loops then close at (u_min, 0).

    Parameters
    ----------
    params : BoucWenParameters
        The operator.
    u_min, u_max : float
        Voltage range of the cycle, V.
    play : float, optional
        Half-width of a play operator ahead of the state (the virtual stage's), V.

    Returns
    -------
    float
        h at the end of the cycle, m.
    """
    hi = u_max - play
    cycle = np.concatenate([np.linspace(u_min, hi, 2001), np.linspace(hi, u_min, 2001)])
    _, h = bouc_wen_response(cycle, params, u0=u_min)
    return float(h[-1])


def loop_width(u: np.ndarray, y: np.ndarray, *, n_bins: int = 200) -> float:
    """Largest gap between the rising and the falling branch, as a fraction of the output range.

    The input range is divided into ``n_bins`` bins; in each bin the mean output while ``u``
    rises and while it falls are compared. Bins with samples of only one direction are skipped.

    Parameters
    ----------
    u : array_like
        Input (voltage, V, or any unit); must rise and fall.
    y : array_like
        Output, same length (m, or any unit).
    n_bins : int, optional
        Number of input bins.

    Returns
    -------
    float
        Gap / (max y - min y), dimensionless (0 for a constant output).
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    du = np.diff(u)
    uu, yy = u[1:], y[1:]
    rising, falling = du > 0, du < 0
    if not rising.any() or not falling.any():
        raise ParameterError("u", "monotonic signal", "a signal that rises and falls")
    edges = np.linspace(uu.min(), uu.max(), n_bins + 1)
    idx = np.clip(np.digitize(uu, edges) - 1, 0, n_bins - 1)
    gap = 0.0
    for b in range(n_bins):
        r = rising & (idx == b)
        f = falling & (idx == b)
        if r.any() and f.any():
            gap = max(gap, abs(yy[f].mean() - yy[r].mean()))
    span = y.max() - y.min()
    return gap / span if span > 0 else 0.0

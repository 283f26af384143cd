"""Bouc-Wen identification from a triangle test (thesis 3.4, Eq. 3.4-3.6, Fig. 3.10-3.16).

The thesis fits the shape parameters (alpha, beta, gamma) of Eq. (3.3), each in [-2, 2]
(Eq. 3.6), minimising ``f = 100 - VAF`` (Eq. 3.5) with MATLAB's GA (population 200, crossover
fraction 0.8, 20 generations), with mass, stiffness and damping fixed (Table 3.1) and d from
the data sheet. Here pymoo's GA does the same, seeded, and two things make it work on a stage
that is not the thesis's:

- ``d`` and the output offset are fitted too, exactly, by *variable projection*: with n = 1 the
  model output is linear in d (h = d w, and w does not depend on d) and in the offset, so for
  every individual the compiled kernel runs the model once with d = 1 and accumulates the three
  sums that give the VAF-optimal d = cov(y, s) / var(s) in closed form; the GA then searches
  only the thesis's three shape parameters, and no individual is stored sample by sample.
  (For n != 1 the GA's beta, gamma are those of w = h / d, converted back at the end.)
- a refinement from the GA's best (optional, default on): bounded quasi-Newton with a
  batched central-difference gradient, then a short Nelder-Mead.

The whole population is simulated at once (``numba.prange`` over individuals).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import field

import numba
import numpy as np
import scipy.optimize

from .._errors import ParameterError
from .._frozen import frozen
from .._ga import run_ga
from .._validate import check_choice, check_finite, check_integer, check_positive, check_range
from ..data import Record
from ..hysteresis import (
    BOUC_WEN_DU_MAX,
    bouc_wen_response,
    bw_increment,
    exercised_state,
    play,
    structure_matrices,
)
from ..metrics import vaf
from ._data import record_arrays
from ._model_file import INITIAL_STATES, BoucWenModel

__all__ = [
    "PLAY_BOUNDS",
    "TABLE_3_1",
    "BoucWenIdentification",
    "identify_bouc_wen",
    "simulate_bouc_wen_model",
    "structure_from_transfer_function",
]

# Table 3.1: m = 0.1 kg, k = 76.7 N/mm; the damping "470 N.mm/s" read as 470 N s/m (see docs)
TABLE_3_1 = {"mass": 0.1, "stiffness": 76.7e3, "damping": 470.0}
_PENALTY = 1e3  # objective of an individual whose response diverges or anti-correlates
MIN_SAMPLES = 100
#: search range of the play half-width when it is fitted (``play="fit"``), V: from none to
#: a few volts (the dither of a closed loop's sensor noise is ~0.3 V RMS; a play wider than
#: a few V would show as a visible dead band at every reversal of a 150 V triangle); on a
#: record spanning less than 100 V the upper end is 5 % of its span
PLAY_BOUNDS = (0.0, 5.0)
_PLAY_SPAN_FRACTION = 0.05


@numba.njit(cache=True, error_model="numpy", inline="always")
def _initial_h(mode, row, alpha, beta, gamma, n_exp, u0, lo, hi, du_max):
    # mode 0: virgin (h = 0) at u0; 1: cycled over [lo, hi], back to lo, then to u0 (with a
    # play of half-width r the state sees lo .. hi - r: the caller passes hi - r);
    # 2: h = c h_sat with c = row[3] in [-1, 1] (fitted), h_sat of d = 1
    if mode == 1:
        h = bw_increment(0.0, hi - lo, 1.0, alpha, beta, gamma, n_exp, du_max)
        h = bw_increment(h, lo - hi, 1.0, alpha, beta, gamma, n_exp, du_max)
        return bw_increment(h, u0 - lo, 1.0, alpha, beta, gamma, n_exp, du_max)
    if mode == 2:
        bg = beta + gamma
        if bg > 0.0 and alpha > 0.0:
            return row[3] * (alpha / bg) ** (1.0 / n_exp)
    return 0.0


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _projection_sums(u, yc, P, n_exp, ab, u0, lo, hi, mode, du_max, rcol, r_fixed, out):
    """For each row (alpha, beta, gamma[, c][, r]) of P: sums of s, s^2 and s * yc with d = 1.

    From the initial state of ``mode`` (:func:`_initial_h`). The state is driven through a
    play of half-width ``P[j, rcol]`` (``rcol >= 0``: fitted) or ``r_fixed`` (V); its output
    starts at ``u0``.
    """
    N = u.shape[0]
    for j in numba.prange(P.shape[0]):
        alpha, beta, gamma = P[j, 0], P[j, 1], P[j, 2]
        r = P[j, rcol] if rcol >= 0 else r_fixed
        h = _initial_h(mode, P[j], alpha, beta, gamma, n_exp, u0, lo, hi - r, du_max)
        prev = u0
        x0, x1 = u0 - h, 0.0
        s1 = 0.0
        s2 = 0.0
        sy = 0.0
        for k in range(N):
            s1 += x0
            s2 += x0 * x0
            sy += x0 * yc[k]
            q = play(prev, u[k], r)
            h = bw_increment(h, q - prev, 1.0, alpha, beta, gamma, n_exp, du_max)
            prev = q
            v = u[k] - h
            t0 = ab[0] * x0 + ab[1] * x1 + ab[4] * v
            x1 = ab[2] * x0 + ab[3] * x1 + ab[5] * v
            x0 = t0
        out[j, 0] = s1
        out[j, 1] = s2
        out[j, 2] = sy


_LANES = 16  # individuals advanced together per thread (independent chains: SIMD, no latency)


@numba.njit(cache=True, error_model="numpy")
def _play_output(u, u0, r):
    """Compute the output of a play of half-width ``r`` (V) for the input ``u``, from ``u0``."""
    q = np.empty(u.shape[0])
    p = u0
    for k in range(u.shape[0]):
        p = play(p, u[k], r)
        q[k] = p
    return q


# only the value-safe fast-math flags: with all of them (reassociation, contraction) the sums
# depended on whether this kernel was compiled in the process or loaded from numba's cache
# (the quick report's alpha 0.6470755 against 0.6470716, same seed); these keep the
# vectorisation (1.0 ns per individual and sample, 0.8 with all flags, 2.0 with none)
@numba.njit(cache=True, error_model="numpy", parallel=True,
            fastmath={"nnan", "ninf", "nsz"})
def _projection_sums_lanes(u, qd, yc, P, ab, u0, lo, hi, mode, du_max, out):
    """:func:`_projection_sums` for n = 1, ``_LANES`` individuals at a time.

    The state is driven by ``qd`` (the input through a fixed play, shared by every
    individual; ``u`` itself without a play), the structure by ``u``.

    The input, and so each sample's increment, its sign and its number of Heun sub-steps, is
    the same for every individual; only the states differ. Advancing a block of individuals
    sample by sample turns the inner loop into independent, branch-free arithmetic the compiler
    vectorises, instead of one latency-bound chain per individual.
    """
    M = P.shape[0]
    N = u.shape[0]
    L = _LANES
    nb = (M + L - 1) // L
    a0, a1, a2, a3, a4, a5 = ab[0], ab[1], ab[2], ab[3], ab[4], ab[5]
    for b in numba.prange(nb):
        al = np.empty(L)
        be = np.empty(L)
        ga = np.empty(L)
        h = np.empty(L)
        x0 = np.empty(L)
        x1 = np.zeros(L)
        s1 = np.zeros(L)
        s2 = np.zeros(L)
        sy = np.zeros(L)
        for i in range(L):
            j = min(b * L + i, M - 1)  # the last block is padded with the last row
            al[i], be[i], ga[i] = P[j, 0], P[j, 1], P[j, 2]
            h[i] = _initial_h(mode, P[j], al[i], be[i], ga[i], 1.0, u0, lo, hi, du_max)
            x0[i] = u0 - h[i]
        prev = u0
        for k in range(N):
            uk = u[k]
            yk = yc[k]
            du = qd[k] - prev
            prev = qd[k]
            sg = 1.0 if du > 0.0 else -1.0
            m = 1 if abs(du) <= du_max else int(math.ceil(abs(du) / du_max))
            st = du / m
            if m == 1:
                for i in range(L):
                    xi = x0[i]
                    s1[i] += xi
                    s2[i] += xi * xi
                    sy[i] += xi * yk
                    hh = h[i]
                    k1 = al[i] - be[i] * sg * hh - ga[i] * abs(hh)
                    hp = hh + st * k1
                    k2 = al[i] - be[i] * sg * hp - ga[i] * abs(hp)
                    hh = hh + 0.5 * st * (k1 + k2)
                    h[i] = hh
                    v = uk - hh
                    x0[i] = a0 * xi + a1 * x1[i] + a4 * v
                    x1[i] = a2 * xi + a3 * x1[i] + a5 * v
            else:
                for i in range(L):
                    xi = x0[i]
                    s1[i] += xi
                    s2[i] += xi * xi
                    sy[i] += xi * yk
                    hh = h[i]
                    for _ in range(m):
                        k1 = al[i] - be[i] * sg * hh - ga[i] * abs(hh)
                        hp = hh + st * k1
                        k2 = al[i] - be[i] * sg * hp - ga[i] * abs(hp)
                        hh = hh + 0.5 * st * (k1 + k2)
                    h[i] = hh
                    v = uk - hh
                    x0[i] = a0 * xi + a1 * x1[i] + a4 * v
                    x1[i] = a2 * xi + a3 * x1[i] + a5 * v
        for i in range(L):
            j = b * L + i
            if j < M:
                out[j, 0] = s1[i]
                out[j, 1] = s2[i]
                out[j, 2] = sy[i]


def _refine(obj, x0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Polish the GA's best inside the bounds.

    Bounded quasi-Newton (L-BFGS-B) with a central difference gradient whose 2 n + 1 points
    are simulated as one batch (in parallel), then Nelder-Mead from there for a few steps in
    case the gradient stalled on a kink; the GA's best is kept if neither improves on it.
    """
    step = 1e-6 * (hi - lo)
    eye = np.eye(x0.size)

    def fun(x):
        X = np.vstack([x, x + step * eye, x - step * eye])
        f = obj(X)
        g = (f[1:1 + x.size] - f[1 + x.size:]) / (2.0 * step)
        if not np.all(np.isfinite(g)) or np.any(f >= _PENALTY):
            g = np.where(np.isfinite(g), g, 0.0)
        return float(f[0]), g

    f0 = float(obj(x0)[0])
    sol = scipy.optimize.minimize(fun, x0, jac=True, method="L-BFGS-B",
                                  bounds=list(zip(lo, hi, strict=True)),
                                  options={"maxiter": 40, "ftol": 1e-12, "gtol": 1e-9})
    best, fb = (np.asarray(sol.x, dtype=float), float(sol.fun)) if sol.fun <= f0 else (x0, f0)
    nm = scipy.optimize.minimize(lambda x: float(obj(x)[0]), best, method="Nelder-Mead",
                                 bounds=list(zip(lo, hi, strict=True)),
                                 options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 25})
    return np.asarray(nm.x, dtype=float) if nm.fun < fb else best


_PLAY_GRID = 6  # play values of the profile over play_bounds (1 V apart over 0-5 V)


def _play_profile(obj, ga_best: np.ndarray, lo: np.ndarray, hi: np.ndarray, *,
                  refine: bool) -> np.ndarray:
    """Fit the play half-width (the last variable) by a profile over a grid of values.

    The objective is nearly flat along the play (a wider play is imitated by a rounder loop:
    the GA over all variables at once stalls on that ridge), but the other parameters move
    smoothly with it. So the play is fixed at each value of a grid over its bounds and the
    others polished from their values at the neighbouring grid point (a sweep up, then one
    down, starting from the GA's best), then all variables are polished together from the
    best grid point. Without ``refine`` the best of the GA's and the grid's is returned.
    """
    n = ga_best.size - 1
    grid = np.linspace(lo[n], hi[n], _PLAY_GRID)
    best, f_best = ga_best, float(obj(ga_best)[0])
    for order in (grid, grid[::-1]):
        x = ga_best[:n]
        for r in order:
            fixed = _Objective(obj.u, obj.y, obj.n, obj.ab, obj.fixed_d, obj.mode,
                               rcol=-1, r_fixed=float(r))
            x = _refine(fixed, x, lo[:n], hi[:n])
            f = float(fixed(x)[0])
            obj.evaluations += fixed.evaluations
            if f < f_best:
                best, f_best = np.append(x, r), f
    return _refine(obj, best, lo, hi) if refine else best


class _Objective:
    """100 - VAF for rows of (alpha, beta, gamma[, c][, r]), d (and the offset) projected out.

    ``rcol``: the column of the fitted play half-width (-1: the play is ``r_fixed``, V).
    """

    def __init__(self, u, y, n, ab, fixed_d, mode, lanes=True, rcol=-1, r_fixed=0.0):
        self.rcol = int(rcol)
        self.r_fixed = float(r_fixed)
        # the lanes kernel shares one input increment between individuals: a fixed play
        self.lanes = bool(lanes) and self.rcol < 0
        self.qd = _play_output(u, float(u[0]), self.r_fixed) if self.r_fixed > 0 else u
        self.mode = int(mode)
        self.u = u
        self.span = (float(u[0]), float(u.min()), float(u.max()))  # first, lowest, highest V
        self.y = y
        self.N = u.size
        self.ymean = float(np.mean(y))
        self.yc = y - self.ymean
        self.vary = float(np.mean(self.yc ** 2))
        self.n = float(n)
        self.ab = ab
        self.fixed_d = fixed_d
        self.evaluations = 0

    def stats(self, X):
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=np.float64)
        out = np.empty((X.shape[0], 3))
        u0, lo, hi = self.span
        if self.n == 1.0 and self.lanes and X.shape[0] > 1:
            # the state sees the cycle through the fixed play: lo .. hi - r (mode 1)
            _projection_sums_lanes(self.u, self.qd, self.yc, X, self.ab, u0, lo,
                                   hi - self.r_fixed, self.mode, BOUC_WEN_DU_MAX, out)
        else:  # hi - r per row there
            _projection_sums(self.u, self.yc, X, self.n, self.ab, u0, lo, hi, self.mode,
                             BOUC_WEN_DU_MAX, self.rcol, self.r_fixed, out)
        self.evaluations += X.shape[0]
        with np.errstate(all="ignore"):
            mean_s = out[:, 0] / self.N
            var_s = out[:, 1] / self.N - mean_s ** 2
            cov = out[:, 2] / self.N
            if self.fixed_d is None:
                d = cov / var_s
            else:
                d = np.full(X.shape[0], self.fixed_d)
            var_r = self.vary - 2.0 * d * cov + d * d * var_s
            f = 100.0 * var_r / self.vary
        bad = ~np.isfinite(f) | ~np.isfinite(d) | (d <= 0) | ~(var_s > 0)
        f = np.where(bad, _PENALTY, f)
        return f, d, mean_s

    def __call__(self, X):
        return self.stats(X)[0]


@frozen
class BoucWenIdentification:
    """Result of :func:`identify_bouc_wen`.

    Attributes
    ----------
    model : BoucWenModel
        The identified model (SI units).
    vaf_percent : float
        VAF of the model on the record, Eq. (3.4), percent.
    objective : float
        100 - VAF, Eq. (3.5).
    history : ndarray
        Best objective after each GA generation (Fig. 3.14).
    ga_best : ndarray
        (alpha, beta, gamma[, c][, r]) of the GA's best individual, before refinement (c: the
        fitted initial state's fraction of saturation; r: the fitted play half-width, V).
    evaluations : int
        Model simulations run (GA and refinement).
    wall_time : float
        s (informative; not part of the deterministic result).
    y_model : ndarray
        Model output on the record, m (Fig. 3.15, 3.16).
    physical_problems : list of str
        Why the identified loop would not be invertible (empty when it is).
    settings : dict
        Bounds, population, generations, crossover, seed, refinement, fixed parameters.
    """

    model: BoucWenModel
    vaf_percent: float
    objective: float
    history: np.ndarray
    ga_best: np.ndarray
    evaluations: int
    wall_time: float
    y_model: np.ndarray
    physical_problems: list[str] = field(default_factory=list)
    settings: dict = field(default_factory=dict)


def structure_from_transfer_function(model, *, mass: float = TABLE_3_1["mass"]) -> dict:
    """Mass, stiffness and damping of the 2nd-order structure that matches a linear model.

    ``k / (m s^2 + b s + k) = 1 - (b/k) s + ((b/k)^2 - m/k) s^2 + ...`` is matched to the first
    two moments of ``G(s) / G(0)`` (its low-frequency lag and curvature), which is what a slow
    triangle test sees; ``mass`` is not observable from an FRF in m/V, so it is given.

    Parameters
    ----------
    model : control.TransferFunction
        An identified linear model (any order, finite non-zero DC gain).
    mass : float
        kg.

    Returns
    -------
    dict
        ``{"mass": kg, "stiffness": N/m, "damping": N s/m}``.

    Examples
    --------
    A second-order structure is matched exactly by itself:

    >>> import control as ct
    >>> from piezostage.identification import structure_from_transfer_function
    >>> m, b, k = 0.05, 20.0, 2e6
    >>> s = structure_from_transfer_function(ct.tf([k], [m, b, k]), mass=m)
    >>> [round(s[name] / ref, 9) for name, ref in (("stiffness", k), ("damping", b))]
    [1.0, 1.0]
    """
    check_positive("mass", mass, unit="kg")
    num = np.asarray(model.num[0][0], dtype=float)[::-1]  # ascending
    den = np.asarray(model.den[0][0], dtype=float)[::-1]
    if den[0] == 0 or num[0] == 0:
        raise ParameterError("linear model", model, "a model with a finite, non-zero DC gain")
    # series N/D = c0 + c1 s + c2 s^2
    n = np.zeros(3)
    d = np.zeros(3)
    n[: min(3, num.size)] = num[:3]
    d[: min(3, den.size)] = den[:3]
    c0 = n[0] / d[0]
    c1 = (n[1] - c0 * d[1]) / d[0]
    c2 = (n[2] - c0 * d[2] - c1 * d[1]) / d[0]
    g1, g2 = c1 / c0, c2 / c0
    a1 = -g1
    a2 = a1 * a1 - g2
    if not (a1 >= 0 and a2 > 0):
        raise ParameterError("linear model", model,
                             "a model whose low-frequency response lags like a stable 2nd-order "
                             f"structure (got b/k = {a1:.3g} s, m/k = {a2:.3g} s^2)")
    k = mass / a2
    return {"mass": float(mass), "stiffness": float(k), "damping": float(a1 * k)}


def simulate_bouc_wen_model(model: BoucWenModel, u: np.ndarray, *, sample_time: float,
                            u0: float | None = None, h0: float | None = None) -> np.ndarray:
    """Simulate a Bouc-Wen structure model: the output y = x + offset for a voltage.

    Parameters
    ----------
    model : BoucWenModel
        The model (SI units).
    u : array_like
        Voltage, V, held over each sample.
    sample_time : float
        s.
    u0 : float, optional
        Voltage at which the structure rests before the first sample, V (default ``u[0]``).
    h0 : float, optional
        Bouc-Wen state there, m (default ``model.rest_state``).

    Returns
    -------
    ndarray
        Output y, m, one sample per sample of ``u``.
    """
    from ..hysteresis import bouc_wen_structure_response

    x, _ = bouc_wen_structure_response(u, model.hysteresis, mass=model.mass,
                                       stiffness=model.stiffness, damping=model.damping,
                                       sample_time=sample_time, u0=u0,
                                       h0=model.rest_state if h0 is None else float(h0),
                                       play=model.play)
    return x + model.offset


def identify_bouc_wen(
    record: Record | None = None,
    *,
    u: np.ndarray | None = None,
    y: np.ndarray | None = None,
    sample_time: float | None = None,
    mass: float = TABLE_3_1["mass"],
    stiffness: float = TABLE_3_1["stiffness"],
    damping: float = TABLE_3_1["damping"],
    n: float = 1.0,
    d: float | None = None,
    offset: float | None = None,
    bounds: tuple[float, float] | dict[str, tuple[float, float]] = (-2.0, 2.0),
    population: int = 200,
    generations: int = 20,
    crossover: float = 0.8,
    seed: int = 0,
    refine: bool = True,
    initial_state: str = "fit",
    play: float | str = 0.0,
    play_bounds: tuple[float, float] | None = None,
    source: str = "",
    progress: Callable[[int, int], None] | None = None,
) -> BoucWenIdentification:
    """Identify the Bouc-Wen model of Eq. (3.2)-(3.3) from a record (a triangle test).

    Parameters
    ----------
    record : Record, optional
        ``t``, ``u`` (V), ``y`` (m); or give ``u``, ``y`` and ``sample_time``.
    u, y : array_like, optional
        Voltage (V) and displacement (m) samples, without ``record``.
    sample_time : float, optional
        s, without ``record``.
    mass, stiffness, damping : float
        Structure, kg, N/m, N s/m (default Table 3.1; see
        :func:`structure_from_transfer_function` to take them from a linear model).
    n : float
        Bouc-Wen exponent, >= 1 (thesis: 1).
    d : float, optional
        Fix the voltage-to-displacement coefficient, m/V (default: fitted).
    offset : float, optional
        Fix the output offset, m (default: fitted).
    bounds : (low, high) or dict
        Search range of alpha, beta, gamma (Eq. 3.6: [-2, 2] each; beta and gamma in 1/V for
        n = 1), or a dict with keys "alpha", "beta", "gamma".
    population, generations : int
        GA size (thesis: 200 and 20); the GA evaluates ``population * generations`` models.
    crossover : float
        Crossover probability (thesis: crossover fraction 0.8).
    seed : int
        Seeds the GA: same seed, same parameters.
    refine : bool
        Polish the GA's best inside the bounds (L-BFGS-B with a batched gradient, then a
        short Nelder-Mead).
    initial_state : {"fit", "exercised", "virgin"}
        State of the actuator at the first sample: ``"fit"`` (default) estimates it with the
        parameters, as a fourth GA variable ``c`` in [-1, 1] with ``h0 = c h_sat`` (any state a
        history can leave: at rest, mid-range, after cycling); ``"exercised"`` is cycled over
        the record's voltage range and back to its lowest voltage, where a user zeroes the
        sensor, then brought to the first voltage; ``"virgin"`` is h = 0.
    play : float or "fit"
        Half-width of a play (backlash) operator ahead of the Bouc-Wen state, V
        (:func:`~piezostage.hysteresis.play`; its output starts at the first voltage): 0
        (default) is the thesis's plain operator; a number fixes it; ``"fit"`` makes it a GA
        variable in ``play_bounds`` (the last one), fitted with the shape parameters.
    play_bounds : (low, high), optional
        Search range of the fitted play, V (default :data:`PLAY_BOUNDS`, 0 to 5 V, the upper
        end at most 5 % of the record's voltage span).
    source : str
        Provenance text stored on the model.
    progress : callable, optional
        ``progress(generation, generations)``.

    Returns
    -------
    BoucWenIdentification
    """
    u, y, sample_time = record_arrays(record, u, y, sample_time, min_samples=MIN_SAMPLES)
    du = np.diff(u)
    if not (np.any(du > 0) and np.any(du < 0)):
        raise ParameterError("data", "an input that never rises and falls",
                             "a record whose voltage rises and falls (a triangle test)")
    if np.ptp(y) == 0:
        raise ParameterError("data", "a constant output y", "a measured response")
    if not (math.isfinite(n) and n >= 1):
        raise ParameterError("n", n, ">= 1")
    if d is not None:
        check_positive("d", d, unit="m/V")
    if offset is not None:
        check_finite("offset", offset, unit="m")
    population = check_integer("population", population, low=4, high=100_000)
    generations = check_integer("generations", generations, low=1, high=10_000)
    check_range("crossover", crossover, 0.0, 1.0)
    seed = check_integer("seed", seed, low=0)
    names = ("alpha", "beta", "gamma")
    if isinstance(bounds, dict):
        lims = [bounds.get(k, (-2.0, 2.0)) for k in names]
    else:
        lims = [tuple(bounds)] * 3
    lo = np.array([float(a) for a, _ in lims])
    hi = np.array([float(b) for _, b in lims])
    for k, a, b in zip(names, lo, hi, strict=True):
        if not (np.isfinite(a) and np.isfinite(b) and b > a):
            raise ParameterError(f"bounds[{k}]", (a, b), "finite (low, high) with high > low")
    ab = structure_matrices(mass, stiffness, damping, sample_time)
    # with n != 1 and d fixed, the GA's beta, gamma refer to w = h / d; convert at the end
    check_choice("initial_state", initial_state, INITIAL_STATES)
    exercised = initial_state == "exercised"
    mode = {"virgin": 0, "exercised": 1, "fit": 2}[initial_state]
    if mode == 2:  # the initial state's fraction of saturation, c in [-1, 1]
        lo, hi = np.append(lo, -1.0), np.append(hi, 1.0)
    if play_bounds is not None and not isinstance(play, str):
        raise ParameterError("play_bounds", tuple(play_bounds),
                             f'None with a fixed play ({play!r} V): a search range is for play="fit"')
    if play_bounds is None:
        play_bounds = (PLAY_BOUNDS[0], min(PLAY_BOUNDS[1], _PLAY_SPAN_FRACTION * float(np.ptp(u))))
    if isinstance(play, str):
        check_choice("play", play, ("fit",))
        p_lo, p_hi = (float(v) for v in play_bounds)
        if not (math.isfinite(p_lo) and math.isfinite(p_hi) and 0.0 <= p_lo < p_hi):
            raise ParameterError("play_bounds", tuple(play_bounds),
                                 "finite (low, high) with 0 <= low < high", unit="V")
        rcol, r_fixed = lo.size, 0.0
        lo, hi = np.append(lo, p_lo), np.append(hi, p_hi)
    else:
        rcol, r_fixed = -1, check_range("play", play, 0.0, 0.5 * float(np.ptp(u)), unit="V")
    obj = _Objective(u, y, n, ab, None if d is None else float(d), mode, rcol=rcol,
                     r_fixed=r_fixed)

    history: list[float] = []

    def record(algorithm) -> None:
        history.append(float(algorithm.opt[0].F[0]))
        if progress is not None:
            progress(len(history), generations)

    t0 = time.perf_counter()
    res = run_ga(obj, lower=lo, upper=hi, population=population, generations=generations,
                 crossover=crossover, seed=seed, on_generation=record)
    ga_best = np.asarray(res.X, dtype=float).ravel()
    best = ga_best
    if rcol >= 0:
        best = _play_profile(obj, ga_best, lo, hi, refine=refine)
    elif refine:
        best = _refine(obj, ga_best, lo, hi)
    f_best, d_best, mean_s = obj.stats(best)
    wall = time.perf_counter() - t0
    if f_best[0] >= _PENALTY:
        raise ParameterError("data", "a record no model in the bounds fits",
                             "a triangle test of a hysteretic stage (check u [V] and y [m])")
    d_fit = float(d_best[0])
    off = offset if offset is not None else float(obj.ymean - d_fit * mean_s[0])
    alpha, beta_w, gamma_w = (float(v) for v in best[:3])
    scale = d_fit ** (1.0 - n)  # beta of h = d w from beta of w (1 for n = 1)
    model = BoucWenModel(mass=float(mass), stiffness=float(stiffness), damping=float(damping),
                         d=d_fit, alpha=alpha, beta=beta_w * scale, gamma=gamma_w * scale,
                         n=float(n), offset=float(off), vaf_percent=float("nan"), source=source,
                         initial_state=initial_state, rest_voltage=float(u[0]),
                         play=float(best[rcol]) if rcol >= 0 else float(r_fixed))
    if mode == 2:
        bg = beta_w + gamma_w
        w_sat = (alpha / bg) ** (1.0 / n) if bg > 0 and alpha > 0 else 0.0
        model = model.replace(rest_state=d_fit * float(best[3]) * w_sat)
    if exercised:
        bw = model.hysteresis
        lo_u, hi_u, u0 = float(u.min()), float(u.max()), float(u[0])
        h_rest = exercised_state(bw, u_min=lo_u, u_max=hi_u, play=model.play)
        h_u0 = float(bouc_wen_response(np.array([u0]), bw, h0=h_rest, u0=lo_u,
                                       play=model.play)[1][0])
        model = model.replace(rest_state=h_u0)
    y_model = simulate_bouc_wen_model(model, u, sample_time=sample_time)
    v = vaf(y, y_model)
    model = model.replace(vaf_percent=v)
    return BoucWenIdentification(
        model=model, vaf_percent=v, objective=100.0 - v, history=np.asarray(history),
        ga_best=ga_best, evaluations=obj.evaluations, wall_time=wall, y_model=y_model,
        physical_problems=model.hysteresis.physical_problems(),
        settings={"bounds": {k: [float(a), float(b)] for k, a, b in zip(
                      names, lo[:3], hi[:3], strict=True)},
                  "population": population, "generations": generations,
                  "crossover": crossover, "seed": seed, "refine": refine,
                  "fixed_d": d, "fixed_offset": offset, "initial_state": initial_state,
                  "play": play if isinstance(play, str) else float(r_fixed),
                  "play_bounds": [float(v) for v in play_bounds]})

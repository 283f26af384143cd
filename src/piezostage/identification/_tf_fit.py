"""Continuous-time transfer-function fitting to an FRF (thesis 3.2, Fig. 3.5, 3.6, Eq. 3.1).

The thesis fitted 2nd, 3rd and 4th order models with MATLAB ``pem`` and a frequency weighting
that stresses the resonance (Fig. 3.5), and chose the 3rd order, Eq. (3.1). Here, for a model
with ``n`` poles and ``m`` zeros::

    G(s) = K prod_i q_i(s) / prod_j p_j(s)        (real first/second-order sections)

1. Sanathanan-Koerner iterations (linear least squares of ``W (N - H D) / D_prev``, up to 30
   passes) on a frequency axis scaled by the band's geometric-mean frequency ``w0``, which
   keeps the powers of s near 1 and makes the fit independent of the time unit;
2. nonlinear least squares (``scipy.optimize.least_squares``, trust-region reflective) on the
   weighted complex error ``W (G(j w) - H)``, over the coefficients of the sections. Stable
   poles and minimum-phase zeros are bounds (a section s^2 + c1 s + c0 or s + c0 has its roots
   in Re s < 0 exactly when its coefficients are positive), and a fixed DC gain removes K.

The weighted fit percentage is ``100 (1 - ||W (H - G)|| / ||W H||)``. A delay ``tau`` and,
optionally, a constant phase ``theta`` (the first harmonic of a rate-independent hysteresis is
a frequency-independent complex gain) multiply the model: ``H ~ exp(j theta - j w tau) G(j w)``.
The delay is known (default: the half sample of a zero-order-hold DAQ) or estimated
(``delay="auto"``: an outer 1-D search over tau, a grid of whole samples then a bounded
scalar refinement, around the inner fit of the rational part). Neither is dropped: the returned
model carries ``delay`` (the plant's pure delay beyond the ZOH's half sample, s) and
``phase_lag`` (``-theta``, rad) as attributes, which the model file stores.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import control as ct
import numpy as np
import scipy.optimize

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_finite, check_integer, check_positive
from ._frf import FrequencyResponse

__all__ = [
    "TransferFunctionFit",
    "fit_orders",
    "fit_transfer_function",
    "frequency_weighting",
    "select_order",
]

MAX_ORDER = 8
_SK_ITER = 30
_EPS = 1e-9  # lower bound of a constrained section coefficient (scaled axis)


@frozen
class TransferFunctionFit:
    """A fitted continuous-time model and its figures.

    Attributes
    ----------
    model : control.TransferFunction
        u -> y (m/V for a stage), descending powers of s, without the delay (the figures are
        this object's fields; :attr:`plant` gives them with the model as one result).
    order, n_zeros : int
        Number of poles and zeros.
    fit_percent : float
        Weighted fit, percent (100 is perfect).
    poles, zeros : ndarray of complex
        rad/s.
    natural_frequencies, damping_ratios : ndarray
        |p| (rad/s) and -Re(p)/|p| of each pole, in the order of ``poles``.
    zero_frequencies, zero_damping_ratios : ndarray
        The same for the zeros.
    dc_gain : float
        G(0), output unit per input unit.
    phase_offset : float
        Fitted constant phase, rad (0 unless requested).
    delay : float
        Total delay of the fit, s (known or estimated; includes the ZOH's half sample).
    plant_delay : float
        The plant's pure delay beyond the ZOH's half sample, s (``plant.delay``).
    delay_estimated : bool
        True when ``delay="auto"`` estimated it.
    source : str
        Where the data came from (reported, stored in a model file).
    """

    model: ct.TransferFunction
    order: int
    n_zeros: int
    fit_percent: float
    poles: np.ndarray
    zeros: np.ndarray
    natural_frequencies: np.ndarray
    damping_ratios: np.ndarray
    zero_frequencies: np.ndarray
    zero_damping_ratios: np.ndarray
    dc_gain: float
    phase_offset: float
    delay: float
    plant_delay: float = 0.0
    delay_estimated: bool = False
    source: str = ""

    @property
    def num(self) -> np.ndarray:
        """Numerator coefficients, descending powers of s (SI: m/V s^k)."""
        return self.plant.num

    @property
    def den(self) -> np.ndarray:
        """Denominator coefficients, descending powers of s."""
        return self.plant.den

    @property
    def plant(self):
        """The fitted model with its figures of merit.

        A :class:`~piezostage.identification.PlantModel` (transfer function, fit, delay, phase
        lag): what the control design takes.
        """
        from ._plant_model import PlantModel

        return PlantModel(tf=self.model, fit_percent=self.fit_percent, source=self.source,
                          delay=self.plant_delay, phase_lag=-self.phase_offset)

    def to_dict(self) -> dict:
        """Return a JSON-ready summary.

        Returns
        -------
        dict
            The figures, SI units (rad/s, s, rad); complex roots as ``[re, im]`` pairs.
        """
        return {
            "order": self.order, "n_zeros": self.n_zeros,
            "num": self.num.tolist(), "den": self.den.tolist(),
            "fit_percent": self.fit_percent,
            "poles": [[p.real, p.imag] for p in self.poles],
            "zeros": [[z.real, z.imag] for z in self.zeros],
            "natural_frequencies": self.natural_frequencies.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "dc_gain": self.dc_gain, "phase_offset": self.phase_offset, "delay": self.delay,
            "plant_delay": self.plant_delay, "delay_estimated": self.delay_estimated,
            "phase_lag": -self.phase_offset,
        }


# -- frequency weighting -------------------------------------------------------------------

def _smooth_magnitude(f: np.ndarray, mag: np.ndarray) -> np.ndarray:
    """Median of |H| in 1/24-decade bins, interpolated in log-log (noise-robust |H|)."""
    lf = np.log10(f)
    nb = max(1, int(np.ceil((lf.max() - lf.min()) * 24)))
    edges = np.linspace(lf.min(), lf.max() + 1e-12, nb + 1)
    idx = np.clip(np.digitize(lf, edges) - 1, 0, nb - 1)
    centers, meds = [], []
    for b in range(nb):
        sel = idx == b
        if sel.any():
            centers.append(np.median(lf[sel]))
            meds.append(np.median(mag[sel]))
    if len(centers) == 1:
        return np.full_like(mag, meds[0])
    return 10 ** np.interp(lf, centers, np.log10(np.maximum(meds, 1e-300)))


def _density(f: np.ndarray) -> np.ndarray:
    """Return the sqrt of each point's share of log-frequency (equal weight per decade)."""
    lf = np.log(f)
    if f.size < 3:
        return np.ones_like(f)
    g = np.gradient(lf)
    g = np.maximum(g, 1e-12)
    return np.sqrt(g / g.mean())


def frequency_weighting(
    frf: FrequencyResponse,
    kind: str = "resonance",
    *,
    resonance: float | None = None,
    emphasis: float = 10.0,
) -> np.ndarray:
    """Compute the weights W(f) of the complex error.

    Parameters
    ----------
    frf : FrequencyResponse
        The response to fit (frequency in Hz).
    kind : {"resonance", "relative", "uniform"}
        ``"uniform"``: W = 1 (absolute error, dominated by the largest |H|).
        ``"relative"``: W = 1 / |H|_smooth times a log-density factor, i.e. equal weight to
        every decade and to the relative error (a Bode-plot fit).
        ``"resonance"`` (default, like Fig. 3.5): ``"relative"`` times
        ``1 + (emphasis - 1) exp(-log2(f / f_r)^2 / 2)``, a one-octave bump around the
        resonance ``f_r`` (the peak of |H|_smooth above the lowest tenth of the band, or
        ``resonance``).
    resonance : float, optional
        f_r in Hz.
    emphasis : float
        Peak weight ratio of the bump.

    Returns
    -------
    ndarray
        One weight per frequency of ``frf``, in the inverse unit of the response (V/m), or 1
        for ``"uniform"``.
    """
    f = frf.frequency
    if kind == "uniform":
        return np.ones_like(f)
    if kind not in ("relative", "resonance"):
        raise ParameterError("weighting", kind, "one of: resonance, relative, uniform")
    mag = _smooth_magnitude(f, np.abs(frf.response))
    w = _density(f) / np.maximum(mag, 1e-300)
    if kind == "relative":
        return w
    check_positive("emphasis", emphasis)
    if resonance is None:
        start = np.quantile(np.log10(f), 0.1)
        sel = np.log10(f) >= start
        fr = float(f[sel][np.argmax(mag[sel])])
    else:
        fr = check_positive("resonance", resonance, unit="Hz")
    return w * (1.0 + (emphasis - 1.0) * np.exp(-0.5 * np.log2(f / fr) ** 2))


# -- polynomial sections ---------------------------------------------------------------------

def _sections_from_roots(roots: np.ndarray) -> list[np.ndarray]:
    """Real monic sections (coefficients, descending) whose product has these roots."""
    roots = np.asarray(roots, dtype=complex)
    cplx = sorted([r for r in roots if r.imag > 1e-12 * max(1.0, abs(r))], key=abs)
    real = sorted([r.real for r in roots if abs(r.imag) <= 1e-12 * max(1.0, abs(r))], key=abs)
    secs = [np.array([1.0, -2.0 * r.real, abs(r) ** 2]) for r in cplx]
    while len(real) >= 2:
        a, b = real.pop(0), real.pop(0)
        secs.append(np.array([1.0, -(a + b), a * b]))
    if real:
        secs.append(np.array([1.0, -real[0]]))
    return secs


def _layout(count: int) -> list[int]:
    """Section sizes: quadratics, then one first-order section if ``count`` is odd."""
    return [2] * (count // 2) + ([1] if count % 2 else [])


def _coeffs_for_layout(roots: np.ndarray, count: int) -> np.ndarray:
    """Parameter vector (c1, c0 per quadratic; c0 per linear) matching ``_layout(count)``."""
    secs = _sections_from_roots(roots)
    quads = [s for s in secs if s.size == 3]
    lins = [s for s in secs if s.size == 2]
    out = []
    want = _layout(count)
    # a leftover linear section exists only for odd counts; pair extra linears into a quadratic
    while len(lins) > want.count(1):
        a, b = lins.pop(), lins.pop()
        quads.append(np.polymul(a, b))
    for size in want:
        if size == 2:
            out.extend(quads.pop(0)[1:])
        else:
            out.append(lins.pop(0)[1])
    return np.asarray(out, dtype=float)


def _poly_from_coeffs(c: np.ndarray, count: int) -> np.ndarray:
    p = np.array([1.0])
    i = 0
    for size in _layout(count):
        if size == 2:
            p = np.polymul(p, [1.0, c[i], c[i + 1]])
            i += 2
        else:
            p = np.polymul(p, [1.0, c[i]])
            i += 1
    return p


def _eval_sections(c: np.ndarray, count: int, s: np.ndarray) -> np.ndarray:
    v = np.ones_like(s)
    i = 0
    for size in _layout(count):
        if size == 2:
            v = v * (s * s + c[i] * s + c[i + 1])
            i += 2
        else:
            v = v * (s + c[i])
            i += 1
    return v


# -- fitting ---------------------------------------------------------------------------------

def _sk(s: np.ndarray, H: np.ndarray, W: np.ndarray, n: int, m: int) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Sanathanan-Koerner: num (m+1) and monic den (n+1) coefficients, descending."""
    dprev = np.ones_like(s)
    num = den = None
    Vn = np.vander(s, m + 1)  # s^m .. 1
    Vd = np.vander(s, n + 1)[:, 1:]  # s^(n-1) .. 1
    rhs_base = H * s ** n
    for _ in range(_SK_ITER):
        w = W / np.abs(dprev)
        A = np.hstack([Vn, -H[:, None] * Vd]) * w[:, None]
        b = rhs_base * w
        Ar = np.vstack([A.real, A.imag])
        br = np.concatenate([b.real, b.imag])
        scale = np.linalg.norm(Ar, axis=0)
        scale[scale == 0] = 1.0
        x, *_ = np.linalg.lstsq(Ar / scale, br, rcond=None)
        x /= scale
        new_num, new_den = x[: m + 1], np.concatenate([[1.0], x[m + 1:]])
        d_new = np.polyval(new_den, s)
        if den is not None and np.allclose(new_den, den, rtol=1e-10, atol=1e-12):
            num, den = new_num, new_den
            break
        num, den, dprev = new_num, new_den, d_new
        if not np.all(np.isfinite(dprev)) or np.any(dprev == 0):
            break
    return num, den


def _reflect(roots: np.ndarray) -> np.ndarray:
    """Mirror roots in Re s >= 0 into the left half plane (keeps |G| on the axis)."""
    r = np.asarray(roots, dtype=complex).copy()
    bad = r.real >= 0
    r[bad] = -np.abs(r[bad].real) - 1e-6 * np.maximum(np.abs(r[bad]), 1.0) + 1j * r[bad].imag
    return r


def _spread_start(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Return a second start: poles and zeros spread over the (scaled) band, damping 0.3."""
    def roots(k, lo, hi):
        out = []
        for i, w in enumerate(np.geomspace(lo, hi, max(1, (k + 1) // 2))):
            if 2 * (i + 1) <= k:
                out += [w * (-0.3 + 1j * np.sqrt(1 - 0.09)), w * (-0.3 - 1j * np.sqrt(1 - 0.09))]
            else:
                out.append(-w)
        return np.asarray(out[:k], dtype=complex)
    return roots(n, 0.3, 3.0), roots(m, 0.5, 5.0)


def _condense(f: np.ndarray, H: np.ndarray, W: np.ndarray, max_points: int) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """Average runs of neighbouring points into at most ``max_points`` log-spaced groups.

    A full-point FFT of a long record has tens of thousands of lines; a low-order model needs
    far fewer, and averaging the lines of a group also averages their noise. Each group keeps
    the sum of its squared weights, so the cost function's balance between bands is unchanged.
    """
    if f.size <= max_points:
        return f, H, W
    lf = np.log(f)
    edges = np.linspace(lf[0], lf[-1] + 1e-12, max_points + 1)
    idx = np.clip(np.searchsorted(edges, lf, side="right") - 1, 0, max_points - 1)
    w2 = W ** 2
    cnt = np.bincount(idx, minlength=max_points)
    sw2 = np.bincount(idx, weights=w2, minlength=max_points)
    keep = cnt > 0
    safe = np.where(sw2 > 0, sw2, 1.0)
    hr = np.bincount(idx, weights=w2 * H.real, minlength=max_points) / safe
    hi = np.bincount(idx, weights=w2 * H.imag, minlength=max_points) / safe
    lfm = np.bincount(idx, weights=lf, minlength=max_points) / np.maximum(cnt, 1)
    keep &= sw2 > 0
    return np.exp(lfm[keep]), (hr + 1j * hi)[keep], np.sqrt(sw2[keep])


def _solve(resid, jac, x0, lb, ub, max_nfev):
    return scipy.optimize.least_squares(resid, x0, jac=jac, bounds=(lb, ub), method="trf",
                                        x_scale="jac", xtol=1e-10, ftol=1e-12, gtol=1e-10,
                                        max_nfev=max_nfev)


def fit_transfer_function(
    frf: FrequencyResponse,
    order: int,
    *,
    n_zeros: int | None = None,
    weighting: str | np.ndarray | Callable[[np.ndarray], np.ndarray] = "resonance",
    stable: bool = True,
    min_phase: bool = False,
    dc_gain: float | None = None,
    fit_phase_offset: bool = False,
    delay: float | str | None = None,
    max_delay: float | None = None,
    zoh: bool | None = None,
    resonance: float | None = None,
    max_points: int = 1500,
    source: str = "",
) -> TransferFunctionFit:
    """Fit a continuous-time model with ``order`` poles and ``n_zeros`` zeros to an FRF.

    Parameters
    ----------
    frf : FrequencyResponse
        Measured response (frequency in Hz).
    order : int
        Number of poles, 1 to 8.
    n_zeros : int, optional
        Number of zeros, 0 to ``order``; default ``order - 1`` (Eq. 3.1: 3 poles, 2 zeros).
    weighting : str, array or callable
        ``"resonance"`` (default), ``"relative"``, ``"uniform"`` (see
        :func:`frequency_weighting`), an array of weights, one per frequency, or a function
        of the frequency in Hz.
    stable : bool
        Keep every pole in Re s < 0.
    min_phase : bool
        Keep every zero in Re s < 0.
    dc_gain : float, optional
        Fix G(0) (output unit per input unit).
    fit_phase_offset : bool
        Also fit a constant phase (off by default; when on, it is reported as
        ``phase_offset`` and stored on the model as ``phase_lag``, never silently dropped). A
        rate-independent hysteresis (Bouc-Wen) in series with the dynamics adds a
        frequency-independent phase lag to a chirp FRF (about 9 degrees on the virtual stage)
        that no rational model can represent; without this term the fit bends the poles to
        imitate it. On a linear plant it fits ~0.
    delay : float, "auto" or None
        Delay of the plant during the fit, s. Default: half the FRF's sample time, the delay
        of a zero-order-hold DAQ (the FRF of sampled data is that of the ZOH-discretised
        plant, ~ G(j w) exp(-j w Ts / 2)); 0 for an FRF without a sample time (a file).
        ``"auto"`` estimates it (>= that default). The model's ``delay`` attribute is what
        exceeds the ZOH's half sample.
    max_delay : float, optional
        Largest delay ``"auto"`` searches, s (default 10 samples, or half a period of the
        highest frequency for an FRF without a sample time).
    zoh : bool, optional
        Whether the record's input is a zero-order-hold command (its half sample is then part
        of the default delay and not of the model's ``delay``). Default: True when the FRF has
        a sample time. False for a measured input (e.g. a drive's measured current).
    resonance : float, optional
        Centre of the resonance weighting, Hz.
    max_points : int
        Larger FRFs are averaged over neighbouring lines into this many log-spaced groups for
        the fit (the fit percentage is computed on every line).
    source : str
        Provenance text stored on the model.

    Returns
    -------
    TransferFunctionFit
        The model and its figures.

    Examples
    --------
    The FRF of a chirp through a known second-order plant (300 Hz, damping 0.05, 1.2 um/V,
    ZOH at 10 kHz) gives its natural frequency and DC gain back; the damping comes out
    slightly high (the H1 estimate's finite resolution widens the peak):

    >>> import control as ct
    >>> import numpy as np
    >>> from piezostage import signals
    >>> from piezostage.identification import estimate_frf, fit_transfer_function
    >>> ts, fn, zeta, k = 1e-4, 300.0, 0.05, 1.2e-6
    >>> wn = 2 * np.pi * fn
    >>> plant = ct.c2d(ct.tf([k * wn**2], [1.0, 2 * zeta * wn, wn**2]), ts)
    >>> u = signals.log_chirp(f0=10.0, f1=1000.0, duration=20.0, amplitude=1.0, offset=0.0,
    ...                       sample_time=ts).values
    >>> frf = estimate_frf(u=u, y=ct.forced_response(plant, U=u).y[0], sample_time=ts,
    ...                    f_min=20.0, f_max=800.0)
    >>> fit = fit_transfer_function(frf, 2, n_zeros=0)
    >>> round(float(fit.natural_frequencies[0]) / (2 * np.pi)), round(fit.dc_gain / k, 3)
    (300, 1.0)
    >>> bool(0.05 <= fit.damping_ratios[0] < 0.055)
    True
    """
    has_ts = bool(np.isfinite(frf.sample_time))
    zoh = 0.5 * frf.sample_time if (has_ts if zoh is None else bool(zoh) and has_ts) else 0.0
    kw = dict(n_zeros=n_zeros, weighting=weighting, stable=stable, min_phase=min_phase,
              dc_gain=dc_gain, fit_phase_offset=fit_phase_offset, resonance=resonance,
              max_points=max_points, source=source)
    if isinstance(delay, str):
        if delay != "auto":
            raise ParameterError("delay", delay, "a delay in s >= 0 or 'auto'")
        f_top = float(np.max(frf.frequency)) if len(frf) else 1.0
        unit = frf.sample_time if np.isfinite(frf.sample_time) else 0.05 / f_top
        top = (10.0 * frf.sample_time if np.isfinite(frf.sample_time) else 0.5 / f_top) \
            if max_delay is None else check_positive("max_delay", max_delay, unit="s")
        cache: dict[float, TransferFunctionFit] = {}

        def cost(extra: float) -> float:
            key = round(float(extra) / unit, 9)
            if key not in cache:
                cache[key] = _fit_fixed(frf, order, delay=zoh + float(extra), zoh=zoh, **kw)
            return -cache[key].fit_percent

        grid = np.arange(0.0, top + 1e-12 * unit, unit)
        vals = [cost(x) for x in grid]
        k = int(np.argmin(vals))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        if hi > lo:
            sol = scipy.optimize.minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                                                 options={"xatol": 1e-2 * unit})
            best = float(sol.x) if sol.fun <= vals[k] else float(grid[k])
        else:
            best = float(grid[k])
        cost(best)
        fit = cache[round(best / unit, 9)]
        return dataclasses.replace(fit, delay_estimated=True)
    return _fit_fixed(frf, order, delay=delay, zoh=zoh, **kw)


def _fit_fixed(frf, order, *, n_zeros, weighting, stable, min_phase, dc_gain,
               fit_phase_offset, delay, zoh, resonance, max_points, source):
    order = check_integer("order", order, low=1, high=MAX_ORDER)
    m = order - 1 if n_zeros is None else check_integer("n_zeros", n_zeros, low=0, high=order)
    if delay is None:
        delay = zoh
    delay = check_positive("delay", delay, unit="s", allow_zero=True)
    f = np.asarray(frf.frequency, dtype=float)
    H = np.asarray(frf.response, dtype=complex)
    if f.size < 2 * (order + m + 2):
        raise ParameterError("frf", f"{f.size} frequency points",
                             f">= {2 * (order + m + 2)} points for {order} poles and {m} zeros")
    if np.any(f <= 0) or not np.all(np.isfinite(H)):
        raise ParameterError("frf", "points at f <= 0 or non-finite", "f > 0 and finite values")
    if isinstance(weighting, str):
        W = frequency_weighting(frf, weighting, resonance=resonance)
    elif callable(weighting):
        W = np.asarray(weighting(f), dtype=float)
    else:
        W = np.asarray(weighting, dtype=float)
    if W.shape != f.shape or np.any(W < 0) or not np.all(np.isfinite(W)) or not W.any():
        raise ParameterError("weighting", f"weights of shape {W.shape}",
                             f"{f.size} finite, non-negative weights, not all zero")
    if dc_gain is not None:
        dc_gain = check_finite("dc_gain", dc_gain)
        if dc_gain == 0:
            raise ParameterError("dc_gain", dc_gain, "a non-zero gain")

    f_all, H_all, W_all = f, H, W
    f, H, W = _condense(f, H, W, max_points)
    w = 2.0 * np.pi * f
    w0 = float(np.exp(np.mean(np.log(w))))
    s = 1j * w / w0
    hscale = float(np.sqrt(np.sum((W * np.abs(H)) ** 2) / np.sum(W ** 2)))
    Hn = H / hscale
    Hfit = Hn * np.exp(1j * w * delay)  # remove the known delay from the data
    Wn = W / np.sqrt(np.mean(W ** 2))

    n_den = 2 * (order // 2) + order % 2
    n_num = 2 * (m // 2) + m % 2
    k_lo = np.full(n_den, _EPS if stable else -np.inf)
    z_lo = np.full(n_num, _EPS if min_phase else -np.inf)

    def unpack(x):
        cd, cn = x[:n_den], x[n_den:n_den + n_num]
        rest = x[n_den + n_num:]
        if dc_gain is None:
            k, rest = rest[0], rest[1:]
        else:
            k = dc_gain / hscale * _eval_sections(cd, order, np.zeros(1))[0].real / \
                _eval_sections(cn, m, np.zeros(1))[0].real
        theta = rest[0] if fit_phase_offset else 0.0
        return cd, cn, k, theta

    def model(x):
        cd, cn, k, theta = unpack(x)
        return k * _eval_sections(cn, m, s) / _eval_sections(cd, order, s) * np.exp(1j * theta)

    def resid(x):
        e = Wn * (model(x) - Hfit)
        return np.concatenate([e.real, e.imag])

    def jac(x):
        # d G / d c = G * d(section)/dc / section (numerator), minus that for the denominator
        cd, cn, k, _ = unpack(x)
        G = model(x)
        cols = []
        for c, count, sign in ((cd, order, -1.0), (cn, m, 1.0)):
            i = 0
            for size in _layout(count):
                if size == 2:
                    q = s * s + c[i] * s + c[i + 1]
                    cols += [sign * G * s / q, sign * G / q]
                    i += 2
                else:
                    cols.append(sign * G / (s + c[i]))
                    i += 1
        J = np.array(cols).T if cols else np.zeros((s.size, 0), dtype=complex)
        if dc_gain is None:
            J = np.hstack([J, (G / k)[:, None]])
        else:
            # K = K0 * prod(den sections at 0) / prod(num sections at 0): d log K / d c0
            extra = []
            for c, count, sign in ((cd, order, 1.0), (cn, m, -1.0)):
                i = 0
                for size in _layout(count):
                    if size == 2:
                        extra += [0.0, sign / c[i + 1]]
                        i += 2
                    else:
                        extra.append(sign / c[i])
                        i += 1
            J = J + G[:, None] * np.asarray(extra)[None, :]
        if fit_phase_offset:
            J = np.hstack([J, (1j * G)[:, None]])
        J = J * Wn[:, None]
        return np.vstack([J.real, J.imag])

    starts = []
    num_sk, den_sk = _sk(s, Hfit, Wn, order, m)
    if num_sk is not None and np.all(np.isfinite(den_sk)) and np.all(np.isfinite(num_sk)) \
            and num_sk[np.nonzero(num_sk)[0][0] if np.any(num_sk) else 0] != 0:
        p = np.roots(den_sk)
        lead = np.nonzero(np.abs(num_sk) > 0)[0]
        z = np.roots(num_sk[lead[0]:]) if lead.size else np.array([])
        if z.size == m and p.size == order:
            starts.append((p, z))
    starts.append(_spread_start(order, m))

    best = None
    for p, z in starts:
        if stable:
            p = _reflect(p)
        if min_phase:
            z = _reflect(z)
        cd = _coeffs_for_layout(p, order)
        cn = _coeffs_for_layout(z, m)
        cd = np.maximum(cd, k_lo + 1e-6 * np.isfinite(k_lo))
        cn = np.maximum(cn, z_lo + 1e-6 * np.isfinite(z_lo))
        x0 = [cd, cn]
        lo = [k_lo, z_lo]
        if dc_gain is None:
            g_shape = _eval_sections(cn, m, s) / _eval_sections(cd, order, s)
            k0 = np.vdot(Wn * g_shape, Wn * Hfit).real / max(np.vdot(Wn * g_shape,
                                                                       Wn * g_shape).real, 1e-300)
            x0.append([k0])
            lo.append([-np.inf])
        if fit_phase_offset:
            x0.append([0.0])
            lo.append([-np.pi])
        x0 = np.concatenate(x0)
        lb = np.concatenate(lo)
        ub = np.full_like(lb, np.inf)
        if fit_phase_offset:
            ub[-1] = np.pi
        if not np.all(np.isfinite(resid(x0))):
            continue
        # the fallback start is only explored briefly and polished if it beats the first
        budget = 200 * x0.size if best is None else 15 * x0.size
        sol = _solve(resid, jac, x0, lb, ub, budget)
        if best is not None and sol.cost < best.cost and sol.status == 0:
            sol = _solve(resid, jac, sol.x, lb, ub, 200 * x0.size)
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        raise ParameterError("frf", "a response no start could fit", "a response with finite values")

    cd, cn, k, theta = unpack(best.x)
    # back to the physical axis: s_n = s / w0
    den_n = _poly_from_coeffs(cd, order)
    num_n = k * hscale * _poly_from_coeffs(cn, m)
    den = den_n * w0 ** -np.arange(order, -1, -1.0)
    num = num_n * w0 ** -np.arange(m, -1, -1.0)
    num, den = num / den[0], den / den[0]
    tf = ct.tf(num, den)
    # the fit percentage on every point of the FRF, not on the condensed one
    g_all = tf(2j * np.pi * f_all) * np.exp(1j * (theta - 2.0 * np.pi * f_all * delay))
    fit_percent = float(100.0 * (1.0 - np.linalg.norm(W_all * (g_all - H_all))
                                 / np.linalg.norm(W_all * H_all)))
    plant_delay = max(float(delay) - zoh, 0.0)
    poles = np.sort_complex(np.roots(den))
    zeros = np.sort_complex(np.roots(num)) if m > 0 else np.array([], dtype=complex)

    def freqs(r):
        wn = np.abs(r)
        zeta = np.where(wn > 0, -r.real / np.where(wn > 0, wn, 1.0), np.nan)  # NaN at s = 0
        return wn, zeta

    pw, pz = freqs(poles)
    zw, zz = freqs(zeros)
    return TransferFunctionFit(
        model=tf, order=order, n_zeros=m, fit_percent=fit_percent, poles=poles, zeros=zeros,
        natural_frequencies=pw, damping_ratios=pz, zero_frequencies=zw, zero_damping_ratios=zz,
        dc_gain=float(num[-1] / den[-1]), phase_offset=float(theta), delay=float(delay),
        plant_delay=plant_delay, source=source)


def fit_orders(
    frf: FrequencyResponse, orders: Sequence[int] = (2, 3, 4), **kwargs
) -> list[TransferFunctionFit]:
    """Run :func:`fit_transfer_function` for each order (same options), in the given order.

    Parameters
    ----------
    frf : FrequencyResponse
        The response to fit.
    orders : sequence of int
        Numbers of poles, each 1 to 8.
    **kwargs
        Options of :func:`fit_transfer_function` (``n_zeros`` left out: ``order - 1``).

    Returns
    -------
    list of TransferFunctionFit
        One per order.
    """
    if len(orders) == 0:
        raise ParameterError("orders", list(orders), "at least one order in [1, 8]")
    return [fit_transfer_function(frf, int(check_integer("orders", n, low=1, high=MAX_ORDER)),
                                  **kwargs) for n in orders]


def select_order(fits: Sequence[TransferFunctionFit], *, tolerance: float = 1.0) -> int:
    """Select the smallest order whose fit is within ``tolerance`` points of the best fit.

    Parameters
    ----------
    fits : sequence of TransferFunctionFit
        Fits of one FRF (e.g. from :func:`fit_orders`).
    tolerance : float, optional
        Percentage points of ``fit_percent``.

    Returns
    -------
    int
        The order.
    """
    best = max(f.fit_percent for f in fits)
    return min(f.order for f in fits if f.fit_percent >= best - tolerance)

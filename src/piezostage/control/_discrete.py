"""Discrete controller pieces at the loop's sample rate (thesis 3.6: Ts = 1e-4 s).

Polynomials here are in **ascending powers of z^-1** (``[b0, b1, ...]`` means
``b0 + b1 z^-1 + ...``), the form of the thesis's Eq. (3.9)-(3.12) and of
``scipy.signal.lfilter``.

- :func:`discretize_pi`: ``kp + ki / s`` by Tustin or zero-order hold (python-control ``c2d``
  gives the same coefficients; the tests compare).
- :func:`notch`: a second-order notch at a resonance, Tustin with pre-warping, as commercial
  piezo controllers offer (up to two).
- :func:`discrete_plant`: zero-order-hold model of a continuous plant (what a DAC sees).
- :func:`low_pass`: a first- or second-order (Butterworth) low-pass, Tustin with pre-warping,
  on the measurement the PI's proportional path sees (:class:`DiscretePI` ``p_filter``).
- :func:`closed_loop`: ``G_cl = C P / (1 + C P)``, optionally with the quasi-static feedforward
  path ``P / K0`` added (the loop the ZPETC filter precedes when Bouc-Wen feedforward is on),
  and with the proportional path's low-pass in the loop.
"""

from __future__ import annotations

import control as ct
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_positive, check_range

__all__ = [
    "P_FILTER_ORDERS",
    "DiscretePI",
    "LowPass",
    "Notch",
    "check_filter_order",
    "closed_loop",
    "discrete_plant",
    "discretize_pi",
    "loop_poles",
    "low_pass",
    "notch",
    "poly_add",
    "resonance_notches",
    "sensitivity",
]

_METHODS = ("tustin", "zoh")
#: orders of the proportional path's low-pass (:func:`low_pass`)
P_FILTER_ORDERS = (1, 2)


def check_filter_order(name: str, order) -> int:
    """Check a low-pass order (:data:`P_FILTER_ORDERS`).

    Parameters
    ----------
    name : str
        The parameter's name, for the error.
    order : int
        The value.

    Returns
    -------
    int
        ``order``.
    """
    if isinstance(order, bool) or order not in P_FILTER_ORDERS:
        raise ParameterError(name, order, " or ".join(str(o) for o in P_FILTER_ORDERS))
    return int(order)


@frozen
class LowPass:
    """A discrete low-pass ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``, DC gain 1.

    Attributes
    ----------
    frequency : float
        Cut-off (-3 dB), Hz.
    order : int
        1 or 2 (second order: Butterworth, damping 1/sqrt(2)).
    sample_time : float
        s.
    b : ndarray
        ``(b0, b1, b2)`` (``b2 = 0`` for the first order).
    a : ndarray
        ``(1, a1, a2)`` (``a2 = 0`` for the first order).
    """

    frequency: float
    order: int
    sample_time: float
    b: np.ndarray
    a: np.ndarray


def low_pass_floor(sample_time: float) -> float:
    """Give the lowest cut-off :func:`low_pass` designs, Hz: ``1e-4 / sample_time``.

    Below it (1 Hz at 10 kHz) the second-order filter's ``1 + a1 + a2`` (about
    ``(2 pi f Ts)^2``) is left with fewer than nine correct digits in double precision.
    """
    return 1e-4 / sample_time


def low_pass(frequency: float, *, order: int = 2, sample_time: float = 1e-4) -> LowPass:
    """Design a first- or second-order low-pass by Tustin with pre-warping at its cut-off.

    ``wc / (s + wc)`` or ``wc^2 / (s^2 + sqrt(2) wc s + wc^2)`` with ``wc = 2 pi f``; the
    pre-warping (``K = tan(pi f Ts)``) puts the discrete filter's -3 dB point exactly at ``f``.
    The DC gain is 1 in both.

    Parameters
    ----------
    frequency : float
        Cut-off, Hz, in ``[1e-4 / sample_time, Nyquist)`` (:func:`low_pass_floor`).
    order : {1, 2}
        Filter order.
    sample_time : float
        s.

    Returns
    -------
    LowPass
        The coefficients (ascending powers of z^-1).

    Examples
    --------
    -3 dB at the cut-off, unit DC gain:

    >>> import numpy as np
    >>> from piezostage.control import low_pass
    >>> lp = low_pass(100.0, order=2, sample_time=1e-4)
    >>> z = np.exp(-2j * np.pi * 100.0 * 1e-4 * np.arange(3))
    >>> round(abs(lp.b @ z / (lp.a @ z)) ** 2, 12), round(lp.b.sum() / lp.a.sum(), 12)
    (0.5, 1.0)
    """
    ts = check_positive("sample_time", sample_time, unit="s")
    check_range("frequency", frequency, low_pass_floor(ts), 0.5 / ts, unit="Hz",
                high_open=True)
    check_filter_order("order", order)
    k = float(np.tan(np.pi * frequency * ts))
    if order == 1:
        a = np.array([1.0, (k - 1.0) / (1.0 + k), 0.0])
    else:
        r2 = np.sqrt(2.0)
        den = 1.0 + r2 * k + k * k
        a = np.array([1.0, 2.0 * (k * k - 1.0) / den, (1.0 - r2 * k + k * k) / den])
    # b from a's own sum (scaled by powers of two: exact), so that sum(b) = 1 + a1 + a2 to
    # the last bit, the unit DC gain the runtime checks: from k^2 / den the two sides differ
    # by the cancellation in 1 + a1 + a2, 4e-8 of it at 0.1 Hz (10 kHz); the same
    # polynomial either way to that rounding
    dc = a[0] + a[1] + a[2]
    b = dc * (np.array([0.5, 0.5, 0.0]) if order == 1 else np.array([0.25, 0.5, 0.25]))
    return LowPass(frequency=float(frequency), order=int(order), sample_time=ts, b=b, a=a)


@frozen
class DiscretePI:
    """A discrete PI ``u_k = kp e_k + I_k``, ``I_k = I_{k-1} + ki Ts (w1 e_k + w0 e_{k-1})``.

    Tustin has ``(w1, w0) = (1/2, 1/2)``, zero-order hold ``(0, 1)``. With ``p_filter`` the
    proportional path sees the measurement through that low-pass, ``u_k = kp (r_k - F y_k) +
    I_k``, while the integrator sees the raw error ``e_k = r_k - y_k``.

    Attributes
    ----------
    kp : float
        V/m.
    ki : float
        V/(m s).
    sample_time : float
        s.
    method : str
        ``"tustin"`` or ``"zoh"``.
    w1, w0 : float
        Weights of the current and previous error in the integrator update.
    p_filter : LowPass or None
        Low-pass on the measurement of the proportional path (None: off).
    """

    kp: float
    ki: float
    sample_time: float
    method: str
    w1: float
    w0: float
    p_filter: LowPass | None = None

    @property
    def num(self) -> np.ndarray:
        """Numerator in ascending powers of z^-1 (V/m)."""
        ts = self.sample_time
        return np.array([self.kp + self.ki * ts * self.w1, -self.kp + self.ki * ts * self.w0])

    @property
    def den(self) -> np.ndarray:
        """Denominator ``1 - z^-1``."""
        return np.array([1.0, -1.0])


def discretize_pi(kp: float, ki: float, *, sample_time: float = 1e-4,
                  method: str = "tustin", p_filter: LowPass | None = None) -> DiscretePI:
    """Discretise ``kp + ki / s``.

    Parameters
    ----------
    kp : float
        Proportional gain, V/m (>= 0).
    ki : float
        Integral gain, V/(m s) (> 0).
    sample_time : float
        s.
    method : {"tustin", "zoh"}
        Tustin (bilinear) or zero-order hold of the integrator (``ki Ts z^-1 / (1 - z^-1)``).
    p_filter : LowPass, optional
        Low-pass on the measurement the proportional path sees (:func:`low_pass`, at the same
        sample time).

    Returns
    -------
    DiscretePI
        The gains, the sample time and the integrator weights ``(w1, w0)``.

    Examples
    --------
    Tustin: ``num = [kp + ki Ts / 2, -kp + ki Ts / 2]`` over ``1 - z^-1``.

    >>> from piezostage.control import discretize_pi
    >>> pi = discretize_pi(2.0, 3000.0, sample_time=1e-4)
    >>> [round(float(c), 12) for c in pi.num], [float(c) for c in pi.den]
    ([2.15, -1.85], [1.0, -1.0])
    """
    check_positive("kp", kp, unit="V/m", allow_zero=True)
    check_positive("ki", ki, unit="V/(m s)")
    check_positive("sample_time", sample_time, unit="s")
    check_choice("method", method, _METHODS)
    w1, w0 = (0.5, 0.5) if method == "tustin" else (0.0, 1.0)
    if p_filter is not None and (not isinstance(p_filter, LowPass)
                                 or p_filter.sample_time != float(sample_time)):
        raise ParameterError("p_filter", p_filter, f"a LowPass at the PI's sample time "
                             f"{sample_time:g} s, or None")
    return DiscretePI(kp=float(kp), ki=float(ki), sample_time=float(sample_time), method=method,
                      w1=w1, w0=w0, p_filter=p_filter)


@frozen
class Notch:
    """A discrete notch biquad ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``.

    Attributes
    ----------
    frequency : float
        Notch centre, Hz.
    damping : float
        Damping ratio of the notch's poles (its width).
    depth : float
        Gain at the centre frequency (0 < depth < 1).
    b, a : ndarray
        Coefficients, ascending powers of z^-1 (``a[0] = 1``).
    """

    frequency: float
    damping: float
    depth: float
    b: np.ndarray
    a: np.ndarray


def notch(frequency: float, *, damping: float = 0.3, depth: float = 0.05,
          sample_time: float = 1e-4) -> Notch:
    """Design a discrete notch biquad at ``frequency``.

    The continuous notch ``(s^2 + 2 depth damping w s + w^2) / (s^2 + 2 damping w s + w^2)`` is
    discretised by Tustin with pre-warping (``control.c2d``), so the centre stays at
    ``frequency``.

    Parameters
    ----------
    frequency : float
        Centre, Hz, below the Nyquist frequency.
    damping : float
        Damping ratio of the poles (half the relative -3 dB width), in (0, 1].
    depth : float
        Gain at the centre, in (0, 1).
    sample_time : float
        s (> 0).

    Returns
    -------
    Notch
        Coefficients normalised to ``a[0] = 1``.

    Examples
    --------
    The gain is 1 at DC and ``depth`` at the centre frequency:

    >>> import numpy as np
    >>> from piezostage.control import notch
    >>> n = notch(132.17, damping=0.7, depth=0.123, sample_time=1e-4)
    >>> def gain(f):
    ...     z = np.exp(-2j * np.pi * f * 1e-4)   # z^-1 on the unit circle
    ...     return abs(np.polyval(n.b[::-1], z) / np.polyval(n.a[::-1], z))
    >>> round(gain(0.0), 9), round(gain(132.17), 9)
    (1.0, 0.123)
    """
    check_positive("sample_time", sample_time, unit="s")
    check_range("notch frequency", frequency, 0.0, 0.5 / sample_time, unit="Hz", low_open=True,
                high_open=True)
    check_range("notch damping", damping, 0.0, 1.0, low_open=True)
    check_range("notch depth", depth, 0.0, 1.0, low_open=True, high_open=True)
    w = 2.0 * np.pi * frequency
    zz, zp = depth * damping, damping
    cont = ct.tf([1.0, 2.0 * zz * w, w * w], [1.0, 2.0 * zp * w, w * w])
    disc = ct.c2d(cont, sample_time, method="tustin", prewarp_frequency=w)
    b, a = (np.ravel(c) for c in (disc.num[0][0], disc.den[0][0]))
    return Notch(frequency=float(frequency), damping=float(damping), depth=float(depth),
                 b=b / a[0], a=a / a[0])


def resonance_notches(plant: ct.TransferFunction, *, max_damping: float = 0.3,
                      damping: float = 0.7, sample_time: float = 1e-4,
                      count: int = 2) -> tuple[Notch, ...]:
    """Notches that cancel the plant's lightly damped resonances.

    Each complex pole pair with damping ratio below ``max_damping`` (at most ``count``, the most
    lightly damped first, below Nyquist) gets a notch at its natural frequency whose zeros have
    the pole's damping (``depth = zeta_pole / damping``), i.e. the resonance is replaced by a
    pair with damping ``damping``. For the stage model: 132.17 Hz, depth 0.086 / 0.7 = 0.123.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous plant u [V] -> x [m].
    max_damping : float
        Only pole pairs with a damping ratio below this get a notch, in (0, 1].
    damping : float
        Damping ratio of the notch's poles (the resonance's damping after the notch).
    sample_time : float
        s; pairs at or above the Nyquist frequency ``0.5 / sample_time`` are skipped.
    count : int
        Largest number of notches.

    Returns
    -------
    tuple of Notch
        The most lightly damped resonance first; empty if none qualifies.
    """
    check_range("max_damping", max_damping, 0.0, 1.0, low_open=True)
    poles = np.roots(np.atleast_1d(np.squeeze(plant.den[0][0])).astype(float))
    pairs = poles[poles.imag > 0]
    wn = np.abs(pairs)
    zeta = -pairs.real / wn
    order = np.argsort(zeta)
    out = []
    for i in order:
        f = wn[i] / (2.0 * np.pi)
        if zeta[i] < max_damping and 0 < zeta[i] < damping and f < 0.5 / sample_time:
            out.append(notch(f, damping=damping, depth=zeta[i] / damping, sample_time=sample_time))
        if len(out) == count:
            break
    return tuple(out)


def poly_add(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Add two polynomials in ascending powers of z^-1.

    Parameters
    ----------
    p, q : ndarray
        Coefficients, ascending powers of z^-1 (any lengths).

    Returns
    -------
    ndarray
        The sum, as long as the longer of the two.
    """
    n = max(len(p), len(q))
    out = np.zeros(n)
    out[: len(p)] += p
    out[: len(q)] += q
    return out


def discrete_plant(plant: ct.TransferFunction, sample_time: float, *,
                   delay: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Discretise a continuous plant by zero-order hold, ascending powers of z^-1.

    A strictly proper plant has ``num[0] = 0`` (one sample of delay: the output read at k does
    not depend on the command written at k).

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous plant u [V] -> x [m].
    sample_time : float
        s (> 0).
    delay : float
        A pure delay ``e^{-s tau}`` of the plant, s (an identified model's ``delay``),
        discretised exactly (:func:`~piezostage.identification.discrete_plant_delayed`: whole
        samples as z^-d, the fraction by the modified z-transform).

    Returns
    -------
    num, den : ndarray
        Ascending powers of z^-1, ``den[0] = 1``; ``num`` in m/V.
    """
    check_positive("sample_time", sample_time, unit="s")
    check_positive("delay", delay, unit="s", allow_zero=True)
    # a PI design evaluates its cost ~200 times per plant: discretise each plant once
    key = (tuple(np.atleast_1d(np.squeeze(plant.num[0][0])).astype(float).tolist()),
           tuple(np.atleast_1d(np.squeeze(plant.den[0][0])).astype(float).tolist()),
           plant.dt, float(sample_time), float(delay))
    hit = _DISCRETE_PLANTS.get(key)
    if hit is None:
        hit = _discretise(plant, sample_time, delay)
        if len(_DISCRETE_PLANTS) >= 64:
            _DISCRETE_PLANTS.pop(next(iter(_DISCRETE_PLANTS)))
        _DISCRETE_PLANTS[key] = hit
    return hit[0].copy(), hit[1].copy()


_DISCRETE_PLANTS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}  # the last 64 discretised


def _discretise(plant, sample_time: float, delay: float) -> tuple[np.ndarray, np.ndarray]:
    if delay > 0:
        from ..identification import discrete_plant_delayed

        pd = discrete_plant_delayed(plant, sample_time, delay=delay)
    else:
        pd = ct.c2d(plant, sample_time, method="zoh")
    num = np.trim_zeros(np.atleast_1d(np.squeeze(pd.num[0][0])).astype(float), "f")
    den = np.trim_zeros(np.atleast_1d(np.squeeze(pd.den[0][0])).astype(float), "f")
    n = den.size - 1
    num_asc = np.concatenate([np.zeros(n - (num.size - 1)), num]) / den[0]
    den = den / den[0]
    # The ZOH equivalent keeps the static gain exactly, but with poles near z = 1 the sums of
    # the coefficients cancel to 1e-4 and c2d's round-off shows as ~1e-6 in the DC gain:
    # restore it (a relative change of the numerator of that order).
    cnum = np.atleast_1d(np.squeeze(plant.num[0][0])).astype(float)
    cden = np.atleast_1d(np.squeeze(plant.den[0][0])).astype(float)
    if cden[-1] != 0 and np.sum(num_asc) != 0:
        num_asc = num_asc * (cnum[-1] / cden[-1]) / (np.sum(num_asc) / np.sum(den))
    return num_asc, den


def _notch_product(notches) -> tuple[np.ndarray, np.ndarray]:
    nn, nd = np.array([1.0]), np.array([1.0])
    for nt in notches:
        nn, nd = np.convolve(nn, nt.b), np.convolve(nd, nt.a)
    return nn, nd


def closed_loop(
    plant: ct.TransferFunction,
    pi: DiscretePI,
    *,
    notches: tuple[Notch, ...] = (),
    feedforward_gain: float | None = None,
    delay: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete closed loop from the loop's reference to the position, ascending z^-1.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous plant u [V] -> x [m] (discretised by zero-order hold at ``pi.sample_time``).
    pi : DiscretePI
        The discrete PI (its ``sample_time`` is the loop's).
    notches : tuple of Notch
        On the command (PI output plus feedforward), as in commercial piezo controllers.
    feedforward_gain : float, optional
        ``K0`` in m/V: add the path ``r / K0`` into the plant input, the linearisation of the
        Bouc-Wen inverse feedforward (it gives the voltage whose quasi-static displacement is
        r). The loop is then ``P (1/K0 + C) / (1 + C P)``.
    delay : float
        Pure delay of the plant, s (:func:`discrete_plant`).

    Returns
    -------
    num, den : ndarray
        Ascending powers of z^-1, ``den[0] = 1`` (m/m: reference to position).

    Raises
    ------
    ParameterError
        If the closed loop is unstable (a pole on or outside the unit circle).

    Notes
    -----
    With the PI's ``p_filter`` F (:class:`DiscretePI`) the command is ``C r - C_y y`` with
    ``C_y = kp F + C_I`` (``C_I`` the integral part), so the loop is ``P N C / (1 + P N C_y)``
    (with feedforward ``P N (C + 1/K0) / (1 + P N C_y)``), all over the common denominator
    ``(1 - z^-1) a_F``.
    """
    num, den, _ = _loop_polynomials(plant, pi, notches, feedforward_gain, delay)
    return num, den


def sensitivity(
    plant: ct.TransferFunction,
    pi: DiscretePI,
    *,
    notches: tuple[Notch, ...] = (),
    delay: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete sensitivity ``S = 1 / (1 + P N C_y)``: sensor noise to measured error, -S n.

    ``C_y`` is what the command takes from the measurement: the PI, or with the PI's
    ``p_filter`` F, ``kp F + C_I``; then ``S`` is not ``1 - T`` of :func:`closed_loop`.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous plant u [V] -> x [m] (zero-order hold at ``pi.sample_time``).
    pi : DiscretePI
        The discrete PI, with its ``p_filter`` if any.
    notches : tuple of Notch
        On the command.
    delay : float
        Pure delay of the plant, s.

    Returns
    -------
    num, den : ndarray
        Ascending powers of z^-1, ``den[0] = 1``; ``den`` is the closed loop's.
    """
    _, den, s_num = _loop_polynomials(plant, pi, notches, None, delay)
    return s_num, den


def _loop_polynomials(plant, pi, notches, feedforward_gain, delay):
    """(closed-loop num, den, sensitivity num), normalised by den[0]; refuses an unstable loop."""
    pn, pd = discrete_plant(plant, pi.sample_time, delay=delay)
    nn, nd = _notch_product(notches)
    if feedforward_gain is not None:
        check_positive("feedforward_gain", feedforward_gain, unit="m/V")
    # without a p_filter F = 1: then C_y = C, c_den = 1 - z^-1 (the same floats as the plain PI)
    f = pi.p_filter
    fb, fa = (np.ones(1), np.ones(1)) if f is None else (f.b, f.a)
    ts = pi.sample_time
    integral = np.array([pi.ki * ts * pi.w1, pi.ki * ts * pi.w0])  # C_I (1 - z^-1)
    # reference path C and feedback path C_y over the common denominator (1 - z^-1) a_F
    c_ref = np.convolve(pi.num, fa)
    c_fb = poly_add(pi.kp * np.convolve(fb, pi.den), np.convolve(integral, fa))
    c_den = np.convolve(pi.den, fa)
    s_num = np.convolve(pd, np.convolve(c_den, nd))
    den = poly_add(s_num, np.convolve(pn, np.convolve(c_fb, nn)))
    if feedforward_gain is None:
        num = np.convolve(pn, np.convolve(c_ref, nn))
    else:
        # u = N (C e + r / K0): the notches filter the whole command, feedforward included
        num = np.convolve(np.convolve(pn, nn), poly_add(c_den / feedforward_gain, c_ref))
    # a first-order filter's b2 = a2 = 0: no pole or zero at z = 0 from them
    num, den, s_num = (np.trim_zeros(c, "b") for c in (num, den, s_num))
    num, den, s_num = num / den[0], den / den[0], s_num / den[0]
    poles = loop_poles(den)
    if poles.size and np.max(np.abs(poles)) >= 1.0:
        worst = poles[np.argmax(np.abs(poles))]
        raise ParameterError("kp, ki", (pi.kp, pi.ki),
                             f"gains giving a stable closed loop (pole at z = {worst:.5g}, "
                             f"|z| = {abs(worst):.5g} >= 1)")
    return num, den, s_num


def loop_poles(den: np.ndarray) -> np.ndarray:
    """Compute the poles in z of a denominator in ascending powers of z^-1.

    ``a0 + a1 z^-1 + ... + an z^-n = z^-n (a0 z^n + ... + an)``: the same coefficients read as
    a polynomial in z with descending powers.

    Parameters
    ----------
    den : array_like
        Denominator coefficients, ascending powers of z^-1.

    Returns
    -------
    ndarray
        The poles (complex), ``len(den) - 1`` of them.
    """
    return np.roots(np.asarray(den, dtype=float))

"""PI feedback design (thesis 3.5): Ziegler-Nichols, specification-based tuning, Eq. (3.7).

Ziegler-Nichols process reaction, specification-based tuning, and the thesis's Eq. (3.7)
converted to SI.

The PI law is the parallel form ``C(s) = kp + ki / s`` in SI: ``kp`` in V/m, ``ki`` in
V/(m s), acting on the position error in m and giving a stack voltage in V.

- :func:`fopdt_tangent` fits a first-order-plus-dead-time model ``K e^{-L s} / (T s + 1)`` to
  a plant's step response by the tangent at the inflection point (the steepest point): the
  tangent crosses the initial value at ``L`` and the final value at ``L + T``.
- :func:`ziegler_nichols_pi` applies the Ziegler-Nichols (1942) process-reaction PI rule
  ``kp = 0.9 T / (K L)``, ``Ti = L / 0.3``, ``ki = kp / Ti``.
- :func:`spec_pi` searches ``kp, ki`` so that the discrete closed loop's unit-step response has
  the requested rise time, settling time and overshoot (the thesis asked MATLAB SISOTOOL for
  0.04 s, 0.08 s and 20 %) and reports the figures achieved.
- :func:`thesis_pi` is Eq. (3.7), ``Gc = 8721 (1 + 2009 / s)``, in the thesis's mm/V units,
  converted to SI (see ``docs/control.md``).
"""

from __future__ import annotations

import dataclasses
import functools

import control as ct
import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive, check_range
from ..metrics import StepInfo, step_info
from ._discrete import closed_loop, discretize_pi

__all__ = [
    "DISCRETISATIONS",
    "FOPDT",
    "PI_FILE_KIND",
    "PI_METHODS",
    "PIDesign",
    "design_pi",
    "fopdt_tangent",
    "read_pi",
    "spec_pi",
    "thesis_pi",
    "write_pi",
    "ziegler_nichols_pi",
]

#: Eq. (3.7) as printed: Gc = 8721 (1 + 2009 / s), gain in V/mm (the plant Eq. 3.1 is in mm/V)
THESIS_KP_V_PER_MM = 8721.0
THESIS_TI_INV = 2009.0  # 1/s, the 2009 inside the bracket
#: the ``kind`` of a PI file (:func:`write_pi`)
PI_FILE_KIND = "pi"
#: PI tunings of :func:`design_pi`
PI_METHODS = ("spec", "ziegler-nichols", "thesis")
#: PI discretisations (:func:`~piezostage.control.discretize_pi`)
DISCRETISATIONS = ("tustin", "zoh")


@frozen
class FOPDT:
    """First-order-plus-dead-time process model ``gain e^{-dead_time s} / (time_constant s + 1)``.

    Attributes
    ----------
    gain : float
        Static gain K, in the plant's units (m/V for u [V] -> x [m]).
    dead_time : float
        Apparent dead time L, s.
    time_constant : float
        Apparent time constant T, s.
    inflection_time : float
        Time of the steepest point of the unit-step response, s.
    inflection_value : float
        Step response there, plant units.
    max_slope : float
        Slope of the tangent, plant units per s.
    """

    gain: float
    dead_time: float
    time_constant: float
    inflection_time: float
    inflection_value: float
    max_slope: float


@frozen
class PIDesign:
    """A PI controller ``kp + ki / s`` and how it was obtained.

    Attributes
    ----------
    kp : float
        Proportional gain, V/m.
    ki : float
        Integral gain, V/(m s).
    method : str
        ``"ziegler-nichols"``, ``"spec"``, ``"thesis"`` or ``"manual"``.
    process : FOPDT or None
        The process-reaction model (Ziegler-Nichols only).
    step : StepInfo or None
        Unit-step figures of the discrete closed loop with the design plant.
    targets : dict
        Requested figures (spec design): rise_time, settling_time (s), overshoot_percent.
    """

    kp: float
    ki: float
    method: str = "manual"
    process: FOPDT | None = None
    step: StepInfo | None = None
    targets: dict | None = None

    def __post_init__(self) -> None:
        check_positive("kp", self.kp, unit="V/m", allow_zero=True)
        check_positive("ki", self.ki, unit="V/(m s)")

    @property
    def integral_time(self) -> float:
        """Ti = kp / ki, s (0 for a pure integral controller)."""
        return self.kp / self.ki

    def transfer_function(self) -> ct.TransferFunction:
        """Build the continuous controller ``C(s) = (kp s + ki) / s``.

        Returns
        -------
        control.TransferFunction
            ``C(s)``, V/m (position error in m to voltage in V).
        """
        return ct.tf([self.kp, self.ki], [1.0, 0.0])


def check_plant(plant: ct.TransferFunction, *, name: str = "model") -> ct.TransferFunction:
    """Return ``plant`` if it is a stable, proper, continuous SISO model with a positive DC gain.

    Parameters
    ----------
    plant : control.TransferFunction or anything ``control.tf`` accepts
        Continuous model u [V] -> x [m].
    name : str
        The parameter's name in the error message.

    Returns
    -------
    control.TransferFunction
        The plant with leading zero coefficients trimmed, m/V.

    Raises
    ------
    ParameterError
        A non-causal/improper model, an unstable plant, a discrete or MIMO model, or a zero or
        negative static gain.
    """
    if not isinstance(plant, ct.TransferFunction):
        try:
            plant = ct.tf(plant)
        except Exception:
            raise ParameterError(name, type(plant).__name__, "a control.TransferFunction") from None
    if plant.ninputs != 1 or plant.noutputs != 1:
        raise ParameterError(name, f"{plant.noutputs}x{plant.ninputs} system", "a SISO model")
    if not plant.isctime(strict=True):
        raise ParameterError(name, f"dt = {plant.dt}", "a continuous-time model (descending powers of s)")
    num = np.trim_zeros(np.atleast_1d(np.squeeze(plant.num[0][0])).astype(float), "f")
    den = np.trim_zeros(np.atleast_1d(np.squeeze(plant.den[0][0])).astype(float), "f")
    if den.size == 0 or num.size == 0:
        raise ParameterError(name, plant, "a non-zero transfer function")
    if num.size > den.size:
        raise ParameterError(name, f"numerator degree {num.size - 1} > denominator degree "
                             f"{den.size - 1}", "a proper (causal) model: deg num <= deg den")
    poles = np.roots(den)
    if np.any(poles.real >= 0):
        worst = poles[np.argmax(poles.real)]
        raise ParameterError(name, f"pole at {worst:.4g}", "a stable plant (all poles in Re s < 0)")
    dc = float(np.polyval(num, 0.0) / np.polyval(den, 0.0))
    if not dc > 0:
        raise ParameterError(name, f"DC gain {dc:.4g}", "> 0 (displacement rises with voltage)")
    return ct.tf(num, den)


def _step_and_derivatives(plant: ct.TransferFunction):
    """y(t), y'(t), y''(t) of the unit-step response, by matrix exponentials (exact)."""
    ss = ct.ss(plant)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
    Ainv_B = np.linalg.solve(A, B)

    def y(t):
        return float((C @ (scipy.linalg.expm(A * t) @ Ainv_B - Ainv_B)).item() + D.item())

    def dy(t):  # impulse response (t > 0)
        return float((C @ scipy.linalg.expm(A * t) @ B).item())

    def d2y(t):
        return float((C @ A @ scipy.linalg.expm(A * t) @ B).item())

    return y, dy, d2y, A


def fopdt_tangent(plant: ct.TransferFunction) -> FOPDT:
    """First-order-plus-dead-time model by the tangent at the inflection point.

    Parameters
    ----------
    plant : control.TransferFunction
        Stable, strictly proper continuous model (u [V] -> x [m]).

    Returns
    -------
    FOPDT
        For ``1 / (s + 1)^n`` the inflection is at ``t = n - 1`` with slope
        ``(n-1)^(n-1) e^{-(n-1)} / (n-1)!``; the tests check these closed forms.

    Notes
    -----
    The steepest point is the first maximum of the impulse response; it is located on a grid
    of the slowest time scale and refined by Brent's method on ``y''(t) = 0``. For an
    oscillatory plant (Eq. 3.1) this is the steepest point of the first rise. A plant whose
    step response is steepest at ``t = 0`` (first order) has zero dead time, for which the
    Ziegler-Nichols rule is undefined.
    """
    g = check_plant(plant, name="model")
    num = np.trim_zeros(np.atleast_1d(np.squeeze(g.num[0][0])).astype(float), "f")
    den = np.trim_zeros(np.atleast_1d(np.squeeze(g.den[0][0])).astype(float), "f")
    if num.size == den.size:
        raise ParameterError("model", "a direct feedthrough (deg num = deg den)",
                             "a strictly proper model for the process-reaction tangent")
    K = float(np.polyval(num, 0.0) / np.polyval(den, 0.0))
    y, dy, d2y, A = _step_and_derivatives(g)
    rates = np.abs(np.linalg.eigvals(A))
    t_slow = 1.0 / rates.min()
    t_fast = 1.0 / rates.max()
    # grid fine enough to resolve the fastest mode, long enough for the slowest
    n = int(min(20000, max(2000, 20 * t_slow / t_fast)))
    grid = np.linspace(0.0, 10.0 * t_slow, n + 1)
    # impulse response on the grid: x_{k+1} = e^{A dt} x_k from x_0 = B (exact sampling)
    phi = scipy.linalg.expm(A * (grid[1] - grid[0]))
    xs = np.empty((grid.size, A.shape[0]))
    xk = np.asarray(ct.ss(g).B, dtype=float).ravel()
    for i in range(grid.size):
        xs[i] = xk
        xk = phi @ xk
    h = xs @ np.asarray(ct.ss(g).C, dtype=float).ravel()
    # first local maximum of the impulse response that is also its global maximum on the rise
    k = int(np.argmax(h))
    peaks = np.flatnonzero((h[1:-1] >= h[:-2]) & (h[1:-1] >= h[2:])) + 1
    rising = peaks[h[peaks] >= 0.5 * h[k]]
    if rising.size:
        k = int(rising[0])
    if k == 0:
        raise ParameterError("model", "a step response steepest at t = 0 (no inflection)",
                             "a plant with an S-shaped step response (order >= 2 without "
                             "dominant zeros) for the tangent method")
    lo, hi = grid[k - 1], grid[min(k + 1, n)]
    if d2y(lo) > 0 > d2y(hi):
        ti = scipy.optimize.brentq(d2y, lo, hi, xtol=1e-15 * max(1.0, hi), rtol=1e-14)
    else:
        ti = grid[k]
    yi, s = y(ti), dy(ti)
    L = ti - yi / s
    T = K / s
    if not L > 0:
        raise ParameterError("model", f"apparent dead time {L:.4g} s", "> 0 for the tangent method")
    return FOPDT(gain=K, dead_time=float(L), time_constant=float(T), inflection_time=float(ti),
                 inflection_value=float(yi), max_slope=float(s))


def _discrete_step(plant, kp, ki, sample_time, method, horizon, delay=0.0):
    try:
        num, den = closed_loop(plant, discretize_pi(kp, ki, sample_time=sample_time,
                                                    method=method), delay=delay)
    except ParameterError:  # unstable loop
        return None
    n = int(round(horizon / sample_time)) + 1
    y = scipy.signal.lfilter(num, den, np.ones(n))
    return np.arange(n) * sample_time, y


def _closed_loop_step(plant, kp, ki, *, sample_time, method, horizon,
                     delay=0.0) -> StepInfo | None:
    res = _discrete_step(plant, kp, ki, sample_time, method, horizon, delay)
    if res is None:
        return None
    t, y = res
    return step_info(t, y, initial_value=0.0, final_value=1.0)


def _horizon(plant) -> float:
    rates = np.abs(np.real(np.roots(np.atleast_1d(np.squeeze(plant.den[0][0])))))
    return float(max(1.0, 20.0 / max(rates.min(), 1e-3)))


def ziegler_nichols_pi(
    plant: ct.TransferFunction, *, sample_time: float = 1e-4, method: str = "tustin",
    delay: float = 0.0,
) -> PIDesign:
    """Ziegler-Nichols process-reaction PI: ``kp = 0.9 T / (K L)``, ``ki = 0.3 kp / L``.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous model u [V] -> x [m].
    sample_time : float
        Ts of the discrete closed loop whose step figures are reported, s.
    method : {"tustin", "zoh"}
        PI discretisation for the reported figures.
    delay : float
        Pure delay of the plant, s: added to the tangent's apparent dead time L, and in the
        discrete loop of the reported figures.

    Returns
    -------
    PIDesign
        With ``process`` (the tangent model) and ``step`` (None if the loop is unstable).

    References
    ----------
    J. G. Ziegler, N. B. Nichols, "Optimum settings for automatic controllers", Trans. ASME 64
    (1942) 759-768.
    """
    check_positive("delay", delay, unit="s", allow_zero=True)
    proc = fopdt_tangent(plant)
    if delay > 0:  # e^{-s tau} shifts the step response: the tangent's L grows by tau
        proc = dataclasses.replace(proc, dead_time=proc.dead_time + delay,
                                   inflection_time=proc.inflection_time + delay)
    kp = 0.9 * proc.time_constant / (proc.gain * proc.dead_time)
    ki = kp / (proc.dead_time / 0.3)
    g = check_plant(plant)
    info = _closed_loop_step(g, kp, ki, sample_time=sample_time, method=method,
                             horizon=_horizon(g), delay=delay)
    return PIDesign(kp=kp, ki=ki, method="ziegler-nichols", process=proc, step=info)


def spec_pi(
    plant: ct.TransferFunction,
    *,
    rise_time: float = 0.04,
    settling_time: float = 0.08,
    overshoot_percent: float = 20.0,
    sample_time: float = 1e-4,
    method: str = "tustin",
    delay: float = 0.0,
) -> PIDesign:
    """PI gains whose closed-loop unit-step response comes closest to the requested figures.

    Minimises ``ln(tr/tr*)^2 + ln(ts/ts*)^2 + ((OS - OS*) / 20 %)^2`` over ``ln kp, ln ki`` for
    the discrete closed loop (plant by zero-order hold, PI by ``method``, at ``sample_time``),
    from starts spread over four decades of ``kp`` (Nelder-Mead; deterministic). Three targets
    and two gains: the requested figures are in general not all reachable; the achieved ones
    are in ``PIDesign.step``. The design is kept in memory and in the cache directory of the
    identified design models (:func:`cache_directory`; ``PIEZOSTAGE_CACHE_DIR=off`` disables
    it), keyed by the plant, the request and the package version: the same request in a later
    process is read back, to the last bit, instead of searched again.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous model u [V] -> x [m].
    rise_time, settling_time : float
        Requested 10-90 % rise time and 2 % settling time, s.
    overshoot_percent : float
        Requested overshoot, percent of the step.
    sample_time : float
        Ts of the discrete closed loop, s.
    method : {"tustin", "zoh"}
        PI discretisation (:func:`discretize_pi`).
    delay : float
        Pure delay of the plant, s (in the discrete loop, :func:`discrete_plant`).

    Returns
    -------
    PIDesign
        ``kp`` (V/m), ``ki`` (V/(m s)) and the achieved step figures in ``step``.
    """
    check_positive("delay", delay, unit="s", allow_zero=True)
    g = check_plant(plant)
    num = tuple(float(c) for c in np.atleast_1d(np.squeeze(g.num[0][0])))
    den = tuple(float(c) for c in np.atleast_1d(np.squeeze(g.den[0][0])))
    return _spec_pi_cached(num, den, float(rise_time), float(settling_time),
                           float(overshoot_percent), float(sample_time), method, float(delay))


# the search's revision: bump it when the search (its cost, starts or tolerances) changes, so
# that the designs cached on disk by another revision are not read
_SPEC_SEARCH_REVISION = 1


def _spec_entry(request: dict):
    """Return the disk-cache file of a spec-PI request and its key (None, None: cache off)."""
    import hashlib
    import json

    from .. import __version__
    from .._digest import source_digest
    from ._identified import cache_directory

    folder = cache_directory()
    if folder is None:
        return None, None
    doc = {"kind": "spec-pi", "version": __version__, "revision": _SPEC_SEARCH_REVISION,
           "source": source_digest(), **request}
    text = json.dumps(doc, sort_keys=True)  # floats as repr: exact
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    return folder / f"spec-pi-{digest}.json", doc


def _read_spec_entry(path, doc) -> PIDesign | None:
    import json

    try:
        saved = json.loads(path.read_text(encoding="utf-8"))
        if saved.get("request") != doc:  # another request (or revision) under the same name
            return None
        return PIDesign(kp=float(saved["kp"]), ki=float(saved["ki"]), method="spec",
                        step=StepInfo(**{k: float(v) for k, v in saved["step"].items()}),
                        targets=dict(rise_time=doc["rise_time"],
                                     settling_time=doc["settling_time"],
                                     overshoot_percent=doc["overshoot_percent"]))
    except (OSError, ValueError, KeyError, TypeError, ParameterError):
        return None  # missing, corrupt or foreign: searched again and overwritten


@functools.lru_cache(maxsize=32)
def _spec_pi_cached(num, den, rise_time, settling_time, overshoot_percent, sample_time,
                    method, delay=0.0) -> PIDesign:
    # the search is deterministic and PIDesign is frozen: the same request returns the same
    # design without searching again -- in this process (lru_cache), and across processes from
    # the disk cache of the identified design models (control.cache_directory: a quick
    # reproduce designs four spec PIs, ~1600 step simulations, 1-1.5 s); the floats are
    # stored as their shortest repr, so a cached design is the searched one to the last bit
    import json

    from .._atomic import atomic_write_text

    request = dict(num=list(num), den=list(den), rise_time=rise_time,
                   settling_time=settling_time, overshoot_percent=overshoot_percent,
                   sample_time=sample_time, method=method, delay=delay)
    path, doc = _spec_entry(request)
    if path is not None and path.is_file():
        found = _read_spec_entry(path, doc)
        if found is not None:
            return found
    design = _spec_pi_search(num, den, rise_time, settling_time, overshoot_percent,
                             sample_time, method, delay)
    if path is not None:
        entry = {"request": doc, "kp": design.kp, "ki": design.ki,
                 "step": dataclasses.asdict(design.step)}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, json.dumps(entry, indent=1) + "\n")
        except OSError:
            pass  # a cache that cannot be written (read-only home): the design stands
    return design


def _spec_pi_search(num, den, rise_time, settling_time, overshoot_percent, sample_time,
                    method, delay) -> PIDesign:
    g = ct.tf(list(num), list(den))
    check_positive("rise_time", rise_time, unit="s")
    check_positive("settling_time", settling_time, unit="s")
    check_range("overshoot_percent", overshoot_percent, 0.0, 100.0, unit="%")
    if settling_time <= rise_time:
        raise ParameterError("settling_time", settling_time, f"> rise_time = {rise_time:g} s",
                             unit="s")
    K = float(ct.dcgain(g).real)
    horizon = max(10.0 * settling_time, 2.0)

    def figures(z):
        return _closed_loop_step(g, float(np.exp(z[0])), float(np.exp(z[1])),
                                 sample_time=sample_time, method=method, horizon=horizon,
                                 delay=delay)

    def cost(z):
        info = figures(z)
        if info is None or not np.isfinite(info.rise_time):
            return 1e6
        ts = info.settling_time if np.isfinite(info.settling_time) else 10.0 * horizon
        return (np.log(info.rise_time / rise_time) ** 2 + np.log(ts / settling_time) ** 2
                + ((info.overshoot_percent - overshoot_percent) / 20.0) ** 2)

    # an integral controller with crossover ~ 2.2 / tr, then decades of proportional action
    ki0 = 2.2 / (rise_time * K)
    best = None
    for kp0 in (1e-3, 1e-2, 1e-1, 1.0):
        z0 = np.array([np.log(kp0 / K), np.log(ki0)])
        res = scipy.optimize.minimize(cost, z0, method="Nelder-Mead",
                                      options=dict(xatol=1e-4, fatol=1e-8, maxiter=400))
        if best is None or res.fun < best.fun:
            best = res
    kp, ki = float(np.exp(best.x[0])), float(np.exp(best.x[1]))
    info = figures(best.x)
    if info is None:
        raise ParameterError("rise_time", rise_time, "figures a stable PI loop can reach", unit="s")
    return PIDesign(kp=kp, ki=ki, method="spec", step=info,
                    targets=dict(rise_time=rise_time, settling_time=settling_time,
                                 overshoot_percent=overshoot_percent))


def thesis_pi(*, interpretation: str = "series") -> PIDesign:
    """Eq. (3.7), ``Gc = 8721 (1 + 2009 / s)``, converted from V/mm to SI.

    Parameters
    ----------
    interpretation : {"series", "as-printed"}
        ``"series"``: ``kp = 8721 V/mm``, ``ki = 8721 x 2009 V/(mm s)``, what Eq. (3.7)'s form
        means (and what Eq. 3.12's poles confirm, see ``docs/control.md``).
        ``"as-printed"``: Eq. (3.8)'s ``K_I = 2009 V/(mm s)``, inconsistent with Eq. (3.7).

    Returns
    -------
    PIDesign
        ``kp = 8.721e6 V/m``; ``ki = 1.752e10 V/(m s)`` (series) or ``2.009e6`` (as printed).
    """
    per_mm_to_per_m = 1e3
    kp = THESIS_KP_V_PER_MM * per_mm_to_per_m
    if interpretation == "series":
        ki = THESIS_KP_V_PER_MM * THESIS_TI_INV * per_mm_to_per_m
    elif interpretation == "as-printed":
        ki = THESIS_TI_INV * per_mm_to_per_m
    else:
        raise ParameterError("interpretation", interpretation, "one of: series, as-printed")
    return PIDesign(kp=kp, ki=ki, method="thesis")


def design_pi(plant: ct.TransferFunction, method: str = "spec", *, sample_time: float = 1e-4,
              discretisation: str = "tustin", delay: float = 0.0, **targets) -> PIDesign:
    """Design the PI by one tuning method.

    The one place the method is chosen (the commands, the tracking design and the report call
    it).

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous model u [V] -> x [m].
    method : {"spec", "ziegler-nichols", "thesis"}
        :func:`spec_pi`, :func:`ziegler_nichols_pi` or :func:`thesis_pi` (Eq. 3.7 in SI, which
        ignores the plant).
    sample_time : float
        Ts of the discrete closed loop, s.
    discretisation : {"tustin", "zoh"}
        PI discretisation of the discrete closed loop.
    delay : float
        Pure delay of the plant, s.
    **targets
        ``rise_time``, ``settling_time``, ``overshoot_percent`` of :func:`spec_pi` (spec only).

    Returns
    -------
    PIDesign
        ``kp`` in V/m, ``ki`` in V/(m s).
    """
    if method not in PI_METHODS:
        raise ParameterError("pi_method", method, "one of: " + ", ".join(PI_METHODS))
    if targets and method != "spec":
        raise ParameterError("pi_method", method, "spec (the only method with step targets: "
                             + ", ".join(sorted(targets)) + ")")
    if method == "thesis":
        return thesis_pi()
    if method == "ziegler-nichols":
        return ziegler_nichols_pi(plant, sample_time=sample_time, method=discretisation,
                                  delay=delay)
    return spec_pi(plant, sample_time=sample_time, method=discretisation, delay=delay, **targets)


def write_pi(path, design: PIDesign, **info) -> None:
    """Write a PI design to a JSON file (atomically).

    The file is ``{"kind": "pi", "kp": V/m, "ki": V/(m s), "method": ..., **info}``, which
    :func:`read_pi` (``piezostage control zpetc --pi``, ``track --pi-file``) reads back.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.json`` file.
    design : PIDesign
        The gains to write.
    **info
        JSON-able facts stored beside the gains (sample time, plant source, step figures).
    """
    import json

    from .._atomic import atomic_write_text
    from .._json import jsonable

    doc = {"kind": PI_FILE_KIND, "kp": float(design.kp), "ki": float(design.ki),
           "method": design.method, **info}
    atomic_write_text(path, json.dumps(jsonable(doc), indent=2) + "\n")


def read_pi(path) -> PIDesign:
    """Read a PI file written by :func:`write_pi`.

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    PIDesign
        ``kp``, ``ki`` and ``method`` of the file (the other facts are not needed to use it).

    Raises
    ------
    DataFileError
        Missing or unreadable file, another kind, a missing or non-numeric gain, or gains out
        of range (kp >= 0, ki > 0), naming the file and the field.
    """
    import json
    import math
    from pathlib import Path

    from .._errors import DataFileError

    p = Path(path)
    where = f"PI file {str(p)!r}"
    if not p.is_file():
        raise DataFileError(f"{where} is a folder; valid range is a .json file" if p.is_dir()
                            else f"{where} does not exist")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataFileError(f"{where}: not a readable JSON file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("kind") != PI_FILE_KIND:
        kind = doc.get("kind") if isinstance(doc, dict) else type(doc).__name__
        raise DataFileError(f"{where}: kind {kind!r}; valid range is {PI_FILE_KIND!r} (from "
                            "`piezostage control pi --out`)")
    for key in ("kp", "ki"):
        v = doc.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise DataFileError(f"{where}: field {key!r} = {v!r}; valid range is a finite "
                                "number")
    try:
        return PIDesign(kp=float(doc["kp"]), ki=float(doc["ki"]),
                        method=str(doc.get("method", "manual")))
    except ParameterError as exc:
        raise DataFileError(f"{where}: field {exc.name!r} = {exc.value!r}; valid range is "
                            f"{exc.valid}") from None


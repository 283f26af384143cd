"""Closed-loop tracking on the virtual stage: the four architectures of thesis Fig. 3.22-3.25.

One compiled loop (numba) runs all four; the architecture only changes two precomputed arrays::

    r --[ZPETC, with preview]--> r_loop --(+)--> e -> [PI + anti-windup] -(+)-> [notches] -> u_cmd
                                         - |                              |
                                           y_meas            u_ff (Bouc-Wen inverse)

- ``pi``:          r_loop = r,          u_ff = 0                (Fig. 3.22)
- ``pi+ff``:       r_loop = r,          u_ff = H^-1(r)          (Fig. 3.23)
- ``pi+zpetc``:    r_loop = ZPETC(r),   u_ff = 0                (Fig. 3.24)
- ``pi+ff+zpetc``: r_loop = ZPETC(r),   u_ff = H^-1(r_loop)     (Fig. 3.25)

``H^-1`` is :func:`~piezostage.hysteresis.invert_bouc_wen` (the quasi-static voltage). With
feedforward on, the ZPETC filter is designed for the loop it actually precedes,
``P (1/K0 + C) / (1 + C P)`` (:func:`~piezostage.control.closed_loop` with
``feedforward_gain``), not for the PI loop alone: feeding both ``H^-1(r_z)`` and ``r_z`` into
a loop designed for ``C P / (1 + C P)`` would count the reference twice.

Per sample k, as in the real-time loop: read the sensor (noise, 16-bit ADC), compute the
error and the controller output, then write the command through DAC, amplifier (range and slew
limits), Bouc-Wen operator and the linear dynamics (:mod:`piezostage.stage._kernel`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from .._errors import ParameterError
from .._validate import check_choice
from ..hysteresis import BoucWenParameters
from ..hysteresis._bouc_wen import _DU_MAX, hysteresis_step, inverse_voltage
from ..stage._kernel import output, sensor_reading, stage_step
from ._discrete import DiscretePI, Notch

__all__ = ["ANTI_WINDUP", "LoopSettings", "SeriesInverse", "run_closed_loop"]

ANTI_WINDUP = ("back-calculation", "clamping", "none")
_AW_CODE = {"none": 0, "back-calculation": 1, "clamping": 2}
_BLOCK = 50_000
# layout of the controller parameter vector
(C_KP, C_KI1, C_KI0, C_AW, C_AWG, C_ULO, C_UHI) = range(7)
# controller state: integrator (V), previous filtered error (m), the series inverse's model
# state: Bouc-Wen h (m) and play output (V)
(S_I, S_EPREV, S_HM, S_QM) = range(4)
# layout of the series inverse's vector: on (0/1), Bouc-Wen d, alpha, beta, gamma, n (model),
# sub-step, play, volts of PI output to metres of x_h
(F_ON, F_D, F_ALPHA, F_BETA, F_GAMMA, F_N, F_DU, F_PLAY, F_GAIN) = range(9)


@dataclass(frozen=True)
class LoopSettings:
    """Discrete controller of the loop.

    Attributes
    ----------
    pi : DiscretePI
    anti_windup : {"back-calculation", "clamping", "none"}
        Back-calculation feeds ``(Ts / Tt) (u_sat - u)`` back into the integrator with the
        tracking time ``Tt = tracking_time`` (default ``Ti = kp / ki``, at least ``Ts``);
        clamping stops integrating while the command saturates and the error drives it further.
    tracking_time : float or None
        Tt, s.
    notches : tuple of Notch
        Up to two, on the command (PI output plus feedforward) before the amplifier.
    u_min, u_max : float
        The controller's command limits, V (the amplifier's range).
    """

    pi: DiscretePI
    anti_windup: str = "back-calculation"
    tracking_time: float | None = None
    notches: tuple[Notch, ...] = field(default_factory=tuple)
    u_min: float = 0.0
    u_max: float = 150.0

    def __post_init__(self) -> None:
        check_choice("anti_windup", self.anti_windup, ANTI_WINDUP)
        if len(self.notches) > 2:
            raise ParameterError("notches", len(self.notches), "at most 2 notch filters")
        if not self.u_max > self.u_min:
            raise ParameterError("u_max", self.u_max, f"> u_min = {self.u_min:g} V", unit="V")
        if self.tracking_time is not None and not self.tracking_time > 0:
            raise ParameterError("tracking_time", self.tracking_time, "> 0", unit="s")

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """(controller vector, notch coefficient rows (b0, b1, b2, a1, a2))."""
        pi = self.pi
        ts = pi.sample_time
        if self.tracking_time is not None:
            tt = self.tracking_time
        else:  # Ti = kp / ki; a P-only controller has no integrator to track
            tt = pi.kp / pi.ki if pi.ki > 0 else ts
        tt = max(tt, ts)
        cv = np.array([pi.kp, pi.ki * ts * pi.w1, pi.ki * ts * pi.w0,
                       float(_AW_CODE[self.anti_windup]), ts / tt, self.u_min, self.u_max])
        nb = np.zeros((len(self.notches), 5))
        for i, nt in enumerate(self.notches):
            nb[i] = (nt.b[0], nt.b[1], nt.b[2], nt.a[1], nt.a[2])
        return cv, nb


@numba.njit(cache=True, error_model="numpy")
def _loop(r_loop, u_ff, noise, A, B, C, band, pv, x, st, cv, cs, nb, ns, fv,
          u_out, y_true, y_meas):
    kp, ki1, ki0 = cv[C_KP], cv[C_KI1], cv[C_KI0]
    aw, awg, ulo, uhi = int(cv[C_AW]), cv[C_AWG], cv[C_ULO], cv[C_UHI]
    integ, e_prev, hm, qm = cs[S_I], cs[S_EPREV], cs[S_HM], cs[S_QM]
    series = fv[F_ON] != 0.0
    fd, fa, fb, fg, fn, fdu, fr, fk = (fv[F_D], fv[F_ALPHA], fv[F_BETA], fv[F_GAMMA], fv[F_N],
                                       fv[F_DU], fv[F_PLAY], fv[F_GAIN])
    h, u_prev, q = st[0], st[1], st[2]
    m = nb.shape[0]
    work = np.empty_like(x)
    for k in range(r_loop.shape[0]):
        yt = output(x, C)
        ym = sensor_reading(yt, noise[k], pv)
        e = r_loop[k] - ym
        i_new = integ + ki1 * e + ki0 * e_prev
        if series:
            # u_ff holds the x_h target; the PI output shifts it, the inverse gives the voltage
            v = inverse_voltage(u_ff[k] + fk * (kp * e + i_new), hm, qm, fd, fa, fb, fg, fn,
                                fdu, fr, ulo, uhi)
        else:
            v = kp * e + i_new + u_ff[k]
        uc = v
        if uc < ulo:
            uc = ulo
        elif uc > uhi:
            uc = uhi
        if aw == 1:
            i_new += awg * (uc - v)
        elif aw == 2 and uc != v and (v - uc) * e > 0.0:
            i_new = integ
        if series:  # the model follows the voltage actually commanded
            hm, qm = hysteresis_step(hm, qm, uc, fd, fa, fb, fg, fn, fdu, fr)
        # notches after the controller's limiter, so that saturated commands are smoothed too
        for j in range(m):  # biquads, transposed direct form II
            o = nb[j, 0] * uc + ns[j, 0]
            ns[j, 0] = nb[j, 1] * uc - nb[j, 3] * o + ns[j, 1]
            ns[j, 1] = nb[j, 2] * uc - nb[j, 4] * o
            uc = o
        integ = i_new
        e_prev = e
        u_prev, h, q = stage_step(x, h, q, u_prev, uc, A, B, band, pv, work)
        u_out[k] = u_prev
        y_true[k] = yt
        y_meas[k] = ym
    cs[S_I], cs[S_EPREV], cs[S_HM], cs[S_QM] = integ, e_prev, hm, qm
    st[0], st[1], st[2] = h, u_prev, q


@dataclass(frozen=True)
class SeriesInverse:
    """The Bouc-Wen inverse in series with the PI (the loop's actuator linearised).

    The loop's ``u_ff`` is then the target of the hysteretic displacement ``x_h`` (m); each
    sample the PI output (V) adds ``gain * u_pi`` to it and the inverse, whose model state
    follows the commanded voltage, gives the command:
    ``u = H^-1(x_ff + gain * u_pi)``. ``gain`` (m/V) is chosen so that the linearised actuator
    has the design plant's DC gain.

    Attributes
    ----------
    params : BoucWenParameters
    play : float
        V.
    h0, q0 : float
        Initial model state (m) and play output (V).
    gain : float
        m/V.
    """

    params: BoucWenParameters
    play: float
    h0: float
    q0: float
    gain: float

    def packed(self) -> tuple[np.ndarray, tuple[float, float]]:
        """(inverse vector, initial (h, q)) for the compiled loop."""
        b = self.params
        fv = np.array([1.0, b.d, b.alpha, b.beta, b.gamma, b.n, _DU_MAX, self.play, self.gain])
        return fv, (self.h0, self.q0)


def run_closed_loop(stage, r_loop: np.ndarray, u_ff: np.ndarray, settings: LoopSettings, *,
                    seed: int = 0, series_inverse: SeriesInverse | None = None,
                    progress=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the compiled loop on the virtual stage from rest.

    Parameters
    ----------
    stage : VirtualStage
    r_loop : ndarray
        The loop's reference, m (the ZPETC-filtered reference when ZPETC is on).
    u_ff : ndarray
        Feedforward voltage added to the PI output, V (zeros without feedforward); with
        ``series_inverse``, the target of the hysteretic displacement, m.
    settings : LoopSettings
    seed : int
        Seed of the measurement noise (the stream :meth:`VirtualStage.noise` gives).
    series_inverse : SeriesInverse, optional
        Put the Bouc-Wen inverse in series with the PI instead of adding ``u_ff``.
    progress : callable, optional
        ``progress(done, total)`` after each block of samples.

    Returns
    -------
    u, y_true, y_meas : ndarray
        Stack voltage (V), true and measured displacement (m).
    """
    r = np.ascontiguousarray(r_loop, dtype=float)
    f = np.ascontiguousarray(u_ff, dtype=float)
    if r.shape != f.shape or r.ndim != 1:
        raise ParameterError("u_ff", f"shape {f.shape}", f"the reference's shape {r.shape}")
    n = r.size
    A, B, C, band, pv = stage.kernel_arrays()
    x, st = stage.initial_state()
    cv, nb = settings.packed()
    cs = np.zeros(4)
    if series_inverse is None:
        fv = np.zeros(9)  # F_ON = 0: the loop adds u_ff
    else:
        fv, (cs[S_HM], cs[S_QM]) = series_inverse.packed()
    ns = np.zeros((nb.shape[0], 2))
    rng = np.random.default_rng(seed)
    u = np.empty(n)
    y_true = np.empty(n)
    y_meas = np.empty(n)
    noise = np.empty(min(n, _BLOCK))
    for k0 in range(0, n, _BLOCK):
        k1 = min(n, k0 + _BLOCK)
        w = noise[: k1 - k0]
        rng.standard_normal(out=w)
        w *= stage.params.noise_rms
        _loop(r[k0:k1], f[k0:k1], w, A, B, C, band, pv, x, st, cv, cs, nb, ns, fv,
              u[k0:k1], y_true[k0:k1], y_meas[k0:k1])
        if progress is not None:
            progress(k1, n)
    return u, y_true, y_meas

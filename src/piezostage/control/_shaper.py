"""Input shaping of the tracking reference: ZV and ZVD shapers (Singer & Seering 1990).

The zero-vibration (ZV) and zero-vibration-derivative (ZVD) shapers are built from a lightly
damped pole pair of the design model.

A shaper convolves the reference with impulses ``A_i`` at times ``t_i`` chosen so that the
residual vibration of a second-order mode ``(omega_n, zeta)`` after a step is zero (ZV), and
also its derivative with respect to ``omega_n`` (ZVD, robust to a shifted resonance)::

    K = exp(-zeta pi / sqrt(1 - zeta^2)),  T_d / 2 = pi / (omega_n sqrt(1 - zeta^2))
    ZV:  A = (1, K) / (1 + K),               t = (0, T_d / 2)
    ZVD: A = (1, 2K, K^2) / (1 + K)^2,       t = (0, T_d / 2, T_d)

Commercial nanopositioning controllers shape the setpoint this way so that a sharp corner
does not excite the stage's resonance. The tracking reference is known in advance (ZPETC
already uses preview), so the shaped reference is advanced by the impulses' centroid
``sum A_i t_i``: its low-frequency phase is zero, and on a 1 Hz sine it differs from the
reference by about ``(2 pi f)^2 var(t) / 2`` (1e-5 relative for ZVD at 132 Hz).

Delays that are not a whole number of samples are split linearly between the two neighbouring
samples (the shaper's discrete realisation).

Zero-phase shapers (``phase="zero"``). The centroid-advanced ZVD still moves a step in three
sub-steps spread over ``[-3.3, +4.3]`` ms around the corner (its impulses are not symmetric),
and a sub-step is a corner that the ZPETC and the feedforward inverse must follow. A previewed
reference needs neither: the shaper may be any time-symmetric impulse train that cancels the
mode. ``A(s) = a e^{s T/2} + b + a e^{-s T/2} = 2 a cosh(s T/2) + b`` vanishes at the mode's
pole ``s = -zeta omega_n + j omega_d`` for ``T = T_d`` and ``b = 2 a cosh(zeta pi / sqrt(1 -
zeta^2))`` (ZV, zero phase; for ``zeta = 0`` it is ``(1/4, 1/2, 1/4)``), and its square (five
impulses over ``+-T_d``) is the zero-phase ZVD (double zero: robust to a shifted resonance).
The impulse train is then smoothed by a Hann window of ``T_d / 4`` (symmetric, unit sum): the
reference becomes continuous, so the inverses get a bounded voltage at the corners (the window
is short beside the resonance period, so the cancellation is kept exactly: the Hann only
multiplies ``A(s)``). The shaped reference is symmetric about each corner; for the staircase of
Fig. 3.21 its deviation from the sharp staircase costs 0.027 % of VAF with ZV instead of the
centroid ZVD's 0.036 % (``tests/control/test_control_shaper.py``).
"""

from __future__ import annotations

import control as ct
import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_positive, check_range

__all__ = ["SHAPERS", "SHAPER_PHASES", "InputShaper", "input_shaper", "lightly_damped_pair", "residual_vibration"]

SHAPERS = ("none", "zv", "zvd")
SHAPER_PHASES = ("centroid", "zero")
_SMOOTHING_FRACTION = 0.25  # Hann window of the zero-phase shaper: T_d / 4


@frozen
class InputShaper:
    """A ZV or ZVD shaper.

    Attributes
    ----------
    kind : {"zv", "zvd"}
        The shaper.
    frequency : float
        Natural frequency of the shaped mode, Hz.
    damping : float
        Its damping ratio.
    amplitudes : ndarray
        ``A_i``, summing to 1 (unit DC gain).
    times : ndarray
        ``t_i``, s (from 0 for ``phase="centroid"``; centred on 0 for ``"zero"``).
    sample_time : float
        s.
    taps : ndarray
        The discrete FIR (impulses split between neighbouring samples), summing to 1.
    advance_steps : int
        Preview applied, samples: the rounded centroid ``sum A_i t_i / Ts`` (``"centroid"``),
        the centre tap (``"zero"``).
    phase : {"centroid", "zero"}
        Singer & Seering's causal impulses advanced by their centroid, or a time-symmetric
        impulse train smoothed by a Hann window (module docstring).
    smoothing : float
        Length of the Hann window, s (0 for ``"centroid"``).
    """

    kind: str
    frequency: float
    damping: float
    amplitudes: np.ndarray
    times: np.ndarray
    sample_time: float
    taps: np.ndarray
    advance_steps: int
    phase: str = "centroid"
    smoothing: float = 0.0

    def apply(self, r: np.ndarray) -> np.ndarray:
        """Shape a reference, advanced by ``advance_steps`` samples (preview).

        Parameters
        ----------
        r : array_like
            Reference, 1-D, one sample per ``sample_time`` (m); taken as held at ``r[0]``
            before the record and at ``r[-1]`` after it.

        Returns
        -------
        ndarray
            The shaped reference, same length and unit as ``r``.
        """
        r = np.asarray(r, dtype=float)
        n, m, a = r.size, self.taps.size, self.advance_steps
        padded = np.concatenate([np.full(m, r[0]), r, np.full(a, r[-1])])
        y = np.convolve(padded, self.taps)[m: m + n + a]
        return np.ascontiguousarray(y[a: a + n])

    def info(self) -> dict:
        """Summarise the shaper for a JSON report.

        Returns
        -------
        dict
            ``kind``, ``phase``, ``frequency`` (Hz), ``damping``, ``amplitudes``, ``times``
            (s), ``smoothing`` (s) and ``advance_steps`` (samples).
        """
        return {"kind": self.kind, "phase": self.phase, "frequency": self.frequency,
                "damping": self.damping, "amplitudes": self.amplitudes.tolist(),
                "times": self.times.tolist(), "smoothing": self.smoothing,
                "advance_steps": self.advance_steps}


def lightly_damped_pair(plant: ct.TransferFunction) -> tuple[float, float]:
    """Find the continuous plant's least damped complex pole pair.

    Parameters
    ----------
    plant : control.TransferFunction
        Continuous plant u [V] -> x [m].

    Returns
    -------
    omega_n : float
        Natural frequency of the pair, rad/s.
    zeta : float
        Its damping ratio.

    Raises
    ------
    ParameterError
        If the plant has no complex pole pair.
    """
    poles = np.asarray(ct.poles(plant), dtype=complex)
    pairs = poles[poles.imag > 0]
    if pairs.size == 0:
        raise ParameterError("plant", "no complex pole pair",
                             "a model with a lightly damped resonance to shape for")
    s = pairs[np.argmin(-pairs.real / np.abs(pairs))]
    return float(abs(s)), float(-s.real / abs(s))


def input_shaper(kind: str, omega_n: float, zeta: float, *,
                 sample_time: float = 1e-4, phase: str = "centroid") -> InputShaper:
    """Design a ZV or ZVD shaper for a mode (see the module docstring).

    Parameters
    ----------
    kind : {"zv", "zvd"}
        Zero vibration, or zero vibration and zero derivative (robust to a shifted resonance).
    omega_n : float
        Natural frequency of the mode, rad/s, below Nyquist (``pi / sample_time``).
    zeta : float
        Damping ratio of the mode, in [0, 1).
    sample_time : float
        s (> 0).
    phase : {"centroid", "zero"}
        ``"centroid"``: Singer & Seering's impulses, advanced by their centroid.
        ``"zero"``: the time-symmetric impulse train that cancels the mode (ZV: three
        impulses at ``-T_d/2, 0, T_d/2``; ZVD: its square), smoothed by a Hann window of
        ``T_d / 4``, advanced by its half-length (module docstring).

    Returns
    -------
    InputShaper
        The impulses and their discrete FIR realisation.

    Examples
    --------
    A ZVD shaper for the stage's 132.17 Hz resonance (damping 0.086) leaves no residual
    vibration of that mode and has unit DC gain:

    >>> import numpy as np
    >>> from piezostage.control import input_shaper, residual_vibration
    >>> w = 2 * np.pi * 132.17
    >>> s = input_shaper("zvd", w, 0.086, sample_time=1e-4)
    >>> [round(float(a), 4) for a in s.amplitudes]
    [0.3219, 0.4909, 0.1872]
    >>> round(residual_vibration(s.amplitudes, s.times, w, 0.086), 12), round(s.taps.sum(), 12)
    (0.0, 1.0)
    """
    check_choice("shaper", kind, ("zv", "zvd"))
    check_choice("shaper_phase", phase, SHAPER_PHASES)
    check_positive("omega_n", omega_n, unit="rad/s")
    check_range("zeta", zeta, 0.0, 1.0, high_open=True)
    check_positive("sample_time", sample_time, unit="s")
    if omega_n * sample_time >= np.pi:
        raise ParameterError("omega_n", omega_n, f"< pi / Ts = {np.pi / sample_time:.6g} "
                             "(below Nyquist)", unit="rad/s")
    root = np.sqrt(1.0 - zeta * zeta)
    k = float(np.exp(-zeta * np.pi / root))
    half = np.pi / (omega_n * root)
    if phase == "zero":
        return _zero_phase_shaper(kind, omega_n, zeta, half, sample_time)
    if kind == "zv":
        amps = np.array([1.0, k]) / (1.0 + k)
        times = np.array([0.0, half])
    else:
        amps = np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2
        times = np.array([0.0, half, 2.0 * half])
    taps = _fir(amps, times / sample_time)
    advance = int(round(float(np.dot(amps, times)) / sample_time))
    return InputShaper(kind=kind, frequency=omega_n / (2 * np.pi), damping=zeta,
                       amplitudes=amps, times=times, sample_time=sample_time, taps=taps,
                       advance_steps=advance)


def _fir(amps: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Realise impulses at ``pos`` samples (>= 0), splitting each between its neighbours."""
    taps = np.zeros(int(np.floor(pos[-1])) + 2)
    for a, x in zip(amps, pos, strict=True):
        i = int(np.floor(x))
        taps[i] += a * (1.0 + i - x)
        taps[i + 1] += a * (x - i)
    return np.trim_zeros(taps, "b")


def _zero_phase_shaper(kind: str, omega_n: float, zeta: float, half: float,
                       sample_time: float) -> InputShaper:
    """Build the time-symmetric shaper of the module docstring, smoothed by a Hann window."""
    c = float(np.cosh(zeta * omega_n * half))  # cosh(zeta pi / sqrt(1 - zeta^2))
    zv = np.array([1.0, 2.0 * c, 1.0]) / (2.0 + 2.0 * c)
    if kind == "zv":
        amps, times = zv, np.array([-half, 0.0, half])
    else:
        amps, times = np.convolve(zv, zv), np.array([-2.0, -1.0, 0.0, 1.0, 2.0]) * half
    # the impulses split symmetrically about the centre sample, so the FIR stays symmetric
    span = times[-1] / sample_time
    centre = int(np.ceil(span))
    taps = _fir(amps, times / sample_time + centre)
    taps = np.concatenate([taps, np.zeros(2 * centre + 1 - taps.size)])
    taps = 0.5 * (taps + taps[::-1])
    n = max(1, int(round(_SMOOTHING_FRACTION * 2.0 * half / sample_time)))
    n += 1 - n % 2  # odd: a centre sample
    window = np.hanning(n + 2)[1:-1]
    taps = np.convolve(taps, window / window.sum())
    return InputShaper(kind=kind, frequency=omega_n / (2 * np.pi), damping=zeta,
                       amplitudes=amps, times=times, sample_time=sample_time,
                       taps=taps / taps.sum(), advance_steps=(taps.size - 1) // 2,
                       phase="zero", smoothing=n * sample_time)


def residual_vibration(amplitudes, times, omega_n: float, zeta: float) -> float:
    """Compute the residual vibration of a mode after an impulse train.

    Singer & Seering's V, relative to a single unit impulse:
    ``|sum A_i exp(zeta omega_n t_i) exp(j omega_d t_i)| / sum A_i``.

    Parameters
    ----------
    amplitudes : array_like
        Impulse amplitudes ``A_i`` (dimensionless).
    times : array_like
        Impulse times ``t_i``, s.
    omega_n : float
        Natural frequency of the mode, rad/s.
    zeta : float
        Damping ratio of the mode, in [0, 1).

    Returns
    -------
    float
        V, dimensionless: 0 for no residual vibration, 1 for that of a single impulse.
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    wd = omega_n * np.sqrt(1.0 - zeta * zeta)
    return float(abs(np.sum(a * np.exp(zeta * omega_n * t) * np.exp(1j * wd * t))) / a.sum())

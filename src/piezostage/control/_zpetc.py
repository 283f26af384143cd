"""Zero Phase Error Tracking Control (thesis 3.6, Eq. 3.9-3.11; Tomizuka 1987).

For a stable discrete closed loop ``G_cl(z^-1) = z^-d B(z^-1) / A(z^-1)`` split the zeros of
``B = B^a B^u`` into acceptable ones ``B^a`` (cancelled by poles of the filter) and unacceptable
ones ``B^u`` (outside or on the unit circle; optionally also those with ``|z| >= zero_radius``
or within ``minus_one_margin`` of ``z = -1``, or whose equivalent continuous zero is damped
below ``zero_damping``: zeros whose cancellation would ring). The filter::

    G_zpetc(z) = z^d A(z^-1) B^u(z) / (B^a(z^-1) B^u(1)^2)

makes ``G_zpetc G_cl = B^u(z) B^u(z^-1) / B^u(1)^2 = |B^u(e^{jw})|^2 / B^u(1)^2``: real and
non-negative at every frequency (zero phase) and 1 at DC. ``B^u(z)`` is ``B^u(z^-1)`` with
``z^-1 -> z``; writing ``B^u(z) = z^s B^u_rev(z^-1)`` (``s`` unacceptable zeros, reversed
coefficients) gives a causal filter and a preview of ``p = d + s`` samples::

    G_zpetc(z) = z^p num(z^-1) / den(z^-1),  num = A B^u_rev / (b0 B^u(1)^2),  den = B^a / b0

The preview is available because the reference is known in advance (it is precomputed).

Eq. (3.12)/(3.13) as printed are unusable (see the spec README); the closed loop is recomputed
from the plant and the PI (:func:`~piezostage.control.closed_loop`).

References
----------
M. Tomizuka, "Zero phase error tracking algorithm for digital control", J. Dyn. Syst. Meas.
Control 109 (1987) 65-68.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive, check_range
from ._discrete import loop_poles

__all__ = ["ZPETC", "zero_damping_ratio", "zpetc"]


@frozen
class ZPETC:
    """A ZPETC filter ``G_zpetc(z) = z^preview_steps num(z^-1) / den(z^-1)``.

    Attributes
    ----------
    num, den : ndarray
        Ascending powers of z^-1, ``den[0] = 1``.
    preview_steps : int
        p, samples of preview (the filter output at k uses the reference up to k + p).
    unacceptable_zeros : ndarray
        Zeros of the closed loop left uncancelled (complex).
    cancelled_zeros : ndarray
        Zeros cancelled by the filter's poles.
    delay : int
        d, the closed loop's pure delay in samples.
    sample_time : float
        s.
    loop_num, loop_den : ndarray
        The closed loop it was designed for (ascending powers of z^-1).
    """

    num: np.ndarray
    den: np.ndarray
    preview_steps: int
    unacceptable_zeros: np.ndarray
    cancelled_zeros: np.ndarray
    delay: int
    sample_time: float
    loop_num: np.ndarray
    loop_den: np.ndarray

    def frequency_response(self, frequency: np.ndarray) -> np.ndarray:
        """Evaluate the filter on the unit circle, preview included.

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz (any shape).

        Returns
        -------
        ndarray
            ``G_zpetc(e^{j 2 pi f Ts})``, complex, the shape of ``frequency`` (m/m).
        """
        f = np.asarray(frequency, dtype=float)
        zinv = np.exp(-2j * np.pi * f * self.sample_time)
        return _freqz(self.num, self.den, f, self.sample_time) * zinv ** (-self.preview_steps)

    def loop_response(self, frequency: np.ndarray) -> np.ndarray:
        """Evaluate the closed loop the filter was designed for on the unit circle.

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz (any shape).

        Returns
        -------
        ndarray
            ``G_cl(e^{j 2 pi f Ts})``, complex, the shape of ``frequency`` (m/m).
        """
        return _freqz(self.loop_num, self.loop_den, np.asarray(frequency, dtype=float),
                      self.sample_time)

    def apply(self, reference: np.ndarray) -> np.ndarray:
        """Filter a whole reference with preview: ``out[k] = F(r)[k + p]``.

        The reference is taken as held at ``r[0]`` before the record (the filter starts in
        its steady state there) and at ``r[-1]`` for the ``p`` samples after it.

        Parameters
        ----------
        reference : array_like
            Reference position, 1-D, non-empty, one sample per ``sample_time`` (m).

        Returns
        -------
        ndarray
            The filtered reference (the closed loop's input), same length and unit.
        """
        r = np.ascontiguousarray(reference, dtype=float)
        if r.ndim != 1 or r.size == 0:
            raise ParameterError("reference", f"array of shape {r.shape}", "a non-empty 1-D array")
        p = self.preview_steps
        ext = np.concatenate([r, np.full(p, r[-1])])
        if max(self.num.size, self.den.size) == 1:
            out = ext * (self.num[0] / self.den[0])
        else:
            zi = scipy.signal.lfilter_zi(self.num, self.den) * r[0]
            out, _ = scipy.signal.lfilter(self.num, self.den, ext, zi=zi)
        return out[p:]


def _freqz(b: np.ndarray, a: np.ndarray, f: np.ndarray, ts: float) -> np.ndarray:
    # B(z^-1) / A(z^-1) on the unit circle at f (Hz), any shape; worN as a float array (an int
    # would be read as a number of points)
    w = (2.0 * np.pi * ts) * np.ravel(f)
    _, h = scipy.signal.freqz(b, a, worN=w)
    return np.asarray(h, dtype=complex).reshape(np.shape(f))


def zero_damping_ratio(zeros: np.ndarray) -> np.ndarray:
    """Damping ratio of the continuous zeros equivalent to discrete ones, ``s = ln(z) / Ts``.

    Parameters
    ----------
    zeros : array_like
        Discrete zeros z (complex, any shape, non-zero).

    Returns
    -------
    ndarray
        ``zeta = -Re(s) / |s| = -ln|z| / sqrt(ln|z|^2 + arg(z)^2)``, dimensionless, the shape
        of ``zeros``: 1 for a real zero in (0, 1), negative outside the unit circle, 0 on it,
        small near z = -1 (``arg z = pi``); independent of Ts. A zero at z = 1 (s = 0) has
        no damping ratio: NaN.
    """
    z = np.asarray(zeros, dtype=complex)
    lr, ang = np.log(np.abs(z)), np.angle(z)
    mag = np.hypot(lr, ang)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mag > 0.0, -lr / np.where(mag > 0.0, mag, 1.0), np.nan)


def zpetc(
    num: np.ndarray,
    den: np.ndarray,
    *,
    sample_time: float = 1e-4,
    zero_radius: float = 1.0,
    minus_one_margin: float = 0.0,
    zero_damping: float = 0.0,
) -> ZPETC:
    """Design a ZPETC filter for a stable discrete closed loop.

    Parameters
    ----------
    num, den : array_like
        Closed loop ``G_cl`` in ascending powers of z^-1 (``num = [0, ..., 0, b0, b1, ...]``,
        the leading zeros being the delay ``d``; ``den = [1, a1, ...]``).
    sample_time : float
        s.
    zero_radius : float
        Zeros with ``|z| >= zero_radius`` are unacceptable (not cancelled). 1 is Tomizuka's
        rule; a smaller value also keeps lightly damped zeros out of the filter's poles.
    minus_one_margin : float
        Zeros with ``|z + 1| < minus_one_margin`` are unacceptable too (0: off).
    zero_damping : float
        Zeros whose equivalent continuous zero ``s = ln(z) / Ts`` has a damping ratio below
        this (:func:`zero_damping_ratio`) are unacceptable too, dimensionless in [0, 1] (0:
        off): Tomizuka's "zeros the designer does not want to cancel", lightly damped ones,
        and those near z = -1. The zero-phase factor ``|B^u(e^{jw})|^2 / B^u(1)^2`` of a
        lightly damped pair well below Nyquist is small near the pair and large above it
        (docs/control.md, "ZPETC").

    Returns
    -------
    ZPETC
        The filter, its preview and the split of the loop's zeros.

    Raises
    ------
    ParameterError
        ``den[0] = 0`` (a non-causal loop), a zero numerator, an unstable loop, or an
        unacceptable zero at z = 1 (no DC gain to normalise).

    Examples
    --------
    A closed loop with one sample of delay and a zero at z = -2 (outside the unit circle, so
    not cancelled): the preview is 2 samples and ``G_zpetc G_cl`` is real (zero phase) and 1
    at DC.

    >>> import numpy as np
    >>> from piezostage.control import zpetc
    >>> g = zpetc([0.0, 0.5 / 3, 1.0 / 3], [1.0, -0.5], sample_time=1e-4)
    >>> g.preview_steps, [complex(z) for z in g.unacceptable_zeros]
    (2, [(-2+0j)])
    >>> f = np.array([0.0, 100.0, 1000.0])                      # Hz
    >>> h = g.frequency_response(f) * g.loop_response(f)
    >>> bool(np.all(np.abs(h.imag) < 1e-12)), round(float(h[0].real), 12)
    (True, 1.0)
    """
    check_positive("sample_time", sample_time, unit="s")
    check_range("zero_radius", zero_radius, 0.0, 1.0, low_open=True)
    check_range("minus_one_margin", minus_one_margin, 0.0, 2.0)
    check_range("zero_damping", zero_damping, 0.0, 1.0)
    b = np.atleast_1d(np.asarray(num, dtype=float))
    a = np.atleast_1d(np.asarray(den, dtype=float))
    if b.ndim != 1 or a.ndim != 1 or not (np.all(np.isfinite(b)) and np.all(np.isfinite(a))):
        raise ParameterError("num, den", (b.tolist(), a.tolist()), "finite 1-D coefficient lists")
    if a.size == 0 or a[0] == 0.0:
        raise ParameterError("den", a.tolist(), "den[0] != 0 (a causal loop: y_k must not depend "
                             "on future inputs)")
    a = np.trim_zeros(a, "b")
    b = b / a[0]
    a = a / a[0]
    nz = np.flatnonzero(b != 0.0)
    if nz.size == 0:
        raise ParameterError("num", b.tolist(), "a non-zero numerator")
    d = int(nz[0])
    B = np.trim_zeros(b[d:], "b")
    poles = loop_poles(a)
    if poles.size and np.max(np.abs(poles)) >= 1.0:
        worst = poles[np.argmax(np.abs(poles))]
        raise ParameterError("den", a.tolist(), f"a stable closed loop (pole at z = {worst:.5g}, "
                             f"|z| = {abs(worst):.5g} >= 1)")
    b0 = B[0]
    zeros = np.roots(B) if B.size > 1 else np.array([], dtype=complex)
    bad = (np.abs(zeros) >= zero_radius) | (np.abs(zeros + 1.0) < minus_one_margin)
    if zero_damping > 0.0 and zeros.size:
        bad |= zero_damping_ratio(zeros) < zero_damping
    zu, za = zeros[bad], zeros[~bad]
    Bu = np.real(np.poly(zu)) if zu.size else np.array([1.0])  # monic in z^-1: prod (1 - z_i z^-1)
    Ba = np.real(np.poly(za)) if za.size else np.array([1.0])
    bu1 = float(np.sum(Bu))
    if abs(bu1) < 1e-12:
        raise ParameterError("num", b.tolist(), "a loop without a zero at z = 1 (its DC gain "
                             "would be 0)")
    s = Bu.size - 1
    fnum = np.convolve(a, Bu[::-1]) / (b0 * bu1 * bu1)
    return ZPETC(num=fnum, den=Ba, preview_steps=d + s, unacceptable_zeros=zu,
                 cancelled_zeros=za, delay=d, sample_time=float(sample_time),
                 loop_num=b, loop_den=a)

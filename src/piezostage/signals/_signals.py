"""Test and reference signals of the thesis, sampled on a uniform grid.

- :func:`log_chirp`: logarithmic chirp for identification, 1 to 150 Hz over 300 s (thesis 3.2);
  :class:`LogChirp` makes it block by block.
- :func:`triangle`: the triangle test of Fig. 3.10 for Bouc-Wen identification (thesis 3.4).
- :func:`staircase`: the staircase with sharp corners of Fig. 3.21 (thesis 3.7).
- :func:`sine`: the 1 Hz sine, 0 to 150 um (thesis 3.7; 150 um peak to peak, see the spec).
- :func:`step`: the 120 V step of the model validation (thesis 3.2, Fig. 3.7).
- :func:`multisine`: a random-phase multisine on the FFT grid (beyond the thesis).

Each returns a :class:`Signal`. Values are in the unit the caller chooses (V for stack voltage,
m for a position reference); ``amplitude`` is half the peak-to-peak range for periodic signals
and the height for steps and staircases.
"""

from __future__ import annotations

from dataclasses import field

import numpy as np

from .._errors import ParameterError
from .._frozen import DeferredArray, frozen
from .._validate import check_finite, check_integer, check_positive, check_range, check_samples

__all__ = ["LogChirp", "Signal", "UniformGrid", "log_chirp", "multisine", "sine", "staircase", "step", "triangle"]

DEFAULT_SAMPLE_TIME = 1e-4


@frozen
class UniformGrid:
    """The sample times ``k * sample_time``, ``k = 0 .. n - 1``, made when first called.

    A :class:`Signal`'s (or a tracking result's) ``t`` may hold one instead of the array: a
    long record's time axis is 8 bytes per sample of fresh memory that most callers never
    read. Calling it gives exactly what :func:`numpy.arange` times ``sample_time`` gives.

    Parameters
    ----------
    n : int
        Number of samples.
    sample_time : float
        Sample period, s.
    """

    n: int
    sample_time: float

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 0:
            raise ParameterError("n", self.n, "an integer number of samples >= 0")
        check_positive("sample_time", self.sample_time, unit="s")

    def __call__(self) -> np.ndarray:
        """Give the sample times, s."""
        t = np.arange(self.n, dtype=np.float64)  # in place: no int64 temporary (same values)
        t *= self.sample_time
        return t


@frozen
class Signal:
    """A sampled signal.

    Attributes
    ----------
    t : ndarray
        Sample times from 0, s (given as an array, or as a :class:`UniformGrid` that makes
        it when first read).
    values : ndarray
        Samples, in ``unit``.
    name : str
        What made it (``"chirp"``, ``"triangle"``, ...).
    unit : str
        Unit of ``values`` (``"V"`` by default; the caller's choice).
    info : dict
        The parameters the signal was made with.

    Examples
    --------
    >>> from piezostage.signals import step
    >>> s = step(amplitude=120.0, step_time=0.1, duration=0.5)
    >>> len(s), s.sample_time, s.values[999], s.values[1000]
    (5000, 0.0001, 0.0, 120.0)
    """

    t: np.ndarray = DeferredArray()
    values: np.ndarray
    name: str
    unit: str = "V"
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        grid = DeferredArray.stored(self, "t")
        if isinstance(grid, UniformGrid) and grid.n != np.size(self.values):
            raise ParameterError("t", f"a grid of {grid.n} samples",
                                 f"{np.size(self.values)} samples, as many as values")

    @property
    def sample_time(self) -> float:
        """Sample period, s (NaN for a single sample)."""
        grid = DeferredArray.stored(self, "t")
        if isinstance(grid, UniformGrid):  # t[1] - t[0] is exactly the grid's sample time
            return float(grid.sample_time) if grid.n > 1 else float("nan")
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else float("nan")

    def __len__(self) -> int:
        return int(self.values.size)


def _grid(duration: float, sample_time: float, *, name: str = "duration",
          value: float | None = None) -> np.ndarray:
    """Sample times of a signal of ``duration`` s.

    ``name``/``value`` are what the user set (the duration, or a dwell it is made of), blamed
    when it is too short or too long.
    """
    return UniformGrid(_samples(duration, sample_time, name=name, value=value), sample_time)()


def _samples(duration: float, sample_time: float, *, name: str = "duration",
             value: float | None = None) -> int:
    """Return the number of samples of a signal of ``duration`` s (checked as in :func:`_grid`)."""
    value = duration if value is None else value
    check_positive(name, value, unit="s")
    check_positive("sample_time", sample_time, unit="s")
    n = int(round(duration / sample_time))
    if n < 2:
        raise ParameterError(name, value, f">= 2 samples of {sample_time:g} s in all", unit="s")
    check_samples(name, value, n)
    return n


def _check_band(f0: float, f1: float, sample_time: float, duration: float) -> None:
    nyquist = 0.5 / sample_time
    check_range("f1", f1, 0.0, nyquist, unit="Hz", low_open=True, high_open=True)
    check_range("f0", f0, 1.0 / duration, f1, unit="Hz", high_open=True)


def log_chirp(
    *,
    f0: float = 1.0,
    f1: float = 150.0,
    duration: float = 300.0,
    amplitude: float = 50.0,
    offset: float = 75.0,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Logarithmic (exponential) chirp ``offset + amplitude sin(phi(t))`` from f0 to f1 Hz.

    Defaults are the thesis's 1 to 150 Hz in 300 s (3.2), around 75 V with +/-50 V (the thesis
    gives no amplitude); the instantaneous frequency is ``f0 (f1/f0)^(t/T)``, so each decade
    gets the same time.

    Parameters
    ----------
    f0, f1 : float
        Start and end frequencies, Hz; ``1 / duration <= f0 < f1 <`` Nyquist.
    duration : float
        Length, s.
    amplitude : float
        Half the peak-to-peak range, in the signal's unit (V for the stack voltage).
    offset : float
        Mean value, same unit.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"chirp"``; ``info`` holds the parameters.

    Examples
    --------
    >>> from piezostage.signals import log_chirp
    >>> s = log_chirp(f0=1.0, f1=100.0, duration=10.0)
    >>> float(s.values[0]), float(s.values.min()) >= 25.0, float(s.values.max()) <= 125.0
    (75.0, True, True)
    """
    chirp = LogChirp(f0=f0, f1=f1, duration=duration, amplitude=amplitude, offset=offset,
                     sample_time=sample_time)
    t = chirp.times()
    x = np.empty_like(t)
    chirp.fill(0, t.size, x, t=t)
    return Signal(t, x, "chirp", info=chirp.info)


@frozen
class LogChirp:
    """The logarithmic chirp of :func:`log_chirp`, made block by block on demand.

    A 300 s record is 3e6 samples of ``exp`` and ``sin``: a consumer that runs block by block
    (``VirtualStage.simulate(..., fill=chirp.fill)``) can make each block just ahead of its use,
    beside the computation, instead of the whole record first. The samples are those of
    :func:`log_chirp` with the same parameters, bit for bit, however the record is split.

    Parameters
    ----------
    f0, f1, duration, amplitude, offset, sample_time : float
        As in :func:`log_chirp` (Hz, s, the signal's unit, s); checked here.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.signals import LogChirp, log_chirp
    >>> c = LogChirp(f0=1.0, f1=100.0, duration=10.0)
    >>> out = np.empty(c.samples)
    >>> c.fill(0, 40_000, out[:40_000]); c.fill(40_000, c.samples, out[40_000:])
    >>> bool(np.array_equal(out, log_chirp(f0=1.0, f1=100.0, duration=10.0).values))
    True
    """

    f0: float = 1.0
    f1: float = 150.0
    duration: float = 300.0
    amplitude: float = 50.0
    offset: float = 75.0
    sample_time: float = DEFAULT_SAMPLE_TIME

    def __post_init__(self) -> None:
        n = _samples(self.duration, self.sample_time)
        _check_band(self.f0, self.f1, self.sample_time, self.duration)
        check_positive("amplitude", self.amplitude)
        check_finite("offset", self.offset)
        object.__setattr__(self, "_n", n)

    @property
    def samples(self) -> int:
        """Number of samples."""
        return self._n

    @property
    def info(self) -> dict:
        """The parameters (a :class:`Signal`'s ``info``)."""
        return dict(f0=self.f0, f1=self.f1, duration=self.duration, amplitude=self.amplitude,
                    offset=self.offset)

    @property
    def bounds(self) -> tuple[float, float]:
        """``(offset - amplitude, offset + amplitude)``: the range the samples sweep.

        The phase runs over at least ``2 pi f0 duration >= 2 pi`` (``f0 >= 1 / duration``), so
        the sine reaches both extremes to within the sampling (``amplitude (1 - cos(pi f1 Ts))``).
        """
        return (self.offset - self.amplitude, self.offset + self.amplitude)

    def times(self) -> np.ndarray:
        """Return the sample times.

        Returns
        -------
        ndarray
            Those of :func:`log_chirp`, s.
        """
        t = np.arange(self._n, dtype=np.float64)
        t *= self.sample_time
        return t

    def fill(self, k0: int, k1: int, out: np.ndarray, *, t: np.ndarray | None = None) -> None:
        """Write samples ``k0:k1`` into ``out``.

        Parameters
        ----------
        k0, k1 : int
            First and one-past-last sample, ``0 <= k0 < k1 <= samples``.
        out : ndarray
            float64, shape ``(k1 - k0,)``: receives the samples.
        t : ndarray, optional
            The record's sample times, s (:meth:`times`), if already made.
        """
        if not (0 <= k0 < k1 <= self._n) or np.shape(out) != (k1 - k0,):
            raise ParameterError("k0:k1", f"{k0}:{k1} into shape {np.shape(out)}",
                                 f"0 <= k0 < k1 <= {self._n} and out of shape (k1 - k0,)")
        # scipy.signal.chirp(t, f0, t[-1], f1, "logarithmic", phi=-90) evaluated in place (one
        # array instead of five temporaries): phase = 2 pi f0 T / ln(f1/f0) * ((f1/f0)^(t/T) - 1);
        # cos(phase - 90 deg) = sin(phase), starting at the offset with zero slope. Every step
        # is elementwise, so a block's samples are the whole record's.
        x = out
        if t is None:
            x[:] = np.arange(k0, k1, dtype=np.float64)
            x *= self.sample_time
        else:
            x[:] = t[k0:k1]
        t_end = float(self._n - 1) * self.sample_time
        k = np.log(self.f1 / self.f0)
        x *= k / t_end
        np.exp(x, out=x)
        x -= 1.0
        x *= 2.0 * np.pi * self.f0 * t_end / k
        np.sin(x, out=x)
        x *= self.amplitude
        x += self.offset


def triangle(
    *,
    amplitude: float = 75.0,
    offset: float = 75.0,
    duration: float = 4.0,
    cycles: int = 2,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Triangle wave from ``offset - amplitude`` up to ``offset + amplitude`` and back.

    The Bouc-Wen test input of Fig. 3.10: ramps of equal and opposite slope. Default: two
    cycles of 0 -> 150 -> 0 V in 4 s (a 10 kHz record of 4 s, as the GA benchmark uses).

    Parameters
    ----------
    amplitude : float
        Half the peak-to-peak range, in the signal's unit (V).
    offset : float
        Centre of the range, same unit.
    duration : float
        Length, s.
    cycles : int
        Number of periods in ``duration``, 1 to 10000.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"triangle"``, starting at its minimum.

    Examples
    --------
    >>> from piezostage.signals import triangle
    >>> s = triangle(duration=4.0, cycles=2)                # 0 -> 150 -> 0 V twice
    >>> float(s.values[0]), float(s.values[10_000]), float(s.values[20_000])
    (0.0, 150.0, 0.0)
    """
    t = _grid(duration, sample_time)
    check_positive("amplitude", amplitude)
    check_finite("offset", offset)
    cycles = check_integer("cycles", cycles, low=1, high=10_000)
    phase = (t / duration * cycles) % 1.0
    tri = 1.0 - 2.0 * np.abs(2.0 * phase - 1.0)  # -1 at the start, +1 at half period
    return Signal(t, offset + amplitude * tri, "triangle",
                  info=dict(amplitude=amplitude, offset=offset, duration=duration, cycles=cycles))


def staircase(
    *,
    amplitude: float = 120.0,
    offset: float = 0.0,
    steps: int = 4,
    dwell: float = 1.0,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Staircase with sharp corners (Fig. 3.21), up in equal steps and back down.

    ``steps`` equal steps up to ``offset + amplitude``, then back down, each level held
    ``dwell`` s. The duration is ``(2 steps + 1) dwell``: with the defaults 0, 30, 60, 90, 120,
    90, 60, 30, 0 over 9 s.

    Parameters
    ----------
    amplitude : float
        Height of the top level above ``offset``, in the signal's unit (V, or m for a
        position reference).
    offset : float
        Bottom level, same unit.
    steps : int
        Number of steps up (and down), 1 to 1000.
    dwell : float
        Time each level is held, s.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"staircase"``.

    Examples
    --------
    >>> from piezostage.signals import staircase
    >>> s = staircase(amplitude=120e-6, steps=4, dwell=1.0)  # a position reference, m
    >>> [round(float(v) * 1e6) for v in s.values[::10_000]]  # um, one value per level
    [0, 30, 60, 90, 120, 90, 60, 30, 0]
    """
    steps = check_integer("steps", steps, low=1, high=1000)
    check_positive("dwell", dwell, unit="s")
    check_positive("amplitude", amplitude)
    check_finite("offset", offset)
    levels = np.concatenate([np.arange(steps + 1), np.arange(steps - 1, -1, -1)]) / steps
    t = _grid(levels.size * dwell, sample_time, name="dwell", value=dwell)
    idx = np.minimum((t / dwell).astype(np.int64), levels.size - 1)
    return Signal(t, offset + amplitude * levels[idx], "staircase",
                  info=dict(amplitude=amplitude, offset=offset, steps=steps, dwell=dwell))


def sine(
    *,
    frequency: float = 1.0,
    amplitude: float = 75.0,
    offset: float = 75.0,
    duration: float = 5.0,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Sine ``offset - amplitude cos(2 pi f t)``: starts at its minimum with zero slope.

    The thesis's 1 Hz sine "of 150 microns" (3.7) is 0 to 150 um, i.e. amplitude 75e-6 m and
    offset 75e-6 m for a position reference (75 V / 75 V here for a voltage).

    Parameters
    ----------
    frequency : float
        Frequency, Hz, below Nyquist.
    amplitude : float
        Half the peak-to-peak range, in the signal's unit.
    offset : float
        Mean value, same unit.
    duration : float
        Length, s.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"sine"``.

    Examples
    --------
    >>> from piezostage.signals import sine
    >>> s = sine(frequency=1.0, amplitude=75e-6, offset=75e-6, duration=2.0)
    >>> print(f"{s.values[0]:.3g} {s.values[5000]:.3g}")  # minimum at 0, maximum at 0.5 s
    0 0.00015
    """
    grid = UniformGrid(_samples(duration, sample_time), sample_time)
    check_range("frequency", frequency, 0.0, 0.5 / sample_time, unit="Hz", low_open=True,
                high_open=True)
    check_positive("amplitude", amplitude)
    check_finite("offset", offset)
    return Signal(grid, _offset_cosine(grid, 2 * np.pi * frequency, amplitude, offset), "sine",
                  info=dict(frequency=frequency, amplitude=amplitude, offset=offset,
                            duration=duration))


# from this many samples (26 s at 10 kHz) the cosine is computed in two halves, one in a
# helper thread (numpy's loops release the GIL), on the machine's other core
_SPLIT_COSINE = 1 << 18
_COSINE_BLOCK = 1 << 14  # samples per block: the index buffer stays in cache


def _offset_cosine(grid: UniformGrid, omega: float, amplitude: float,
                   offset: float) -> np.ndarray:
    """Return ``offset - amplitude * np.cos(omega * t)`` on ``grid``, the same operations.

    The expression made four record-long arrays and the time axis a fifth (each a fresh
    mapping whose pages a long record pays to fault in); this makes one, block by block from
    one cache-sized buffer of sample indices (times ``k * sample_time``, the grid's own), and
    a long record's first half is done in a helper thread meanwhile (elementwise: the same
    bits, tested).
    """
    n, ts = grid.n, grid.sample_time
    out = np.empty(n)
    steps = np.arange(min(n, _COSINE_BLOCK), dtype=np.float64)  # read only, by both threads

    def part(lo: int, hi: int) -> None:
        for a in range(lo, hi, _COSINE_BLOCK):
            w = out[a:min(a + _COSINE_BLOCK, hi)]
            np.add(steps[:w.size], a, out=w)  # the indices a .. exactly (integers < 2^53)
            w *= ts
            w *= omega
            np.cos(w, out=w)
            w *= amplitude
            np.subtract(offset, w, out=w)

    from .._prefetch import prefetcher

    mid = (n // 2) & ~63 if n >= _SPLIT_COSINE else 0
    with prefetcher(mid > 0) as submit:
        first = submit(part, 0, mid)
        part(mid, n)
        first.result()
    return out


def step(
    *,
    amplitude: float = 120.0,
    offset: float = 0.0,
    step_time: float = 0.1,
    duration: float = 1.0,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Step from ``offset`` to ``offset + amplitude`` at ``step_time`` (thesis 3.2: 120 V).

    Parameters
    ----------
    amplitude : float
        Height of the step, in the signal's unit (V); may be negative.
    offset : float
        Value before the step, same unit.
    step_time : float
        Time of the step, s, in [0, duration).
    duration : float
        Length, s.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"step"``; the sample at ``step_time`` already has the new value.
    """
    t = _grid(duration, sample_time)
    check_finite("amplitude", amplitude)
    check_finite("offset", offset)
    check_range("step_time", step_time, 0.0, duration, unit="s", high_open=True)
    return Signal(t, np.where(t >= step_time, offset + amplitude, offset), "step",
                  info=dict(amplitude=amplitude, offset=offset, step_time=step_time,
                            duration=duration))


def multisine(
    *,
    f0: float = 1.0,
    f1: float = 150.0,
    duration: float = 10.0,
    amplitude: float = 50.0,
    offset: float = 75.0,
    periods: int = 1,
    seed: int = 0,
    log_spacing: bool = True,
    sample_time: float = DEFAULT_SAMPLE_TIME,
) -> Signal:
    """Random-phase multisine with equal amplitudes on the FFT grid of one period.

    ``periods`` identical periods of ``duration / periods`` s; the excited lines lie between
    f0 and f1 (log-spaced lines, at most one per bin, with ``log_spacing``; every bin
    otherwise). Phases are uniform on [0, 2 pi) from ``seed``. The signal is scaled so that its
    peak deviation from ``offset`` equals ``amplitude``.

    Parameters
    ----------
    f0, f1 : float
        Band of the excited lines, Hz; ``1 / period <= f0 < f1 <`` Nyquist.
    duration : float
        Length of the whole signal, s.
    amplitude : float
        Peak deviation from ``offset``, in the signal's unit (V).
    offset : float
        Mean value, same unit.
    periods : int
        Number of identical periods; must divide the sample count.
    seed : int
        Seed of the random phases: same seed, same signal.
    log_spacing : bool
        Excite about 50 log-spaced lines per decade (at most one per FFT bin) instead of every
        bin in the band.
    sample_time : float
        Sample period, s (default 1e-4 s: the thesis's 10 kHz).

    Returns
    -------
    Signal
        Named ``"multisine"``; ``info["lines"]`` lists the excited frequencies, Hz.

    Examples
    --------
    >>> from piezostage.signals import multisine
    >>> s = multisine(f0=2.0, f1=50.0, duration=2.0, amplitude=10.0, offset=0.0, seed=1)
    >>> round(float(abs(s.values).max()), 9), min(s.info["lines"]) >= 2.0
    (10.0, True)
    """
    t = _grid(duration, sample_time)
    periods = check_integer("periods", periods, low=1, high=10_000)
    n = t.size
    if n % periods:
        raise ParameterError("periods", periods, f"a divisor of the sample count {n}")
    n_period = n // periods
    period = n_period * sample_time
    _check_band(f0, f1, sample_time, period)
    check_positive("amplitude", amplitude)
    check_finite("offset", offset)
    df = 1.0 / period
    k_lo, k_hi = int(np.ceil(f0 / df)), int(np.floor(f1 / df))
    if log_spacing:
        n_lines = max(2, int(round(50 * np.log10(f1 / f0))))
        k = np.unique(np.round(np.geomspace(k_lo, k_hi, n_lines)).astype(np.int64))
    else:
        k = np.arange(k_lo, k_hi + 1)
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2.0 * np.pi, k.size)
    spec = np.zeros(n_period // 2 + 1, dtype=complex)
    spec[k] = np.exp(1j * phases)
    one = np.fft.irfft(spec, n_period)
    one /= np.max(np.abs(one))
    return Signal(t, offset + amplitude * np.tile(one, periods), "multisine",
                  info=dict(f0=f0, f1=f1, duration=duration, amplitude=amplitude, offset=offset,
                            periods=periods, seed=seed, lines=(k * df).tolist()))

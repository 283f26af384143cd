"""Closed-loop tracking on the virtual stage: the C controller runtime against the twin.

The controller of thesis Fig. 3.22-3.25 is the C runtime ``piezoctl`` (:mod:`piezostage.runtime`,
``docs/runtime.md``): the compiled loop below (numba) calls ``piezoctl_step`` once per sample,
so the simulations and a real-time loop built from ``piezostage export`` run the same
arithmetic. Per sample k, as in the real-time loop: read the sensor (noise, 16-bit ADC), give
the controller ``r[k + P]`` (P samples of preview, the reference held at its last value after
the end) and the measurement, then write its command through DAC, amplifier (range and slew
limits), Bouc-Wen operator and the linear dynamics (:mod:`piezostage.stage._kernel`)::

    r[k+P] --[shaper]--[ZPETC]--(+ learned)--> r_loop --(+)--> e -> [PI + anti-windup] ->
                                                      - |     [Bouc-Wen inverse: series
                                                        y_meas  or parallel] -> [limiter]
                                                                -> [notches] -> u_cmd

With feedforward on, the ZPETC filter is designed for the loop it actually precedes,
``P (1/K0 + C) / (1 + C P)`` (:func:`~piezostage.control.closed_loop` with
``feedforward_gain``), not for the PI loop alone.
"""

from __future__ import annotations

import functools
from dataclasses import field

import numba
import numpy as np

from .._errors import ParameterError
from .._frozen import DeferredArray, frozen
from .._prefetch import prefetcher
from .._validate import check_choice
from ..runtime import CONSTANTS, Controller, ControllerParams, ffi, lib
from ..stage import modal_blocks, output, sensor_reading, stage_step
from ._discrete import DiscretePI, Notch

__all__ = ["ANTI_WINDUP", "LoopRun", "LoopSettings", "run_closed_loop"]


ANTI_WINDUP = ("back-calculation", "clamping", "none")
_BLOCK = 50_000
# the last step's signals inside the state (piezoctl_t.sig), as float64 indices
_SIG = {name: (ffi.offsetof("piezoctl_t", "sig") + ffi.offsetof("piezoctl_signals_t", name)) // 8
        for name, _ in ffi.typeof("piezoctl_signals_t").fields}


@frozen
class LoopSettings:
    """Discrete controller of the loop.

    Attributes
    ----------
    pi : DiscretePI
        The discrete PI (gains in V/m and V/(m s), sample time in s).
    anti_windup : {"back-calculation", "clamping", "none"}
        Back-calculation feeds ``(Ts / Tt) (u_sat - u)`` back into the integrator with the
        tracking time ``Tt = tracking_time`` (default ``Ti = kp / ki``, at least ``Ts``);
        clamping stops integrating while the command saturates and the error drives it further.
    tracking_time : float or None
        Tt, s.
    notches : tuple of Notch
        Up to two, on the command (PI output plus feedforward) after the limiter.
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


@frozen
class LoopRun:
    """A closed-loop run's signals (all of length N).

    A run with ``outputs_only`` keeps only ``y_true`` and ``y_meas``, the others None;
    ``y_meas`` (``y_true``) is None in a run given a ``y_meas_sink`` (``y_true_sink``).

    Attributes
    ----------
    u : ndarray
        Stack voltage, V.
    y_true, y_meas : ndarray
        True and measured displacement, m.
    u_command : ndarray
        The controller's command before DAC and amplifier, V.
    r_loop : ndarray
        The controller's loop reference (after shaper, ZPETC and learned table), m.
    u_ff : ndarray
        Its feedforward voltage for the reference alone, V (0 without feedforward; in series,
        the inverse of the target alone along the run, see :func:`_series_feedforward`,
        computed from ``r_loop`` when first read).
    """

    u: np.ndarray
    y_true: np.ndarray
    y_meas: np.ndarray
    u_command: np.ndarray
    r_loop: np.ndarray
    u_ff: np.ndarray = DeferredArray()


def _series_feedforward(s, r_loop: np.ndarray):
    """Give a function computing the feedforward voltage of a series design (``LoopRun.u_ff``).

    It is the inverse of the feedforward target alone along the run, from the design's rest
    state (the parallel structure's voltage for the same target).

    The runtime's own per-sample figure (``piezoctl_series_feedforward``: the target alone
    from the model state the command left) costs a second inverse per sample; this one is the
    same model's inverse (``integration="exact"``, the runtime's) along the smooth target,
    computed after the run when first read (the function holds copies of the scalars it needs,
    not the controller's parameters). The target is the runtime's own
    ``x_ff = ff_scale r_loop + ff_offset``, recomputed from ``r_loop`` with the same two
    IEEE operations (the runtime is built with ``-ffp-contract=off``), so bit for bit the
    runtime's: the loop need not store it.
    """
    if s.inverse_kind != CONSTANTS["PIEZOCTL_INV_BOUC_WEN"]:
        return np.full(r_loop.size, np.nan)  # series is Bouc-Wen only (design_tracking)
    return functools.partial(_series_inverse, r_loop, s.ff_scale, s.ff_offset,
                             dict(d=s.bw_d, alpha=s.bw_alpha, beta=s.bw_beta, gamma=s.bw_gamma,
                                  n=s.bw_n),
                             dict(h0=s.bw_h0, u0=s.bw_q0, u_min=s.u_min, u_max=s.u_max,
                                  du_max=s.bw_du_max, play=s.bw_play))


def _series_inverse(r_loop, ff_scale, ff_offset, bw, options):
    from ..hysteresis import BoucWenParameters, invert_bouc_wen

    x_ff = ff_scale * r_loop
    x_ff += ff_offset
    return invert_bouc_wen(x_ff, BoucWenParameters(**bw), **options, integration="exact")


@numba.njit(cache=True, error_model="numpy")
def _finite_range(a):
    # (every element finite, smallest, largest) in one compiled pass: np.all(np.isfinite(a))
    # makes a record-long temporary (1 B per sample of fresh pages to fault in)
    lo = np.inf
    hi = -np.inf
    for v in a:
        if not np.isfinite(v):
            return False, np.nan, np.nan
        lo = min(lo, v)
        hi = max(hi, v)
    return True, lo, hi


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _touch(a, k0, k1):
    # one write per 4 KiB page of a[k0:k1]: the first-touch page faults are taken here, in
    # the helper thread, not in the loop (on this kind of virtual machine a fresh page costs
    # ~1 ns per byte: ~10 ns per sample and array)
    for k in range(k0, k1, 512):
        a[k] = 0.0


# nogil: the next block's noise is drawn and its output pages touched in a helper thread
# while this runs
@numba.njit(cache=True, error_model="numpy", nogil=True)
def _loop(step, cbuf, i_rloop, i_uff, keep, r, k0, preview, noise, A, B, C, band, blocks, pv, x,
          st, u_out, y_true, y_meas, u_cmd, r_loop, u_ff):
    # keep False: u_out, u_cmd, r_loop and u_ff are not written (zero-length arrays)
    c = ffi.from_buffer(cbuf)
    last = r.shape[0] - 1
    h, u_prev, q = st[0], st[1], st[2]
    work = np.empty_like(x)
    for j in range(noise.shape[0]):
        yt = output(x, C)
        ym = sensor_reading(yt, noise[j], pv)
        ka = k0 + j + preview
        if ka > last:
            ka = last
        uc = step(c, r[ka], ym)
        u_prev, h, q = stage_step(x, h, q, u_prev, uc, A, B, band, blocks, pv, work)
        y_true[j] = yt
        y_meas[j] = ym
        if keep:
            u_out[j] = u_prev
            u_cmd[j] = uc
            r_loop[j] = cbuf[i_rloop]
            if i_uff >= 0:
                u_ff[j] = cbuf[i_uff]
    st[0], st[1], st[2] = h, u_prev, q


def run_closed_loop(stage, reference: np.ndarray, params: ControllerParams, *, seed: int = 0,
                    progress=None, outputs_only: bool = False,
                    y_meas_sink=None, y_true_sink=None) -> LoopRun:
    """Run the C controller against the virtual stage from rest.

    Parameters
    ----------
    stage : VirtualStage
        The virtual stage (its sample time is the loop's, s).
    reference : ndarray
        Position reference r, m, at the stage's sample time; the controller at sample k gets
        ``r[min(k + P, N - 1)]`` (P = ``params.preview``).
    params : ControllerParams
        From :func:`piezostage.runtime.controller_params`.
    seed : int
        Seed of the measurement noise (the stream :meth:`VirtualStage.noise` gives).
    progress : callable, optional
        ``progress(done, total)`` after each block of samples.
    outputs_only : bool
        Keep only ``y_true`` and ``y_meas`` (what the tracking figures read): ``u``,
        ``u_command``, ``r_loop`` and ``u_ff`` are then neither stored per sample nor
        allocated, and are None in the result. The same run, the same ``y_true`` and
        ``y_meas`` to the bit.
    y_meas_sink : callable, optional
        ``y_meas_sink(k0, block)`` after each block of samples, with the measured position of
        samples ``k0`` to ``k0 + len(block) - 1`` (m; the block is reused after the call). The
        record-long ``y_meas`` is then not kept (None in the result): e.g. the ``add`` of a
        :class:`piezostage.metrics.TrackingScore`.
    y_true_sink : callable, optional
        The same for the true position (m): ``y_true`` is then None in the result.

    Returns
    -------
    LoopRun
        The run's signals (V and m), one sample per stage sample time.
    """
    r = np.ascontiguousarray(reference, dtype=float)
    if r.ndim != 1 or r.size < 1 or not _finite_range(r)[0]:
        raise ParameterError("reference", f"array of shape {r.shape}",
                             "a finite, non-empty 1-D array of positions in m")
    ctl = Controller(params)
    n = r.size
    A, B, C, band, pv = stage.kernel_arrays()
    blocks = modal_blocks(A, band)  # once, not per sample (about 20 ns per sample less)
    x, st = stage.initial_state()
    rng = np.random.default_rng(seed)
    s = params.struct
    # the runtime's u_ff is kept in parallel only: in series LoopRun.u_ff is computed from
    # r_loop when read, and without feedforward it is 0. A signal not kept is neither stored
    # per sample nor allocated (a record-long array costs about 4-8 ns per sample of
    # first-touch page faults in a fresh process here)
    series = s.feedforward == CONSTANTS["PIEZOCTL_FF_SERIES"]
    parallel = s.feedforward == CONSTANTS["PIEZOCTL_FF_PARALLEL"]
    keep = not outputs_only
    # y_meas / y_true through one reused block buffer each, not kept
    sinks = {2: y_meas_sink, 1: y_true_sink}
    sinks = {i: f for i, f in sinks.items() if f is not None}
    out = [np.empty(n if (keep or i in (1, 2)) and i not in sinks else 0) for i in range(5)]
    out.append(np.empty(n if parallel and keep else 0))
    i_uff = _SIG["u_ff"] if parallel and keep else -1
    step = lib().piezoctl_step
    # block i + 1's noise is drawn (the same stream, in the same order, as drawing it before
    # each block) and its output pages touched in a helper thread while the loop (nogil) runs
    # over block i: two noise buffers, each refilled only after the loop has used it
    starts = range(0, n, _BLOCK)
    buffers = [np.empty(min(n, _BLOCK)) for _ in range(min(2, len(starts)))]
    written = [a for a in out if a.size]
    sink_blocks = {i: np.empty(min(n, _BLOCK)) for i in sinks}

    def prepare(i):
        k0 = starts[i]
        k1 = min(n, k0 + _BLOCK)
        for a in written:
            _touch(a, k0, k1)
        w = buffers[i % 2][: k1 - k0]
        rng.standard_normal(out=w)
        w *= stage.params.noise_rms
        return w

    with prefetcher(len(starts) > 1) as submit:
        pending = submit(prepare, 0)
        for i, k0 in enumerate(starts):
            k1 = min(n, k0 + _BLOCK)
            w = pending.result()
            if i + 1 < len(starts):
                pending = submit(prepare, i + 1)
            blk = [a[k0:k1] for a in out]
            for j in sinks:
                blk[j] = sink_blocks[j][: k1 - k0]
            _loop(step, ctl.buffer, _SIG["r_loop"], i_uff, keep, r, k0, ctl.preview,
                  w, A, B, C, band, blocks, pv, x, st, *blk)
            for j, f in sinks.items():
                f(k0, blk[j])
            if progress is not None:
                progress(k1, n)
    u, y_true, y_meas, u_cmd, r_loop, u_ff = out
    y_meas = None if 2 in sinks else y_meas
    y_true = None if 1 in sinks else y_true
    if not keep:
        return LoopRun(u=None, y_true=y_true, y_meas=y_meas, u_command=None, r_loop=None,
                       u_ff=None)
    if series:
        u_ff = _series_feedforward(s, r_loop)
    elif not parallel:
        u_ff = np.zeros(n)  # the runtime's u_ff without feedforward (calloc: no page touched)
    return LoopRun(u=u, y_true=y_true, y_meas=y_meas, u_command=u_cmd, r_loop=r_loop, u_ff=u_ff)
